"""ZOH-exact fit of J, B and a delay to a compressed (circular) frequency response.

Plant ``k / (J s + B)`` from u to velocity, input held over each sample (ZOH), ``a = exp(-B Ts/J)``,
``c = k / B``. With the sigcomp convention (u[n] held over [n Ts, (n+1) Ts), y[n] sampled at
n Ts, IR sample n = lag n) the exact discrete responses are

* sampled velocity: ``g[n] = c (1 - a) a^(n-1)`` for n >= 1, ``g[0] = 0``, i.e.
  ``G(z) = c (1 - a) z^-1 / (1 - a z^-1)``;
* position difference ``(q[n] - q[n-1]) / Ts`` (a position log differentiated consistently):
  ``g[1] = c (1 - tau (1 - a) / Ts)``, ``g[n] = c tau (1 - a)^2 a^(n-2) / Ts`` for n >= 2.

The circular impulse response of a periodic measurement is the time-aliased ``sum_p g[n + pN]``
(the ``1 / (1 - a^N)`` wrap); its DFT equals the DTFT of g at the bin frequencies *exactly*, so
fitting those closed forms at the bins accounts for the wrap with no approximation.
The DC bin is never used: a velocity bias makes Coulomb friction and any offset a constant
force, which only moves the mean. The delay is modelled as a linear phase ``exp(-j w d)``.

Bins are weighted by the inverse of their variance from the period-to-period scatter, smoothed
over neighbouring bins (the noise spectrum is smooth, a per-bin variance from a few periods is
not); the covariance of the estimates is the inverse weighted normal matrix, scaled up by the
reduced chi-square when the model does not explain the data to within the noise (a misfit
significant at 3 sigma of the chi-square's spread).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize

from smcid._common.errors import InsufficientExcitationError

from ._parameters import ParameterEstimate, ParameterView

RESPONSE_KINDS = ("velocity", "position-difference")
#: Half width (bins) of the moving average applied to the per-bin noise variance.
VARIANCE_SMOOTHING_BINS = 16
#: The fewest bins the initial guess of a rigid fit retries on (:func:`_initial_guess`).
GUESS_MIN_BINS = 8


@dataclass(frozen=True)
class FirstOrderFit(ParameterView):
    """J, B and delay fitted to a frequency response (parameters in the units of k·u).

    Attributes
    ----------
    parameters : ParameterEstimate
        J and B (per unit input when k = 1) with their one-sigma standard errors (None when
        no scatter was available); Fc = offset = 0, not fitted (a constant force moves only
        the DC bin, which the fit leaves out). Read as ``fit.J``, ...
    delay_s : float
        Fitted delay, s.
    delay_stderr_s : float or None
        Its standard error, s.
    chi2_reduced : float or None
        Weighted residual sum of squares per degree of freedom (about 1 when the noise explains
        the misfit); None without scatter.
    n_bins : int
        Bins used.
    correlation_J_B : float or None
        Correlation coefficient of the J and B estimates.
    """

    parameters: ParameterEstimate
    delay_s: float
    delay_stderr_s: float | None
    chi2_reduced: float | None
    n_bins: int
    correlation_J_B: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict: J, B, their standard errors and every other field."""
        p = self.parameters
        return {
            "J": p.J,
            "B": p.B,
            "J_stderr": p.J_stderr,
            "B_stderr": p.B_stderr,
            "delay_s": self.delay_s,
            "delay_stderr_s": self.delay_stderr_s,
            "chi2_reduced": self.chi2_reduced,
            "n_bins": self.n_bins,
            "correlation_J_B": self.correlation_J_B,
        }


