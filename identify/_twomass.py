"""The two-mass axis: a motor and a load coupled by a spring and a damper (docs/method.md §12).

Physical form (rotary: rad, N·m; linear: m, N), the drive force ``k u`` on the motor::

    J_motor qm'' + B_motor qm' + K (qm - ql) + c (qm' - ql') = k u
    J_load  ql'' + B_load  ql' = K (qm - ql) + c (qm' - ql')

Only the motor side is measured. Its velocity response is, exactly,

    Vm/U = k N(s) / ((J s + B) D(s)),   N = s²/w_ar² + 2 z_ar s/w_ar + 1,
                                        D = s²/w_r²  + 2 z_r  s/w_r  + 1,

the **modal form**: the rigid ``k / (J s + B)`` (J about J_motor + J_load, B = B_motor + B_load)
times the anti-resonance (the zeros, ``w_ar² = K / J_load``) over the resonance (the complex
poles). Its six numbers map one to one onto the six physical ones
(:meth:`TwoMassParameters.physical`); J_motor is ``J w_ar² / w_r²`` exactly. Every fit here is
made in the modal form, which keeps the parameters nearly independent; the physical values are
derived.

The sampled responses are ZOH-exact, from the partial fractions of the continuous response
(the same conventions as :mod:`smcid.identify._fit`: u[n] held over [n Ts, (n+1) Ts), y[n]
sampled at n Ts): with ``G(s)/s = G(0)/s + sum_i r_i / (s - p_i)`` and ``a_i = exp(p_i Ts)``,

* sampled velocity: ``G(z) = G(0) + (1 - z^-1) sum_i r_i / (1 - a_i z^-1)``;
* position difference ``(q[n] - q[n-1]) / Ts``: with ``rho_i = r_i / p_i``, ``G(z) =
  G(0) z^-1 - (1 - z^-1) sum_i rho_i / Ts + (1 - z^-1)^2 / Ts sum_i rho_i / (1 - a_i z^-1)``.

With N = D both reduce to the first-order responses of :mod:`smcid.identify._fit`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize

from smcid._common.errors import DataError, InsufficientExcitationError

from ._fit import (
    RESPONSE_KINDS,
    VARIANCE_SMOOTHING_BINS,
    FirstOrderFit,
    _bin_sigma,
    _smooth,
    _usable_bins,
)

#: The modal parameters, in file order; each has a ``<name>_stderr`` beside it.
MODAL_NAMES = ("J", "B", "f_ar_hz", "zeta_ar", "f_r_hz", "zeta_r")
#: The physical parameters derived from them.
PHYSICAL_NAMES = ("J_motor", "J_load", "stiffness", "coupling_damping", "B_motor", "B_load")


@dataclass(frozen=True)
class TwoMassParameters:
    """The modal form of a two-mass axis (see the module notes), parameters in the units of k·u.

    Attributes
    ----------
    J : float
        Rigid inertia, kg·m² (kg); per unit input when k = 1. About J_motor + J_load.
    B : float
        Viscous damping, N·m·s/rad (N·s/m): B_motor + B_load.
    f_ar_hz, zeta_ar : float
        Anti-resonance frequency (Hz) and damping ratio: the zeros of the motor's response.
    f_r_hz, zeta_r : float
        Resonance frequency (Hz) and damping ratio: its complex poles.
    k : float
        Drive gain, force per input unit (1 for parameters per unit input).
    """

    J: float
    B: float
    f_ar_hz: float
    zeta_ar: float
    f_r_hz: float
    zeta_r: float
    k: float = 1.0

    def __post_init__(self) -> None:
        for name in MODAL_NAMES:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise DataError(f"two-mass {name}={value!r} must be a finite number > 0")
        if not (math.isfinite(self.k) and self.k != 0.0):
            raise DataError(f"two-mass k={self.k!r} must be a finite nonzero number")

    @classmethod
    def from_physical(
        cls,
        *,
        J_motor: float,
        J_load: float,
        stiffness: float,
        coupling_damping: float,
        B_motor: float,
        B_load: float = 0.0,
        k: float = 1.0,
    ) -> TwoMassParameters:
        """The modal form of a physical two-mass axis.

        Parameters
        ----------
        J_motor, J_load : float
            Inertias, kg·m² (kg), > 0.
        stiffness : float
            Coupling stiffness K, N·m/rad (N/m), > 0.
        coupling_damping : float
            Coupling damping c, N·m·s/rad (N·s/m), >= 0.
        B_motor, B_load : float
            Viscous damping of each side, N·m·s/rad (N·s/m), >= 0, with B_motor + B_load > 0.
        k : float
            Drive gain, force per input unit.

        Raises
        ------
        DataError
            A parameter out of range, or a coupling so damped that it has no resonance left
            (the two non-rigid poles are real and equal).
        """
        values = dict(J_motor=J_motor, J_load=J_load, stiffness=stiffness)
        values.update(coupling_damping=coupling_damping, B_motor=B_motor, B_load=B_load)
        for name, value in values.items():
            positive = name in ("J_motor", "J_load", "stiffness")
            if not math.isfinite(value) or value < 0 or (positive and value == 0):
                rule = "> 0" if positive else ">= 0"
                raise DataError(f"two-mass {name}={value!r} must be a finite number {rule}")
        if B_motor + B_load <= 0:
            raise DataError("two-mass B_motor + B_load must be > 0 (the rigid mode's damping)")
        jm, jl, kk, c, bm, bl = J_motor, J_load, stiffness, coupling_damping, B_motor, B_load
        den = [jm * jl, jm * (bl + c) + jl * (bm + c), kk * (jm + jl) + bm * bl + c * (bm + bl)]
        den.append(kk * (bm + bl))
        rigid, pair = _split_poles(np.roots(den))
        B = bm + bl
        w_r = math.sqrt((pair[0] * pair[1]).real)
        return cls(
            J=-B / rigid,
            B=B,
            f_ar_hz=math.sqrt(kk / jl) / (2.0 * math.pi),
            zeta_ar=(bl + c) / (2.0 * math.sqrt(kk * jl)),
            f_r_hz=w_r / (2.0 * math.pi),
            zeta_r=-(pair[0] + pair[1]).real / (2.0 * w_r),
            k=k,
        )

    @property
    def w_ar(self) -> float:
        """Anti-resonance, rad/s."""
        return 2.0 * math.pi * self.f_ar_hz

    @property
    def w_r(self) -> float:
        """Resonance, rad/s."""
        return 2.0 * math.pi * self.f_r_hz

    def physical(self) -> dict[str, float]:
        """J_motor, J_load, stiffness, coupling_damping, B_motor, B_load (units of k·u).

        The inverse of :meth:`from_physical`: J_motor is ``J w_ar²/w_r²``; the stiffness solves
        the quadratic the s-coefficient of the denominator leaves (the root nearest
        ``(J - J_motor) w_ar²``). A response whose modal numbers no physical axis has (a load
        heavier than the rigid inertia, a negative damping) gives the values as computed: the
        caller judges them (:func:`physical_problems`).
        """
        J, B, wa, za, wr, zr = self.J, self.B, self.w_ar, self.zeta_ar, self.w_r, self.zeta_r
        jm = J * wa**2 / wr**2
        alpha = 2.0 * za / wa
        s2 = wa**2 * (2.0 * J * zr / wr + B / wr**2 - 2.0 * jm * za / wa)
        c0, m0, l0 = 0.5 * (s2 - B), 0.5 * (s2 + B), 0.5 * (B - s2)
        q0 = m0 * l0 + B * c0
        q1 = 0.5 * alpha * (m0 - l0) + 0.5 * alpha * B
        rest = J - jm + 2.0 * B * zr / wr
        roots = np.roots([(1.0 - za**2) / wa**2, q1 - rest, q0])
        guess = (J - jm) * wa**2
        real = [r.real for r in roots if abs(r.imag) <= 1e-9 * abs(r)] or [guess]
        stiffness = min(real, key=lambda r: abs(r - guess))
        c = c0 + 0.5 * alpha * stiffness
        return {
            "J_motor": jm,
            "J_load": stiffness / wa**2,
            "stiffness": stiffness,
            "coupling_damping": c,
            "B_motor": s2 - c,
            "B_load": alpha * stiffness - c,
        }

    def to_dict(self) -> dict[str, float]:
        """The modal parameters and k, JSON-safe."""
        return {name: float(getattr(self, name)) for name in (*MODAL_NAMES, "k")}


def physical_problems(physical: dict[str, float], *, tolerance: float = 0.0) -> list[str]:
    """What no real two-mass axis has: a non-positive inertia or stiffness, a damping below
    ``-tolerance`` (its unit); an empty list for a physical set."""
    wrong = []
    for name in ("J_motor", "J_load", "stiffness"):
        if not physical[name] > 0:
            wrong.append(f"{name}={physical[name]:.4g} <= 0")
    for name in ("coupling_damping", "B_motor", "B_load"):
        if physical[name] < -tolerance:
            wrong.append(f"{name}={physical[name]:.4g} < 0")
    return wrong


def _split_poles(poles: np.ndarray) -> tuple[float, np.ndarray]:
    """The rigid (real, slowest) pole and the other two of a cubic's roots."""
    poles = np.asarray(poles, dtype=complex)
    real = np.flatnonzero(np.abs(poles.imag) <= 1e-9 * np.abs(poles))
    if real.size == 0:
        raise DataError("two-mass model: no real (rigid) pole")
    rigid = int(real[np.argmin(np.abs(poles[real]))])
    pair = np.delete(poles, rigid)
    if abs(pair[0] - pair[1]) <= 1e-9 * abs(pair[0]):
        raise DataError("two-mass model: the coupling is critically damped (no resonance)")
    return float(poles[rigid].real), pair


