"""Identification from a closed-loop log of the reciprocating protocol (docs/protocol.md).

The log holds the total drive input ``u`` (the user's loop output plus the known test signal r)
and the position q, while the loop strokes the axis back and forth
(:class:`smcid.sigcomp._protocol.ReciprocatingProtocol`). The estimator:

1. **locates** the protocol in the log (the cross-correlation of u with the whole test signal;
   the signal is 0 between windows, so one lag fits best);
2. **checks every analysed period**: the position must advance in the stroke's direction over
   every L samples of the period (L the shortest lag at which the stroke speed stands 8 sigma
   above the encoder noise of a difference), by more than ``MIN_SPEED_SHARE`` (5 %) of the
   stroke speed; a period in which the velocity reversed, rested or came that close to zero is
   dropped, and the result says which periods were used and why any were not;
3. **compresses indirectly**: with the used periods from every stroke, of both directions,
   ``G = mean(Y_p) / mean(U_p)`` per DFT bin (Y the velocity, or the position difference
   ``(q[n] - q[n-1]) fs``). The synchronous means keep only what the known test signal r
   drives, so G is ``(Y/R) / (U/R)``, the two-stage (indirect) closed-loop estimate: the
   measurement noise the loop feeds back into u is not synchronous with r and leaves both
   means, so the loop does not bias G (the direct estimate ``Y conj(U) / |U|^2`` over the
   raw samples would tend to -1/controller where noise drives u). Within a period the
   velocity keeps one sign, so Coulomb friction and offset are constant forces there: they
   touch the 0 Hz bin only, which is not used;
4. **fits** the ZOH-exact ``k / (J s + B)`` (with a delay) to the bins, weighted by the
   variance ``var(mean(Y_p - G U_p)) / |mean(U_p)|^2`` (:mod:`smcid.identify._fit`);
5. **separates friction and offset** from the DC balance of every used period: over a period
   in periodic steady state ``J (v_end - v_start) = 0``, so
   ``F_p = k mean(u_p) - B (q_end - q_start) / T``; averaged per direction,
   ``F+ = Fc + offset`` and ``F- = -Fc + offset``, hence ``Fc = (F+ - F-)/2`` and
   ``offset = (F+ + F-)/2``, with standard errors from the period-to-period scatter and B's.

Why not IDIM per stroke: its least squares regress the force on filtered position derivatives,
and in closed loop the encoder noise reaches u through the loop, which correlates regressors
and residual (a bias that does not average out); the compression path uses only what the
known test signal excites, averaged over every stroke.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import signal as sps

from smcid._common.errors import DataError, InsufficientExcitationError
from smcid.sigcomp._protocol import ReciprocatingProtocol

from ._fit import FirstOrderFit, fit_first_order, zoh_response
from ._logs import AxisLog
from ._parameters import ParameterEstimate, ParameterView
from ._quality import fit_percent

#: The stroke speed must stand this many noise sigmas above the L-sample position difference.
SIGN_CHECK_SIGMAS = 8.0
#: A period is used when its speed stays above this share of the stroke speed V at every L-sample
#: difference. The friction force is one constant per direction only while the velocity keeps
#: clear of zero: a speed that dips to ~0 at the samples stops the axis between them (Coulomb
#: friction holds it), a nonlinearity the same in every stroke, so the strokes' scatter (the
#: variance) never shows it. Measured on two-mass axes in a PD loop (30 and 70 dB): periods whose
#: sampled speed fell to 0.1-0.2 % of V left residuals 46 times those of periods at 41 %, and
#: biased f_ar, f_r and the damping by 2-10 standard errors; periods at 7.6 % and above, none
#: detectable (docs/protocol.md).
MIN_SPEED_SHARE = 0.05
#: Above this share of the speed, the test signal's velocity swing is warned about.
SWING_WARNING = 0.8
#: Fewest strokes with used periods: the noise estimate is their scatter (see _indirect_response).
MIN_STROKES = 3
#: Below this many strokes the error bars rest on a rough noise estimate (warned).
RELIABLE_STROKES = 8


@dataclass(frozen=True)
class PeriodCheck:
    """The velocity-sign check of one analysed period.

    Attributes
    ----------
    stroke, period : int
        Stroke index and the period's index within its window (0-based).
    direction : int
        +1 or -1, the stroke's direction.
    start : int
        First sample of the period in the log.
    min_speed_share : float
        Smallest ``direction * (q[n+L] - q[n]) fs / L`` over the period, as a share of the
        protocol's speed (1 = no swing; <= 0: the velocity reversed or rested).
    used : bool
        The period's speed stayed above :data:`MIN_SPEED_SHARE` of V (it kept one velocity
        sign, clear of zero) and was analysed.
    """

    stroke: int
    period: int
    direction: int
    start: int
    min_speed_share: float
    used: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "stroke": self.stroke,
            "period": self.period,
            "direction": self.direction,
            "start": self.start,
            "min_speed_share": self.min_speed_share,
            "used": self.used,
        }


@dataclass(frozen=True)
class DirectionForce:
    """The constant force of one stroke direction: ``F = k mean(u) - B mean(v)``.

    Attributes
    ----------
    direction : int
        +1 or -1.
    force, force_stderr : float, float or None
        Mean over the direction's periods, N·m (N), and its standard error (None from one period).
    speed : float
        Mean velocity over those periods, rad/s (m/s).
    periods : int
        Periods averaged.
    """

    direction: int
    force: float
    force_stderr: float | None
    speed: float
    periods: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "direction": self.direction,
            "force": self.force,
            "force_stderr": self.force_stderr,
            "speed": self.speed,
            "periods": self.periods,
        }


@dataclass(frozen=True)
class ClosedLoopResult(ParameterView):
    """Estimates from a reciprocating-protocol log (parameters in the units of k·u).

    Attributes
    ----------
    parameters : ParameterEstimate
        J, B, Fc (the Coulomb level at the stroke speed) and offset with one-sigma standard
        errors; read as ``result.J``, ...
    delay_s : float
        Fitted delay, s.
    fit_percent : float
        NRMSE fit, % of the model's response to the averaged input period against the averaged
        output period (``fit_kind = "averaged_period"``).
    linear_fit : FirstOrderFit
        The ZOH fit to the indirect frequency response.
    frequency_hz, response, response_std : numpy.ndarray
        The indirect response G per bin (0 Hz and fs/2 excluded), in output units (rad/s or
        m/s, see ``response_kind``) per input unit, and its standard deviation.
    response_kind : str
        ``"velocity"`` or ``"position-difference"``.
    periods : tuple of PeriodCheck
        The check of every analysed period of the protocol.
    forces : tuple of DirectionForce
        The constant force per direction (one entry per direction with used periods).
    start : int
        Sample of the log at which the protocol starts.
    correlation : float
        Normalised correlation of the recorded input with the test signal at ``start``.
    check_lag : int
        L, samples, of the velocity-sign check.
    warnings : tuple of str
    """

    parameters: ParameterEstimate
    delay_s: float
    fit_percent: float
    linear_fit: FirstOrderFit
    frequency_hz: np.ndarray
    response: np.ndarray
    response_std: np.ndarray
    response_kind: str
    periods: tuple[PeriodCheck, ...]
    forces: tuple[DirectionForce, ...]
    start: int
    correlation: float
    check_lag: int
    warnings: tuple[str, ...]

    fit_kind = "averaged_period"
    estimator = "closed_loop_compression"

    @property
    def used_periods(self) -> tuple[PeriodCheck, ...]:
        """The periods analysed."""
        return tuple(p for p in self.periods if p.used)

    @property
    def velocity_swing(self) -> float:
        """Largest dip of the velocity below the speed over the used periods, share of V."""
        return max(1.0 - p.min_speed_share for p in self.used_periods)

    def diagnostics(self) -> dict[str, Any]:
        """JSON-safe figures for model.json ``diagnostics``."""
        swing = self.velocity_swing
        return {
            "estimator": self.estimator,
            "fit_kind": self.fit_kind,
            "response_kind": self.response_kind,
            "protocol": "reciprocating",
            "protocol_start_sample": self.start,
            "signal_correlation": self.correlation,
            "periods_total": len(self.periods),
            "periods_used": len(self.used_periods),
            "check_lag_samples": self.check_lag,
            "velocity_swing": swing,
            "amplitude_scale_for_half_swing": 0.5 / swing if swing > 0 else None,
            "periods": [p.to_dict() for p in self.periods],
            "direction_forces": [f.to_dict() for f in self.forces],
            "compression_fit": self.linear_fit.to_dict(),
        }


def locate_protocol(u: np.ndarray, protocol: ReciprocatingProtocol) -> tuple[int, float]:
    """The log sample at which ``protocol`` starts, and the normalised correlation there.

    The lag maximising the correlation of the recorded input with the whole test signal, over
    the lags at which the protocol fits in the log.

    Raises
    ------
    InsufficientExcitationError
        The log is shorter than the protocol.
    """
    total = protocol.total_samples
    if u.size < total:
        raise InsufficientExcitationError(
            f"the log has {u.size} samples but the protocol needs total_samples = {total}"
        )
    r = protocol.waveform()
    dots = sps.fftconvolve(u - u.mean(), r[::-1], mode="valid")
    start = int(np.argmax(dots))
    segment = u[start : start + total]
    norm = float(np.linalg.norm(segment - segment.mean()) * np.linalg.norm(r))
    return start, float(dots[start] / norm) if norm > 0 else 0.0


def _position(log: AxisLog) -> np.ndarray:
    """The log's position (rad, m): as logged, or the running sum of a velocity log."""
    if log.output_kind == "velocity":
        return np.concatenate([[0.0], np.cumsum(log.y[:-1])]) / log.fs_hz
    return log.y