def zoh_response(
    frequency_hz: np.ndarray,
    *,
    J: float,
    B: float,
    fs_hz: float,
    k: float = 1.0,
    delay_s: float = 0.0,
    kind: str = "velocity",
) -> np.ndarray:
    """Exact discrete (ZOH) frequency response of ``k / (J s + B)`` at ``frequency_hz``.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Frequencies, Hz (below fs/2).
    J, B : float
        Inertia (kg·m² or per unit input) and damping.
    fs_hz : float
        Sampling rate, Hz.
    k : float
        Drive gain.
    delay_s : float
        Extra delay, s (linear phase).
    kind : str
        ``"velocity"`` (sampled velocity) or ``"position-difference"`` (first difference of the
        sampled position divided by Ts).

    Returns
    -------
    numpy.ndarray
        Complex response in output units per input unit.
    """
    return _response(
        2.0 * np.pi * np.asarray(frequency_hz, dtype=float) / fs_hz,
        c=k / B,
        tau_samples=J / B * fs_hz,
        delay_samples=delay_s * fs_hz,
        kind=kind,
    )


def _response(
    omega: np.ndarray, *, c: float, tau_samples: float, delay_samples: float, kind: str
) -> np.ndarray:
    """Response at normalised angular frequency omega (rad/sample); tau in samples."""
    a = math.exp(-1.0 / tau_samples)
    z1 = np.exp(-1j * omega)
    if kind == "velocity":
        g = c * (1.0 - a) * z1 / (1.0 - a * z1)
    else:
        first = 1.0 - tau_samples * (1.0 - a)
        g = c * (first * z1 + tau_samples * (1.0 - a) ** 2 * z1 * z1 / (1.0 - a * z1))
    return g * np.exp(-1j * omega * delay_samples)


def fit_first_order(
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
) -> FirstOrderFit:
    """Fit J, B (and a delay) of ``k / (J s + B)`` to a measured ZOH frequency response.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Bin frequencies, Hz, shape (K,) (bins 0..N/2 of a DFT; the 0 Hz and fs/2 bins are skipped).
    response : numpy.ndarray
        Complex response per bin, output units per input unit.
    fs_hz : float
        Sampling rate, Hz.
    variance : numpy.ndarray, optional
        ``E|G_hat - G|^2`` per bin; equal weights (and no standard errors) when None.
    mask : numpy.ndarray, optional
        Usable bins (True).
    k : float
        Drive gain (parameters in the units of k·u).
    kind : str
        ``"velocity"`` or ``"position-difference"`` (see the module notes).
    fit_delay : bool
        Fit a delay (linear phase); otherwise it is fixed at 0.
    smoothing_bins : int
        Half width (bins) of the moving average applied to ``variance``; 0 for a variance
        that is already what each bin should weigh (e.g. a per-bin noise estimate divided by
        an exact input power).

    Raises
    ------
    InsufficientExcitationError
        Fewer than 8 usable bins or no decaying first-order response found.
    """
    if kind not in RESPONSE_KINDS:
        raise ValueError(f"kind={kind!r} must be one of {', '.join(RESPONSE_KINDS)}")
    f = np.asarray(frequency_hz, dtype=float)
    response = np.asarray(response, dtype=complex)
    use = _usable_bins(f, fs_hz, mask)
    g = response[use]
    omega = 2.0 * np.pi * f[use] / fs_hz
    sigma = _bin_sigma(variance, use, g, smoothing_bins)
    starts = {0, _delay_guess(response, kind)} if fit_delay else {0}
    best = _solve(omega, g, sigma, starts=sorted(starts), kind=kind, fit_delay=fit_delay)
    return _to_fit(best, k=k, fs_hz=fs_hz, fit_delay=fit_delay, weighted=variance is not None)


def _usable_bins(f: np.ndarray, fs_hz: float, mask: np.ndarray | None) -> np.ndarray:
    """Bins strictly between 0 Hz and fs/2 that ``mask`` keeps; at least 8 of them."""
    use = (f > 0) & (f < 0.5 * fs_hz)
    if mask is not None:
        use &= np.asarray(mask, dtype=bool)
    if np.count_nonzero(use) < 8:
        raise InsufficientExcitationError(
            f"only {np.count_nonzero(use)} usable frequency bins (need 8): "
            f"too much masked for low input energy or coherence"
        )
    return use