def two_mass_response(
    frequency_hz: np.ndarray,
    parameters: TwoMassParameters,
    *,
    fs_hz: float,
    delay_s: float = 0.0,
    kind: str = "velocity",
) -> np.ndarray:
    """Exact discrete (ZOH) motor-side response of a two-mass axis at ``frequency_hz``.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Frequencies, Hz (below fs/2).
    parameters : TwoMassParameters
        The axis.
    fs_hz : float
        Sampling rate, Hz.
    delay_s : float
        Extra delay, s (linear phase).
    kind : str
        ``"velocity"`` (sampled motor velocity) or ``"position-difference"`` (first difference
        of the sampled motor position divided by Ts).

    Returns
    -------
    numpy.ndarray
        Complex response, output units per input unit.
    """
    p = parameters
    return modal_response(
        2.0 * np.pi * np.asarray(frequency_hz, dtype=float) / fs_hz,
        c=p.k / p.B,
        tau_samples=p.J / p.B * fs_hz,
        w_ar=p.w_ar / fs_hz,
        zeta_ar=p.zeta_ar,
        w_r=p.w_r / fs_hz,
        zeta_r=p.zeta_r,
        delay_samples=delay_s * fs_hz,
        kind=kind,
    )


def continuous_response(
    frequency_hz: np.ndarray, parameters: TwoMassParameters, *, delay_s: float = 0.0
) -> np.ndarray:
    """Continuous-time motor velocity response ``k e^{-s delay} N(s) / ((J s + B) D(s))``."""
    p = parameters
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    n = (s / p.w_ar) ** 2 + 2.0 * p.zeta_ar * s / p.w_ar + 1.0
    d = (s / p.w_r) ** 2 + 2.0 * p.zeta_r * s / p.w_r + 1.0
    return p.k * np.exp(-s * delay_s) * n / ((p.J * s + p.B) * d)


