"""Fitting the two-mass modal form to a compressed frequency response (docs/method.md §12.2).

The same weighted least squares as the rigid fit (:mod:`smcid.identify._fit`): every bin but DC
and Nyquist, weighted by its (smoothed) variance, in the parameters ``(ln c, ln tau, ln w_ar,
ln zeta_ar, ln w_r, ln zeta_r, delay)`` (c = k/B, time in samples), by Levenberg-Marquardt with a
central-difference Jacobian. Starts: a discrete rational fit of order 3 by Sanathanan-Koerner
iterations, whose poles and zeros give the modal numbers; when that fit does not explain the
data to within the noise, also the pair picked from the ratio of the data to the rigid fit (the
largest ratio the resonance, the smallest below it the anti-resonance) at a few damping ratios.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import optimize

from smcid._common.errors import InsufficientExcitationError

from ._fit import (
    RESPONSE_KINDS,
    VARIANCE_SMOOTHING_BINS,
    FirstOrderFit,
    _bin_sigma,
    _response,
    _smooth,
    _usable_bins,
)
from ._twomass import MODAL_NAMES, PHYSICAL_NAMES, TwoMassFit, TwoMassParameters, _batch_response

#: Sanathanan-Koerner iterations of the rational start.
SK_ITERATIONS = 12
#: Residual standing for a non-finite model value (a start far outside the band).
BAD_RESIDUAL = 1e150
#: Step of the central differences of the Jacobian, in the log parameters (and samples).
JACOBIAN_STEP = 1e-6
#: Iterations each start gets before the best one is refined.
START_NFEV = 40
#: Iterations of the refinement (a well-started fit converges in tens).
POLISH_NFEV = 200
#: Damping ratios tried from a peak-picked start.
START_DAMPINGS = (0.03, 0.1, 0.3)


def fit_two_mass(
    frequency_hz: np.ndarray,
    response: np.ndarray,
    *,
    fs_hz: float,
    variance: np.ndarray | None = None,
    mask: np.ndarray | None = None,
    k: float = 1.0,
    kind: str = "velocity",
    fit_delay: bool = True,
    smoothing_bins: int = VARIANCE_SMOOTHING_BINS,
    rigid: FirstOrderFit | None = None,
) -> TwoMassFit:
    """Fit the two-mass modal form (and a delay) to a measured ZOH frequency response.

    The same weighted least squares as the rigid fit (docs/method.md §4.5, §12.2): every bin
    but DC and Nyquist, weighted by its smoothed variance, the covariance from the inverse
    normal matrix scaled by the reduced chi-square where the misfit is significant.

    Parameters
    ----------
    frequency_hz, response, fs_hz, variance, mask, k, kind, fit_delay, smoothing_bins
        As :func:`smcid.identify._fit.fit_first_order` (Hz, output units per input unit).
    rigid : FirstOrderFit, optional
        The rigid fit of the same data: one start (its J and B, the pair picked from the
        ratio of the data to it).

    Returns
    -------
    TwoMassFit

    Raises
    ------
    InsufficientExcitationError
        Fewer than 16 usable bins, or no start leads to a resonance pair below fs/2.
    """
    if kind not in RESPONSE_KINDS:
        raise ValueError(f"kind={kind!r} must be one of {', '.join(RESPONSE_KINDS)}")
    f = np.asarray(frequency_hz, dtype=float)
    response = np.asarray(response, dtype=complex)
    use = _usable_bins(f, fs_hz, mask)
    if np.count_nonzero(use) < 16:
        raise InsufficientExcitationError(
            f"only {np.count_nonzero(use)} usable frequency bins: a two-mass model needs 16"
        )
    g = response[use]
    omega = 2.0 * np.pi * f[use] / fs_hz
    sigma = _bin_sigma(variance, use, g, smoothing_bins)
    from threadpoolctl import threadpool_limits

    # Small dense problems: BLAS threads only add their start-up (and spin on a busy machine).
    with threadpool_limits(limits=1, user_api="blas"):
        best = _best_solution(
            omega, g, sigma, kind=kind, rigid=rigid, fs_hz=fs_hz, k=k, fit_delay=fit_delay
        )
    if best is None:
        raise InsufficientExcitationError(
            "no two-mass model fits the response: no anti-resonance/resonance pair below fs/2"
        )
    return _to_two_mass_fit(
        best, k=k, fs_hz=fs_hz, fit_delay=fit_delay, weighted=variance is not None
    )


def _best_solution(
    omega: np.ndarray,
    g: np.ndarray,
    sigma: np.ndarray,
    *,
    kind: str,
    rigid: FirstOrderFit | None,
    fs_hz: float,
    k: float,
    fit_delay: bool,
) -> Any:
    """The least-cost solution over the starts: the rational start to convergence, accepted
    when its misfit is within the noise (3 sigma of the chi-square's spread); otherwise every
    start a few iterations, the most promising one then to convergence."""
    rational = _rational_start(omega, g, sigma, kind=kind)
    first = None
    if rational is not None:
        first = _solve_modal(
            omega, g, sigma, rational, kind=kind, fit_delay=fit_delay, max_nfev=POLISH_NFEV
        )
        dof = max(2 * g.size - 7, 1)
        if first is not None and 2.0 * first.cost / dof <= 1.0 + 3.0 * math.sqrt(2.0 / dof):
            return first
    starts = []
    if rigid is not None:
        starts += _picked_starts(
            omega, g, sigma, c=k / rigid.B, tau=rigid.J / rigid.B * fs_hz, kind=kind
        )
    if rational is not None:
        c, tau = math.exp(rational[0]), math.exp(rational[1])
        starts += _picked_starts(omega, g, sigma, c=c, tau=tau, kind=kind)
    best = None
    for start in starts:
        solution = _solve_modal(
            omega, g, sigma, start, kind=kind, fit_delay=fit_delay, max_nfev=START_NFEV
        )
        if solution is not None and (best is None or solution.cost < best.cost):
            best = solution
    if best is not None:
        best = _solve_modal(
            omega, g, sigma, best.x_full, kind=kind, fit_delay=fit_delay, max_nfev=POLISH_NFEV
        )
    candidates = [s for s in (first, best) if s is not None]
    return min(candidates, key=lambda s: s.cost) if candidates else None


def _theta(
    c: float, tau: float, wa: float, za: float, wr: float, zr: float, d: float
) -> np.ndarray:
    return np.array([math.log(c), math.log(tau), math.log(wa), math.log(za), math.log(wr),
                     math.log(zr), d])  # fmt: skip


def _model(omega: np.ndarray, p: np.ndarray, kind: str) -> np.ndarray:
    return _batch_response(omega, np.asarray(p, dtype=float)[None, :], kind)[0]


def _solve_modal(
    omega: np.ndarray,
    g: np.ndarray,
    sigma: np.ndarray,
    start: np.ndarray,
    *,
    kind: str,
    fit_delay: bool,
    max_nfev: int | None = None,
) -> Any:
    """Levenberg-Marquardt from ``start`` (the Jacobian by central differences, all columns
    in one pass); None when it leaves the band or fails."""
    free = 7 if fit_delay else 6
    fixed = np.asarray(start, dtype=float)

    def full(p: np.ndarray) -> np.ndarray:
        return np.concatenate([p, fixed[free:]])

    def stack(r: np.ndarray) -> np.ndarray:
        out = np.concatenate([r.real, r.imag], axis=-1)
        return np.where(np.isfinite(out), out, BAD_RESIDUAL)

    def residual(p: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            return stack((g - _batch_response(omega, full(p)[None, :], kind)[0]) / sigma)

    def jacobian(p: np.ndarray) -> np.ndarray:
        steps = np.eye(free) * JACOBIAN_STEP
        points = np.vstack([p + steps, p - steps])
        points = np.hstack([points, np.tile(fixed[free:], (2 * free, 1))])
        with np.errstate(all="ignore"):
            model = _batch_response(omega, points, kind) / sigma
        diff = stack(model[free:] - model[:free]) / (2.0 * JACOBIAN_STEP)
        return np.where(np.abs(diff) < BAD_RESIDUAL, diff, 0.0).T

    x0 = fixed[:free]
    try:
        sol = optimize.least_squares(
            residual, x0, jac=jacobian, method="lm", x_scale="jac", max_nfev=max_nfev
        )
    except (ValueError, np.linalg.LinAlgError):
        return None
    x = full(sol.x)
    wa, wr = math.exp(x[2]), math.exp(x[4])
    if not (wa < math.pi and wr < math.pi) or np.max(np.abs(sol.fun)) >= BAD_RESIDUAL:
        return None
    sol.x_full = x
    return sol


def _picked_starts(
    omega: np.ndarray, g: np.ndarray, sigma: np.ndarray, *, c: float, tau: float, kind: str
) -> list[np.ndarray]:
    """The resonance at the largest ratio of the data to a rigid response (where the data
    stand 10 sigma above their noise), the anti-resonance at the smallest ratio below it."""
    rigid = _first_order(omega, c=c, tau=tau, kind=kind)
    ratio = np.abs(g) / np.abs(rigid)
    clear = np.abs(g) > 10.0 * np.sqrt(2.0) * sigma
    if np.count_nonzero(clear) < 8:
        return []
    smooth = _smooth(ratio, 2)
    peak = int(np.argmax(np.where(clear, smooth, -np.inf)))
    below = np.flatnonzero(clear[:peak])
    if below.size == 0 or peak >= omega.size - 1:
        return []
    dip = int(below[np.argmin(smooth[below])])
    wa, wr = omega[dip], omega[peak]
    if not wa < wr:
        return []
    return [_theta(c, tau, wa, z, wr, z, 0.0) for z in START_DAMPINGS]


def _first_order(omega: np.ndarray, *, c: float, tau: float, kind: str) -> np.ndarray:
    return _response(omega, c=c, tau_samples=tau, delay_samples=0.0, kind=kind)


def _rational_start(
    omega: np.ndarray, g: np.ndarray, sigma: np.ndarray, *, kind: str
) -> np.ndarray | None:
    """Modal start from a discrete rational fit ``B(z^-1) / A(z^-1)``, A of order 3, by
    Sanathanan-Koerner iterations (each a linear least squares weighted by ``1/(sigma |A|)``
    of the previous A); None when its poles are not one real and one complex pair inside the
    unit circle, or its zeros no complex pair."""
    nb = 3 if kind == "velocity" else 4
    z1 = np.exp(-1j * omega)
    powers_b = z1[:, None] ** np.arange(1, nb + 1)[None, :]
    powers_a = z1[:, None] ** np.arange(1, 4)[None, :]
    weight = 1.0 / sigma
    a = np.zeros(3)
    for _ in range(SK_ITERATIONS):
        w = weight / np.abs(1.0 + powers_a @ a)
        design = np.hstack([powers_b, -g[:, None] * powers_a]) * w[:, None]
        rhs = g * w
        stacked = np.vstack([design.real, design.imag])
        solution, *_ = np.linalg.lstsq(stacked, np.concatenate([rhs.real, rhs.imag]), rcond=None)
        if not np.all(np.isfinite(solution)):
            return None
        b, a = solution[:nb], solution[nb:]
    poles = np.roots(np.concatenate([[1.0], a]))
    zeros = np.roots(b)
    if np.any(np.abs(poles) >= 1.0) or np.any(np.abs(poles) == 0.0) or np.any(zeros == 0.0):
        return None
    s_poles = np.log(poles.astype(complex))
    complex_poles = s_poles[np.abs(s_poles.imag) > 1e-9]
    real_poles = s_poles[np.abs(s_poles.imag) <= 1e-9]
    s_zeros = np.log(zeros.astype(complex))
    complex_zeros = s_zeros[(np.abs(s_zeros.imag) > 1e-9) & (np.abs(s_zeros.imag) < 0.9 * math.pi)]
    if complex_poles.size != 2 or real_poles.size != 1 or complex_zeros.size != 2:
        return None
    rigid_pole = float(real_poles[0].real)
    if rigid_pole >= 0.0:
        return None
    wr = float(abs(complex_poles[0]))
    zr = float(-complex_poles[0].real / wr)
    wa = float(abs(complex_zeros[0]))
    za = float(-complex_zeros[0].real / wa)
    if not (zr > 0 and za > 0 and wa < math.pi and wr < math.pi):
        return None
    tau = -1.0 / rigid_pole
    c = float((np.polyval(b[::-1], 1.0) / (1.0 + a.sum())).real)
    if kind != "velocity":
        c = float(np.sum(b) / (1.0 + a.sum()))
    if not c > 0:
        return None
    return _theta(c, tau, wa, za, wr, zr, 0.0)


def _to_two_mass_fit(
    sol: Any, *, k: float, fs_hz: float, fit_delay: bool, weighted: bool
) -> TwoMassFit:
    x = sol.x_full
    values = np.exp(x[:6])
    if not np.all(np.isfinite(values) & (values > 0.0)):
        # A log-parameter run off to -inf or +inf (a damping fitted to 0 on a rigid axis, say):
        # the search found no pair, which the rigidity check reads as "no two-mass fit".
        names = ("k/B", "J/B", "w_ar", "zeta_ar", "w_r", "zeta_r")
        bad = [n for n, v in zip(names, values, strict=True) if not (np.isfinite(v) and v > 0)]
        raise InsufficientExcitationError(
            f"the two-mass fit diverged ({', '.join(bad)} left the finite positive range)"
        )
    c, tau, wa, za, wr, zr = values
    B = k / c
    parameters = TwoMassParameters(
        J=B * tau / fs_hz, B=B, f_ar_hz=wa * fs_hz / (2.0 * math.pi), zeta_ar=za,
        f_r_hz=wr * fs_hz / (2.0 * math.pi), zeta_r=zr, k=k,
    )  # fmt: skip
    n_res = sol.fun.size
    n_par = 7 if fit_delay else 6
    dof = max(n_res - n_par, 1)
    chi2 = float(2.0 * sol.cost / dof)
    delay_s = float(x[6] / fs_hz)
    if not weighted:
        none = dict.fromkeys((*MODAL_NAMES, *PHYSICAL_NAMES, "delay_s"))
        return TwoMassFit(parameters, none, delay_s, None, n_res // 2, {})
    inflation = chi2 if chi2 > 1.0 + 3.0 * math.sqrt(2.0 / dof) else 1.0
    cov = np.linalg.pinv(sol.jac.T @ sol.jac) * inflation
    if not fit_delay:
        cov = np.pad(cov, ((0, 1), (0, 1)))
    # Modal values from theta = (ln c, ln tau, ln wa, ln za, ln wr, ln zr, d):
    # ln B = ln k - ln c, ln J = ln B + ln tau (+ const), ln f = ln w (+ const).
    grad_ln = {
        "J": [-1, 1, 0, 0, 0, 0, 0], "B": [-1, 0, 0, 0, 0, 0, 0],
        "f_ar_hz": [0, 0, 1, 0, 0, 0, 0], "zeta_ar": [0, 0, 0, 1, 0, 0, 0],
        "f_r_hz": [0, 0, 0, 0, 1, 0, 0], "zeta_r": [0, 0, 0, 0, 0, 1, 0],
    }  # fmt: skip
    stderr: dict[str, float | None] = {}
    for name, grad in grad_ln.items():
        v = np.asarray(grad, dtype=float)
        stderr[name] = getattr(parameters, name) * math.sqrt(max(float(v @ cov @ v), 0.0))
    stderr["delay_s"] = math.sqrt(max(cov[6, 6], 0.0)) / fs_hz if fit_delay else None
    jac_phys = _physical_jacobian(x, k=k, fs_hz=fs_hz)
    phys_cov = jac_phys @ cov[:6, :6] @ jac_phys.T
    for i, name in enumerate(PHYSICAL_NAMES):
        stderr[name] = math.sqrt(max(float(phys_cov[i, i]), 0.0))
    correlation = {
        "J_B": _correlation(cov, [-1, 1, 0, 0, 0, 0, 0], [-1, 0, 0, 0, 0, 0, 0]),
        "f_ar_f_r": _correlation(cov, [0, 0, 1, 0, 0, 0, 0], [0, 0, 0, 0, 1, 0, 0]),
    }
    return TwoMassFit(parameters, stderr, delay_s, chi2, n_res // 2, correlation)


def _correlation(cov: np.ndarray, a: list[float], b: list[float]) -> float | None:
    va, vb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    den = math.sqrt(max(float(va @ cov @ va), 0.0) * max(float(vb @ cov @ vb), 0.0))
    return float(va @ cov @ vb) / den if den > 0 else None


def _physical_of_theta(theta: np.ndarray, *, k: float, fs_hz: float) -> np.ndarray:
    c, tau, wa, za, wr, zr = np.exp(theta[:6])
    B = k / c
    p = TwoMassParameters(
        J=B * tau / fs_hz, B=B, f_ar_hz=wa * fs_hz / (2.0 * math.pi), zeta_ar=za,
        f_r_hz=wr * fs_hz / (2.0 * math.pi), zeta_r=zr, k=k,
    )  # fmt: skip
    physical = p.physical()
    return np.array([physical[name] for name in PHYSICAL_NAMES], dtype=float)


def _physical_jacobian(theta: np.ndarray, *, k: float, fs_hz: float) -> np.ndarray:
    """d(physical)/d(theta[:6]) by central differences (the map is smooth where physical)."""
    base = np.asarray(theta[:6], dtype=float)
    jac = np.empty((len(PHYSICAL_NAMES), 6))
    for j in range(6):
        h = 1e-6
        up, down = base.copy(), base.copy()
        up[j] += h
        down[j] -= h
        jac[:, j] = (
            _physical_of_theta(up, k=k, fs_hz=fs_hz) - _physical_of_theta(down, k=k, fs_hz=fs_hz)
        ) / (2.0 * h)
    return jac