def _bin_sigma(
    variance: np.ndarray | None,
    use: np.ndarray,
    g: np.ndarray,
    smoothing_bins: int = VARIANCE_SMOOTHING_BINS,
) -> np.ndarray:
    """Standard deviation of the real and of the imaginary part of each used bin (1 without a
    variance): the per-bin variance smoothed over neighbouring bins (see the module notes)."""
    if variance is None:
        return np.ones(g.size)
    smoothed = _smooth(np.asarray(variance, dtype=float), smoothing_bins)[use]
    # Noise-free data still need finite weights: floor at a 1e-9 relative error.
    floor = (1e-9 * float(np.max(np.abs(g)))) ** 2
    return np.sqrt(np.maximum(smoothed, floor) / 2.0)


def _solve(
    omega: np.ndarray,
    g: np.ndarray,
    sigma: np.ndarray,
    *,
    starts: list[int],
    kind: str,
    fit_delay: bool,
) -> Any:
    """Levenberg-Marquardt on ``(ln c, ln tau, delay)`` from each delay in ``starts``
    (samples); the solution of least cost (a ``scipy.optimize.OptimizeResult``)."""
    c0, tau0 = _initial_guess(omega, g, sigma)

    def residual(p: np.ndarray) -> np.ndarray:
        model = _response(
            omega,
            c=math.exp(p[0]),
            tau_samples=math.exp(p[1]),
            delay_samples=p[2] if fit_delay else 0.0,
            kind=kind,
        )
        r = (g - model) / sigma
        return np.concatenate([r.real, r.imag])

    solutions = [
        optimize.least_squares(
            residual, np.array([math.log(c0), math.log(tau0), float(d0)]), method="lm"
        )
        for d0 in starts
    ]
    return min(solutions, key=lambda sol: sol.cost)