def modal_response(
    omega: np.ndarray,
    *,
    c: float,
    tau_samples: float,
    w_ar: float,
    zeta_ar: float,
    w_r: float,
    zeta_r: float,
    delay_samples: float,
    kind: str,
) -> np.ndarray:
    """The ZOH response (module notes) at ``omega`` (rad/sample), time in samples (Ts = 1).

    ``c = k/B`` is the DC gain, ``tau_samples = J/B`` in samples, ``w_ar``, ``w_r`` in
    rad/sample.
    """
    theta = np.log([[c, tau_samples, w_ar, zeta_ar, w_r, zeta_r]])
    theta = np.hstack([theta, [[delay_samples]]])
    return _batch_response(np.asarray(omega, dtype=float), theta, kind)[0]


def _batch_response(omega: np.ndarray, theta: np.ndarray, kind: str) -> np.ndarray:
    """The response for each row of ``theta`` = (ln c, ln tau, ln w_ar, ln zeta_ar, ln w_r,
    ln zeta_r, delay), shape (m, 7), at ``omega`` (K,): shape (m, K). One pass for many
    parameter sets, as the finite-difference Jacobian of the fit needs."""
    c, tau, wa, za, wr, zr = (np.exp(theta[:, i])[:, None] for i in range(6))
    delay = theta[:, 6][:, None]
    root = np.sqrt(zr.astype(complex) ** 2 - 1.0)
    poles = np.concatenate([-1.0 / tau + 0j, wr * (-zr + root), wr * (-zr - root)], axis=1)
    numerator = (poles / wa) ** 2 + 2.0 * za * poles / wa + 1.0
    d = (poles / wr) ** 2 + 2.0 * zr * poles / wr + 1.0
    slope = tau * d + (tau * poles + 1.0) * (2.0 * poles / wr**2 + 2.0 * zr / wr)
    # Residues of G(s)/s at the poles of G (all simple and away from 0): (m, 3).
    residues = c * numerator / (poles * slope)
    a = np.exp(poles)
    z1 = np.exp(-1j * omega)
    first = 1.0 - z1
    fractions = 1.0 / (1.0 - a[:, :, None] * z1[None, None, :])
    if kind == "velocity":
        g = c + first * np.einsum("mp,mpk->mk", residues, fractions)
    else:
        rho = residues / poles
        g = c * z1 - first * rho.sum(axis=1, keepdims=True)
        g = g + first**2 * np.einsum("mp,mpk->mk", rho, fractions)
    return g * np.exp(-1j * omega[None, :] * delay)