def _velocity(log: AxisLog) -> np.ndarray:
    """The response the fit uses: the velocity as logged, or ``(q[n] - q[n-1]) fs``."""
    if log.output_kind == "velocity":
        return log.y
    return np.diff(log.y, prepend=log.y[0]) * log.fs_hz


def _check_lag(q: np.ndarray, protocol: ReciprocatingProtocol) -> int:
    """L: samples over which the stroke advances 8 sigma of a noisy position difference."""
    # Noise of one position sample from the second differences (robust: median absolute value)
    d2 = np.diff(q, 2)
    sigma = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
    lag = math.ceil(SIGN_CHECK_SIGMAS * math.sqrt(2.0) * sigma * protocol.fs_hz / protocol.speed)
    return int(min(max(lag, 1), max(protocol.n_samples // 16, 1)))


def check_periods(
    q: np.ndarray, protocol: ReciprocatingProtocol, start: int, lag: int
) -> tuple[PeriodCheck, ...]:
    """The velocity-sign check of every analysed period (see the module notes, step 2).

    Parameters
    ----------
    q : numpy.ndarray
        Position over the whole log, rad (m).
    protocol : ReciprocatingProtocol
    start : int
        Log sample at which the protocol starts.
    lag : int
        L, samples.
    """
    n = protocol.n_samples
    checks = []
    for window in protocol.windows:
        for index in range(window.periods):
            first = start + window.period_start(index, n)
            segment = q[first : first + n + 1]
            advance = window.direction * (segment[lag:] - segment[:-lag])
            share = float(advance.min()) * protocol.fs_hz / (lag * protocol.speed)
            checks.append(
                PeriodCheck(
                    window.stroke, index, window.direction, first, share, share > MIN_SPEED_SHARE
                )
            )
    return tuple(checks)


def _indirect_response(
    u: np.ndarray, y: np.ndarray, groups: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``G = mean(Y)/mean(U)`` over periods (rows), its variance, and the mean spectra.

    The variance of ``mean(Y) - G mean(U)`` comes from the scatter of the stroke means
    (``groups`` labels each row's stroke), not of single periods: within a stroke, what the
    plant's state leaks into a period's spectrum from its start and end telescopes over
    consecutive periods, so single periods overstate the noise of their mean, while strokes
    are independent. It is kept per bin, not smoothed over neighbours: that leak concentrates
    below the plant's corner frequency, in the few bins that carry B. With W strokes the
    per-bin estimate has W - 1 complex degrees of freedom; it is scaled by ``(W-1)/(W-2)``,
    the mean of the inverse of such an estimate, so that the fit's standard errors, which rest
    on its inverse, are not too small on average. Divided by the exact ``|mean(U)|^2``.
    """
    u_spectra = np.fft.rfft(u, axis=-1)
    y_spectra = np.fft.rfft(y, axis=-1)
    u_mean = u_spectra.mean(axis=0)
    y_mean = y_spectra.mean(axis=0)
    power = u_mean.real**2 + u_mean.imag**2
    g = np.zeros_like(y_mean)
    np.divide(y_mean, u_mean, out=g, where=power > 0)
    residual = y_spectra - g * u_spectra
    labels = np.unique(groups)
    share = np.array([np.count_nonzero(groups == label) for label in labels]) / groups.size
    means = np.stack([residual[groups == label].mean(axis=0) for label in labels])
    strokes = labels.size
    # W/(W-1): the variance of a mean of W; (W-1)/(W-2): the mean of the inverse estimate.
    scale = strokes / (strokes - 2)
    noise = scale * np.einsum("w,wk->k", share**2, means.real**2 + means.imag**2)
    variance = np.full_like(noise, np.inf)
    np.divide(noise, power, out=variance, where=power > 0)
    return g, variance, u_mean, y_mean


def _direction_forces(
    u: np.ndarray, q_span: np.ndarray, directions: np.ndarray, *, k: float, B: float, T: float
) -> tuple[DirectionForce, ...]:
    """Per direction: the mean of ``F_p = k mean(u_p) - B (q_end - q_start)/T``."""
    speed = q_span / T
    force = k * u.mean(axis=-1) - B * speed
    out = []
    for direction in (1, -1):
        pick = directions == direction
        count = int(np.count_nonzero(pick))
        if count == 0:
            continue
        stderr = float(np.std(force[pick], ddof=1) / math.sqrt(count)) if count > 1 else None
        out.append(
            DirectionForce(
                direction, float(force[pick].mean()), stderr, float(speed[pick].mean()), count
            )
        )
    return tuple(out)


def _friction(
    forces: tuple[DirectionForce, ...], B_stderr: float | None
) -> tuple[float, float | None, float, float | None]:
    """Fc, its stderr, offset, its stderr from the two directions' forces."""
    pos, neg = forces
    fc = 0.5 * (pos.force - neg.force)
    offset = 0.5 * (pos.force + neg.force)
    if pos.force_stderr is None or neg.force_stderr is None:
        return fc, None, offset, None
    scatter = 0.5 * math.hypot(pos.force_stderr, neg.force_stderr)
    b_err = 0.0 if B_stderr is None else B_stderr
    # dF/dB = -speed per direction; Fc and offset take half the difference and the sum.
    fc_b = 0.5 * (pos.speed - neg.speed) * b_err
    off_b = 0.5 * (pos.speed + neg.speed) * b_err
    return fc, math.hypot(scatter, fc_b), offset, math.hypot(scatter, off_b)


@dataclass(frozen=True, eq=False)
class ClosedLoopMeasurement:
    """Steps 1-3 of the module notes: the checked periods and the indirect response.

    Attributes
    ----------
    start, correlation, check_lag : int, float, int
        Where the protocol starts in the log, the correlation there, and L (samples).
    periods : tuple of PeriodCheck
        The check of every analysed period.
    frequency_hz : numpy.ndarray
        Bins 0..N/2, Hz.
    response, variance : numpy.ndarray
        ``G = mean(Y)/mean(U)`` per bin and its variance (inf where the input has no power).
    u_mean, y_mean : numpy.ndarray
        The mean input and output spectra of the used periods.
    u : numpy.ndarray
        The used periods of the input, (P, N), input units.
    q_span : numpy.ndarray
        Position travelled over each used period, (P,), rad (m).
    kind : str
        ``"velocity"`` or ``"position-difference"``.
    """

    start: int
    correlation: float
    check_lag: int
    periods: tuple[PeriodCheck, ...]
    frequency_hz: np.ndarray
    response: np.ndarray
    variance: np.ndarray
    u_mean: np.ndarray
    y_mean: np.ndarray
    u: np.ndarray
    q_span: np.ndarray
    kind: str

    @property
    def used(self) -> tuple[PeriodCheck, ...]:
        """The periods analysed."""
        return tuple(p for p in self.periods if p.used)

    @property
    def fs_hz(self) -> float:
        """Sample rate, Hz."""
        return 2.0 * float(self.frequency_hz[-1])

    def bins(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Frequency (Hz), response and its standard deviation without 0 Hz and fs/2."""
        f = self.frequency_hz
        keep = (f > 0) & (f < f[-1])
        return f[keep], self.response[keep], np.sqrt(self.variance[keep])


def measure_closed_loop(log: AxisLog, protocol: ReciprocatingProtocol) -> ClosedLoopMeasurement:
    """Locate the protocol, check its periods and compress the used ones (module steps 1-3).

    Raises
    ------
    DataError
        Sampling rates differ.
    InsufficientExcitationError
        The log is shorter than the protocol, or fewer than :data:`MIN_STROKES` strokes hold a
        period that kept one velocity sign (the message says how to resize the protocol).
    """
    if abs(log.fs_hz - protocol.fs_hz) > 1e-6 * protocol.fs_hz:
        raise DataError(
            f"log sampled at {log.fs_hz:g} Hz but the protocol at fs_hz={protocol.fs_hz:g} Hz"
        )
    start, correlation = locate_protocol(log.u, protocol)
    q = _position(log)
    lag = _check_lag(q[start : start + protocol.total_samples], protocol)
    checks = check_periods(q, protocol, start, lag)
    used = [c for c in checks if c.used]
    strokes_used = len({c.stroke for c in used})
    if strokes_used < MIN_STROKES:
        worst = min(c.min_speed_share for c in checks)
        raise InsufficientExcitationError(
            f"axis {log.name!r}: {len(used)} of {len(checks)} periods, in {strokes_used} "
            f"stroke(s), kept one velocity sign clear of zero (the velocity fell to {worst:.2f} x "
            f"the speed, below {MIN_SPEED_SHARE:g}; "
            f"the noise estimate needs {MIN_STROKES} strokes): lower the amplitude "
            f"({protocol.signal.amplitude:g}) or raise the speed ({protocol.speed:g})"
        )
    n = protocol.n_samples
    firsts = np.array([c.start for c in used])
    rows = firsts[:, None] + np.arange(n)
    u = log.u[rows]
    kind = "velocity" if log.output_kind == "velocity" else "position-difference"
    strokes = np.array([c.stroke for c in used])
    g, variance, u_mean, y_mean = _indirect_response(u, _velocity(log)[rows], strokes)
    return ClosedLoopMeasurement(
        start=start,
        correlation=correlation,
        check_lag=lag,
        periods=checks,
        frequency_hz=np.arange(n // 2 + 1) * (log.fs_hz / n),
        response=g,
        variance=variance,
        u_mean=u_mean,
        y_mean=y_mean,
        u=u,
        q_span=q[firsts + n] - q[firsts],
        kind=kind,
    )


def identify_closed_loop(
    log: AxisLog,
    protocol: ReciprocatingProtocol,
    *,
    k: float = 1.0,
    friction: bool = True,
    fit_delay: bool = True,
) -> ClosedLoopResult:
    """Identify J, B, Fc and offset from a log of the reciprocating protocol.

    Parameters
    ----------
    log : AxisLog
        Validated log: u the total drive input (loop output plus test signal, input units),
        y the position (rad, m) or velocity (rad/s, m/s).
    protocol : ReciprocatingProtocol
        The protocol played (signal.json).
    k : float
        Drive gain, N·m (N) per input unit; 1 for parameters per unit input.
    friction : bool
        Estimate Fc and offset (else both are 0).
    fit_delay : bool
        Fit a delay.

    Returns
    -------
    ClosedLoopResult
        J, B, Fc and offset with their standard errors (in the units of k·u), the delay (s),
        the fit (%), the first-order fit, the measured response bins, the periods used, the
        force per direction and the warnings.

    Raises
    ------
    DataError
        Sampling rates differ.
    InsufficientExcitationError
        See :func:`measure_closed_loop`.
    """
    m = measure_closed_loop(log, protocol)
    freq, n = m.frequency_hz, protocol.n_samples
    lin = fit_first_order(
        freq, m.response, fs_hz=log.fs_hz, variance=m.variance, mask=np.isfinite(m.variance),
        k=k, kind=m.kind, fit_delay=fit_delay, smoothing_bins=0,
    )  # fmt: skip
    directions = np.array([c.direction for c in m.used])
    forces = _direction_forces(m.u, m.q_span, directions, k=k, B=lin.B, T=n / log.fs_hz)
    fc, fc_err, off, off_err = 0.0, None, 0.0, None
    if friction and len(forces) == 2:
        fc, fc_err, off, off_err = _friction(forces, lin.B_stderr)
    elif friction:
        force = forces[0]
        fc, fc_err = force.direction * force.force, force.force_stderr
    f_keep, g_keep, std_keep = m.bins()
    fit = _period_fit(lin, m.u_mean, m.y_mean, freq, fs_hz=log.fs_hz, k=k, kind=m.kind)
    parameters = ParameterEstimate(
        J=lin.J,
        B=lin.B,
        Fc=fc,
        offset=off,
        J_stderr=lin.J_stderr,
        B_stderr=lin.B_stderr,
        Fc_stderr=fc_err,
        offset_stderr=off_err,
    )
    return ClosedLoopResult(
        parameters=parameters,
        delay_s=lin.delay_s,
        fit_percent=fit,
        linear_fit=lin,
        frequency_hz=f_keep,
        response=g_keep,
        response_std=std_keep,
        response_kind=m.kind,
        periods=m.periods,
        forces=forces,
        start=m.start,
        correlation=m.correlation,
        check_lag=m.check_lag,
        warnings=_warnings(m.periods, forces, protocol),
    )


def _period_fit(
    lin: FirstOrderFit,
    u_mean: np.ndarray,
    y_mean: np.ndarray,
    freq: np.ndarray,
    *,
    fs_hz: float,
    k: float,
    kind: str,
) -> float:
    """NRMSE fit (%) of the model driven by the averaged input period, 0 Hz left out.

    Compared as positions (the running sum of the response, each less its mean), as the
    compression path does, so that the score reflects the model rather than differentiated
    encoder noise.
    """
    model = zoh_response(freq, J=lin.J, B=lin.B, fs_hz=fs_hz, k=k, delay_s=lin.delay_s, kind=kind)
    predicted = model * u_mean
    predicted[0] = 0.0
    measured = y_mean.copy()
    measured[0] = 0.0
    n = 2 * (freq.size - 1)
    # The zero-mean periodic velocity integrates to a periodic position.
    positions = [np.cumsum(np.fft.irfft(x, n=n)) for x in (measured, predicted)]
    return fit_percent(*(x - x.mean() for x in positions))


def _warnings(
    checks: tuple[PeriodCheck, ...],
    forces: tuple[DirectionForce, ...],
    protocol: ReciprocatingProtocol,
) -> tuple[str, ...]:
    out = []
    dropped = [c for c in checks if not c.used]
    if dropped:
        names = ", ".join(f"stroke {c.stroke} period {c.period}" for c in dropped)
        out.append(
            f"{len(dropped)} of {len(checks)} periods dropped: the velocity reversed, rested or "
            f"fell below {100 * MIN_SPEED_SHARE:g} % of the speed in them ({names}); lower the "
            f"test amplitude or raise the speed"
        )
    used = [c for c in checks if c.used]
    swing = max(1.0 - c.min_speed_share for c in used)
    if swing > SWING_WARNING:
        out.append(
            f"the test signal's velocity swing reaches {swing:.2f} x the speed "
            f"({protocol.speed:g}): close to reversing; scale the amplitude by about "
            f"{0.5 / swing:.2f}"
        )
    strokes = len({c.stroke for c in used})
    if strokes < RELIABLE_STROKES:
        out.append(
            f"the noise estimate (and so the standard errors) rests on the scatter of "
            f"{strokes} strokes; {RELIABLE_STROKES} or more make it reliable"
        )
    if len(forces) == 1:
        out.append(
            "only one stroke direction kept one velocity sign: Coulomb friction and offset act "
            "as one constant force, reported as Fc (offset assumed 0)"
        )
    return tuple(out)