def _delay_guess(response: np.ndarray, kind: str) -> int:
    """Integer delay (samples) from the impulse-response peak (lag 1, or 2 for a difference)."""
    ir = np.fft.irfft(np.where(np.isfinite(response), response, 0.0))
    peak = int(np.argmax(ir[: max(ir.size // 4, 2)]))
    return max(peak - (1 if kind == "velocity" else 2), 0)


def _smooth(values: np.ndarray, half_width: int) -> np.ndarray:
    """Centred moving average, shrinking at the ends."""
    if half_width <= 0 or values.size < 3:
        return values
    csum = np.concatenate([[0.0], np.cumsum(values)])
    idx = np.arange(values.size)
    lo = np.clip(idx - half_width, 0, values.size)
    hi = np.clip(idx + half_width + 1, 0, values.size)
    return (csum[hi] - csum[lo]) / (hi - lo)


def _initial_guess(
    omega: np.ndarray, g: np.ndarray, sigma: np.ndarray | None = None
) -> tuple[float, float]:
    """c and tau (samples) from the equation error ``G (1 + j w tau) = c`` (continuous model).

    When the band of the guess holds a resonance pair (a flexible axis, docs/method.md §12)
    or its lowest bins are noisy, the equation error can give a negative tau or gain; the guess
    is then retried on the lower half of the band, down to :data:`GUESS_MIN_BINS` bins, and
    then with each bin weighted by ``1 / sigma`` (its noise): it is only a start for the
    nonlinear fit, and the rigidity check judges the fit that follows. When no band gives a
    decaying response, the error names the first band's figures (a reversed sign stays one).
    """
    top = min(0.5, 4.0 * omega[0] + 0.2)
    c0, tau0 = _equation_error_guess(omega, g, top)
    first = (c0, tau0)
    tops = [top]
    while not (c0 > 0 and tau0 > 0) and np.count_nonzero(omega < 0.5 * top) >= GUESS_MIN_BINS:
        top *= 0.5
        tops.append(top)
        c0, tau0 = _equation_error_guess(omega, g, top)
    for top in tops if sigma is not None and not (c0 > 0 and tau0 > 0) else ():
        c0, tau0 = _equation_error_guess(omega, g, top, weight=1.0 / sigma)
        if c0 > 0 and tau0 > 0:
            break
    if not (np.isfinite(c0) and np.isfinite(tau0)) or c0 <= 0 or tau0 <= 0:
        c0, tau0 = first
        raise InsufficientExcitationError(
            f"no decaying first-order response found (initial c={c0:.3g}, tau={tau0:.3g} "
            f"samples): {_guess_problem(c0, tau0)}"
        )
    return float(c0), max(float(tau0), 0.05)


def _equation_error_guess(
    omega: np.ndarray, g: np.ndarray, top: float, *, weight: np.ndarray | None = None
) -> tuple[float, float]:
    """The equation-error c and tau (samples) over the bins below ``top`` (rad/sample), each
    row weighted by ``weight`` when given."""
    low = omega < top
    w = np.ones(np.count_nonzero(low)) if weight is None else weight[low]
    a_mat = np.column_stack([w, -1j * omega[low] * g[low] * w])
    a_real = np.vstack([a_mat.real, a_mat.imag])
    b_real = np.concatenate([(g[low] * w).real, (g[low] * w).imag])
    (c0, tau0), *_ = np.linalg.lstsq(a_real, b_real, rcond=None)
    return float(c0), float(tau0)


def _guess_problem(c0: float, tau0: float) -> str:
    """The likely cause of a failed initial guess, in the user's terms."""
    if not (np.isfinite(c0) and np.isfinite(tau0)):
        return "the compressed response is not finite (an output that does not vary?)"
    if c0 <= 0:
        return (
            "its low-frequency gain is negative: the input and the output have opposite signs "
            "(an encoder or drive wired in reverse?)"
        )
    return (
        "it grows or oscillates instead of decaying: not a first-order axis driven open loop "
        "(a closed-loop log? a wrong --output-kind?); try --method idim"
    )


def _to_fit(sol: Any, *, k: float, fs_hz: float, fit_delay: bool, weighted: bool) -> FirstOrderFit:
    ln_c, ln_tau, d = sol.x
    c, tau_s = math.exp(ln_c), math.exp(ln_tau) / fs_hz
    B = k / c
    J = B * tau_s
    n_res = sol.fun.size
    n_par = 3 if fit_delay else 2
    chi2 = float(2.0 * sol.cost / max(n_res - n_par, 1))
    jac = sol.jac if fit_delay else sol.jac[:, :2]
    delay_s = d / fs_hz if fit_delay else 0.0
    if not weighted:
        return FirstOrderFit(
            parameters=ParameterEstimate(J=J, B=B),
            delay_s=delay_s,
            delay_stderr_s=None,
            chi2_reduced=None,
            n_bins=n_res // 2,
            correlation_J_B=None,
        )
    dof = max(n_res - n_par, 1)
    # Inflate by the reduced chi-square only when the misfit is significant (3 sigma of its
    # sampling spread), so that noise alone does not widen the intervals.
    inflation = chi2 if chi2 > 1.0 + 3.0 * math.sqrt(2.0 / dof) else 1.0
    cov = np.linalg.pinv(jac.T @ jac) * inflation
    var_ln_b = cov[0, 0]
    var_ln_j = cov[0, 0] + cov[1, 1] - 2.0 * cov[0, 1]
    cov_ln_j_ln_b = cov[0, 0] - cov[0, 1]
    correlation = cov_ln_j_ln_b / math.sqrt(var_ln_j * var_ln_b) if var_ln_j > 0 else None
    return FirstOrderFit(
        parameters=ParameterEstimate(
            J=J, B=B, J_stderr=J * math.sqrt(var_ln_j), B_stderr=B * math.sqrt(var_ln_b)
        ),
        delay_s=delay_s,
        delay_stderr_s=math.sqrt(cov[2, 2]) / fs_hz if fit_delay else None,
        chi2_reduced=chi2,
        n_bins=n_res // 2,
        correlation_J_B=correlation,
    )