@dataclass(frozen=True)
class TwoMassFit:
    """A two-mass model fitted to a compressed frequency response.

    Attributes
    ----------
    parameters : TwoMassParameters
        The modal form.
    stderr : dict
        One-sigma standard errors of every :data:`MODAL_NAMES` and :data:`PHYSICAL_NAMES`
        entry (their units), and of ``delay_s``; None where undefined (no scatter).
    delay_s : float
        Fitted delay, s.
    chi2_reduced : float or None
        Weighted residual sum of squares per degree of freedom; None without scatter.
    n_bins : int
        Bins used.
    correlation : dict
        Correlation coefficients of the modal estimates that matter for a design (``J_B``,
        ``f_ar_f_r``); None without scatter.
    """

    parameters: TwoMassParameters
    stderr: dict[str, float | None] = field(hash=False)
    delay_s: float
    chi2_reduced: float | None
    n_bins: int
    correlation: dict[str, float | None] = field(hash=False, default_factory=dict)

    def physical(self) -> dict[str, float]:
        """The physical parameters (:meth:`TwoMassParameters.physical`)."""
        return self.parameters.physical()

    def response(
        self, frequency_hz: np.ndarray, *, fs_hz: float, kind: str = "velocity"
    ) -> np.ndarray:
        """The fitted ZOH response (with its delay) at ``frequency_hz`` (Hz)."""
        return two_mass_response(
            frequency_hz, self.parameters, fs_hz=fs_hz, delay_s=self.delay_s, kind=kind
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict: every modal and physical value with its ``<name>_stderr``, the delay,
        the fit's chi-square and its correlations."""
        out: dict[str, Any] = {}
        values = {**{n: getattr(self.parameters, n) for n in MODAL_NAMES}, **self.physical()}
        for name, value in values.items():
            out[name] = float(value)
            out[f"{name}_stderr"] = _finite(self.stderr.get(name))
        out["delay_s"] = float(self.delay_s)
        out["delay_stderr_s"] = _finite(self.stderr.get("delay_s"))
        out["chi2_reduced"] = _finite(self.chi2_reduced)
        out["n_bins"] = int(self.n_bins)
        out["correlation"] = {k: _finite(v) for k, v in self.correlation.items()}
        return out


def _finite(value: float | None) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


#: Sanathanan-Koerner iterations of the rational start.
SK_ITERATIONS = 12
#: Residual standing for a non-finite model value (a start far outside the band).
BAD_RESIDUAL = 1e150
#: Step of the central differences of the Jacobian, in the log parameters (and samples).
JACOBIAN_STEP = 1e-6
#: Iterations each start gets before the best one is refined.
START_NFEV = 40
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
    best = _best_solution(omega, g, sigma, kind=kind, rigid=rigid, fs_hz=fs_hz, k=k,
                          fit_delay=fit_delay)  # fmt: skip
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
        first = _solve_modal(omega, g, sigma, rational, kind=kind, fit_delay=fit_delay)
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
        best = _solve_modal(omega, g, sigma, best.x_full, kind=kind, fit_delay=fit_delay)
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
    from ._fit import _response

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
    c, tau, wa, za, wr, zr = np.exp(x[:6])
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
