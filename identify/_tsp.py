"""The signal-compression path: a log of a known periodic test signal -> J, B, delay, friction.

Steps:

1. find where the excitation starts in the log (normalised cross-correlation with one period)
   and cut ``(warmup + periods) * N`` samples from there;
2. position logs are differentiated consistently, ``(q[n] - q[n-1]) / Ts``, a linear operation
   whose exact ZOH response is known (see :mod:`smcid.identify._fit`);
3. compress with the ideal inverse filter when the recorded input reproduces the signal (within
   ``input_tolerance``), else deconvolve by the measured input (a real drive saturates, a
   current loop filters);
4. fit the ZOH-exact first-order response (and a delay) to every bin but DC, weighted by the
   period-to-period scatter. Coherence masking is *not* applied to the fit: which bins survive
   it depends on the noise, and that biases J (the mask is kept for plots);
5. friction: if the velocity keeps one sign (velocity-biased protocol), Coulomb friction and the
   offset are one constant force ``F0 = k mean(u) - B mean(v)`` (exact for a periodic steady
   state); it is reported as Fc (offset 0), since the two cannot be separated with one sign.
   If the velocity reverses, friction acts as extra damping and biases the linear fit: a warning
   is raised and a joint time-domain fit of J, B, Fc and offset (the IDIM regression on the same
   log) is run; when its Fc is significant (> 3 sigma and > 1 % of the RMS drive force) it
   replaces the compression estimates.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy import signal as sps

from smcid._common.errors import DataError, InsufficientExcitationError
from smcid.sigcomp._averaging import synchronous_average
from smcid.sigcomp._compress import CompressionResult, compress
from smcid.sigcomp._signals import ExcitationSignal

from ._fit import FirstOrderFit, fit_first_order
from ._idim import IdimResult, identify_idim
from ._logs import AxisLog
from ._parameters import ParameterEstimate, ParameterView
from ._quality import fit_percent

#: Relative RMS difference between recorded and ideal input below which the ideal filter is used.
INPUT_TOLERANCE = 0.01
#: Normalised correlation with one period above which the log is taken to contain the signal.
MATCH_CORRELATION = 0.3
#: Coulomb friction counts as significant above this many standard errors and above this share
#: of the RMS drive force (the model error of a noise-free fit is not friction).
FRICTION_SIGMAS = 3.0
FRICTION_SHARE = 0.01
#: Input-energy floor of the compression mask, dB below the strongest non-DC bin (sigcomp's
#: default; a DC bias no longer sets it). Named so that the Bode plots mask the bins the fit does.
ENERGY_FLOOR_DB = -40.0


@dataclass(frozen=True)
class SignalMatch:
    """Where and how well an excitation signal appears in a recorded input.

    Attributes
    ----------
    start : int
        Sample index of the first warm-up sample in the log.
    correlation : float
        Normalised correlation of the recorded input with one period (1 = identical shape).
    input_error : float
        RMS of (recorded - ideal) over RMS of the ideal zero-mean part, over the whole excitation.
    fits : bool
        The log holds the whole excitation from ``start``.
    """

    start: int
    correlation: float
    input_error: float
    fits: bool


@dataclass(frozen=True)
class TspResult(ParameterView):
    """Estimates of the signal-compression path (parameters in the units of k·u).

    Attributes
    ----------
    parameters : ParameterEstimate
        Final J, B, Fc and offset with their one-sigma standard errors (see the module notes
        for which estimator produced them); read as ``result.J``, ...
    delay_s : float
        Fitted delay, s.
    fit_percent : float
        NRMSE fit, %; ``fit_kind`` says of what.
    fit_kind : str
        ``"simulation"`` (the model simulated on the recorded input and compared with the log:
        a velocity log as the synchronous average of its steady periods, a position log as
        detrended position, so that differentiated encoder noise does not swamp the score of a
        good model; see :func:`_simulation_fit`) or ``"force_prediction"`` (joint friction fit).
    estimator : str
        ``"compression"`` or ``"joint_time_domain"``.
    compression : CompressionResult
        The compressed response (for Bode plots).
    linear_fit : FirstOrderFit
        The ZOH fit to the compressed response.
    friction_fit : IdimResult or None
        The joint time-domain fit, when the velocity reverses.
    match : SignalMatch
        Where the signal was found.
    response_kind : str
        ``"velocity"`` or ``"position-difference"``.
    velocity_reverses : bool
        The measured velocity changes sign during the measured periods.
    warnings : tuple of str
    """

    parameters: ParameterEstimate
    delay_s: float
    fit_percent: float
    fit_kind: str
    estimator: str
    compression: CompressionResult
    linear_fit: FirstOrderFit
    friction_fit: IdimResult | None
    match: SignalMatch
    response_kind: str
    velocity_reverses: bool
    warnings: tuple[str, ...]

    def diagnostics(self) -> dict[str, Any]:
        """JSON-safe figures for model.json ``diagnostics``."""
        out: dict[str, Any] = {
            "estimator": self.estimator,
            "fit_kind": self.fit_kind,
            "compression_mode": self.compression.mode,
            "response_kind": self.response_kind,
            "signal_start_sample": self.match.start,
            "signal_correlation": self.match.correlation,
            "input_error": self.match.input_error,
            "periods": self.compression.periods,
            "n_samples_per_period": self.compression.n_samples,
            "ir_noise_std": self.compression.noise_std,
            "velocity_reverses": self.velocity_reverses,
            "compression_fit": self.linear_fit.to_dict(),
            "compression_notes": list(self.compression.notes),
        }
        if self.friction_fit is not None:
            out["joint_fit"] = self.friction_fit.to_dict()
        return out


def match_signal(u: np.ndarray, excitation: ExcitationSignal) -> SignalMatch:
    """Locate ``excitation`` in the recorded input ``u`` (same unit as the signal).

    The earliest lag whose normalised correlation with one period is within 1 % of the best one
    is taken, so that the warm-up period (identical to the others) is not skipped.
    """
    n = excitation.n_samples
    total = excitation.total_samples
    period = excitation.period - excitation.period.mean()
    if u.size < n:
        return SignalMatch(start=0, correlation=0.0, input_error=math.inf, fits=False)
    last = max(u.size - total, 0) if u.size >= total else u.size - n
    dots = sps.fftconvolve(u[: last + n], period[::-1], mode="valid")
    csum = np.concatenate([[0.0], np.cumsum(u[: last + n])])
    csum2 = np.concatenate([[0.0], np.cumsum(u[: last + n] ** 2)])
    sums = csum[n:] - csum[:-n]
    energy = np.maximum(csum2[n:] - csum2[:-n] - sums**2 / n, 0.0)
    norm = np.sqrt(energy) * np.linalg.norm(period)
    corr = np.divide(dots, norm, out=np.zeros_like(dots), where=norm > 0)
    best = float(corr.max())
    start = int(np.flatnonzero(corr >= best - 0.01 * abs(best))[0])
    fits = start + total <= u.size
    if not fits:
        return SignalMatch(start=start, correlation=best, input_error=math.inf, fits=False)
    wave = excitation.waveform()
    error = float(
        np.linalg.norm(u[start : start + total] - wave) / np.linalg.norm(wave - wave.mean())
    )
    return SignalMatch(start=start, correlation=best, input_error=error, fits=True)


def response_signal(log: AxisLog, segment: slice) -> np.ndarray:
    """The output over ``segment`` as a velocity: as recorded, or ``(q[n] - q[n-1]) / Ts``.

    The first difference uses the sample before the segment when there is one (the first
    sample of a log starting the segment is differenced with itself; it lies in the warm-up).
    """
    if log.output_kind == "velocity":
        return log.y[segment]
    start = segment.start or 0
    if start == 0:
        q = log.y[: segment.stop]
        return np.diff(q, prepend=q[0]) * log.fs_hz
    return np.diff(log.y[start - 1 : segment.stop]) * log.fs_hz


def identify_tsp(
    log: AxisLog,
    excitation: ExcitationSignal,
    *,
    k: float = 1.0,
    friction: bool = True,
    fit_delay: bool = True,
    input_tolerance: float = INPUT_TOLERANCE,
    match: SignalMatch | None = None,
    cutoff_hz: float | None = None,
    zero_velocity: float | None = None,
    input_timing: str = "held",
) -> TspResult:
    """Identify J, B (delay, friction) from a log of a known periodic excitation.

    Parameters
    ----------
    log : AxisLog
        Validated log; velocity (rad/s, m/s) or position (rad, m) output.
    excitation : ExcitationSignal
        The signal played (signal.json), in the unit of the recorded input.
    k : float
        Drive gain (N·m or N per input unit); 1 for parameters per unit input.
    friction : bool
        Estimate Coulomb friction and offset.
    fit_delay : bool
        Fit a delay.
    input_tolerance : float
        Largest relative RMS difference between recorded and ideal input for ideal-filter mode.
    match : SignalMatch, optional
        A precomputed :func:`match_signal` result.
    cutoff_hz, zero_velocity : float, optional
        Options of the joint time-domain (IDIM) fit, see :func:`smcid.identify._idim.identify_idim`.
    input_timing : str
        ``"held"`` or ``"sample"``, for the joint time-domain fit only: the compression fit
        models the drive's held input exactly (ZOH).

    Returns
    -------
    TspResult
        J, B, Fc and offset with their standard errors (in the units of k·u), the delay (s), the
        fit (%) and its kind (``"simulation"``, or ``"force_prediction"`` when the joint
        time-domain fit replaced the compression estimate), the compressed response, the signal
        match and the warnings.

    Raises
    ------
    DataError
        Sampling rates differ, or the signal is not found in the log.
    InsufficientExcitationError
        The log is shorter than the excitation.
    """
    match = _located(log, excitation, match)
    segment = slice(match.start, match.start + excitation.total_samples)
    u = log.u[segment]
    kind = "velocity" if log.output_kind == "velocity" else "position-difference"
    response = response_signal(log, segment)
    _check_float_range(log.name, response, u)
    ideal = match.input_error <= input_tolerance
    comp, lin = _compress_and_fit(
        response,
        excitation,
        measured_input=None if ideal else u,
        fs_hz=log.fs_hz,
        k=k,
        kind=kind,
        fit_delay=fit_delay,
    )
    notes = []
    if not ideal:
        notes.append(
            f"recorded input differs from the ideal signal by {100 * match.input_error:.1f} % "
            f"RMS: deconvolved by the measured input"
        )
    step = _friction(
        log,
        segment,
        response,
        lin,
        excitation,
        k=k,
        friction=friction,
        cutoff_hz=cutoff_hz,
        zero_velocity=zero_velocity,
        input_timing=input_timing,
    )
    notes += step.notes
    common = dict(
        delay_s=lin.delay_s,
        compression=comp,
        linear_fit=lin,
        friction_fit=step.joint,
        match=match,
        response_kind=kind,
        velocity_reverses=step.velocity_reverses,
    )
    if step.replaces:
        return TspResult(
            parameters=step.parameters,
            fit_percent=step.joint.fit_percent,
            fit_kind="force_prediction",
            estimator="joint_time_domain",
            warnings=(*notes, *step.joint.warnings),
            **common,
        )
    simulated = dict(constant_force=step.constant_force, kind=kind, excitation=excitation)
    return TspResult(
        parameters=step.parameters,
        fit_percent=_simulation_fit(u, response, lin, k=k, fs_hz=log.fs_hz, **simulated),
        fit_kind="simulation",
        estimator="compression",
        warnings=tuple(notes),
        **common,
    )


def _located(log: AxisLog, excitation: ExcitationSignal, match: SignalMatch | None) -> SignalMatch:
    """Where ``excitation`` starts in the log; errors when it is not there in whole."""
    if abs(log.fs_hz - excitation.fs_hz) > 1e-6 * excitation.fs_hz:
        raise DataError(
            f"log sampled at {log.fs_hz:g} Hz but the excitation at fs_hz={excitation.fs_hz:g} Hz"
        )
    match = match_signal(log.u, excitation) if match is None else match
    if not match.fits:
        raise InsufficientExcitationError(
            f"axis {log.name!r}: the log has {log.n_samples - match.start} samples from the "
            f"signal start (sample {match.start}), the excitation needs (warmup + periods) * N "
            f"= {excitation.total_samples}"
        )
    if match.correlation < MATCH_CORRELATION:
        raise DataError(
            f"axis {log.name!r}: recorded input does not contain the excitation "
            f"(correlation {match.correlation:.3f} < {MATCH_CORRELATION})"
        )
    return match


def _check_float_range(axis: str, response: np.ndarray, u: np.ndarray) -> None:
    """DataError unless the spectra of ``response`` and ``u`` and their squares (powers,
    variances) stay in the float range."""
    low = 1e8 * math.sqrt(np.finfo(float).tiny)
    high = 1e-8 * math.sqrt(np.finfo(float).max) / u.size
    for role, values in (("output velocity", response), ("input", u)):
        peak = float(np.max(np.abs(values)))
        if not low <= peak <= high:
            raise DataError(
                f"axis {axis!r}: {role} peak {peak:.3g} is outside [{low:.3g}, {high:.3g}], "
                f"where the compressed powers stay in the float range; rescale the column"
            )


def _compress_and_fit(
    response: np.ndarray,
    excitation: ExcitationSignal,
    *,
    measured_input: np.ndarray | None,
    fs_hz: float,
    k: float,
    kind: str,
    fit_delay: bool,
) -> tuple[CompressionResult, FirstOrderFit]:
    """Steps 3 and 4 of the module notes: the compressed response and the ZOH fit to it."""
    comp = compress(
        response,
        excitation,
        measured_input=measured_input,
        noise_model="per-bin",
        coherence_min=0.0,
        energy_floor_db=ENERGY_FLOOR_DB,
    )
    variance = None if comp.frequency_response_std is None else comp.frequency_response_std**2
    lin = fit_first_order(
        comp.frequency_hz,
        comp.frequency_response,
        fs_hz=fs_hz,
        variance=variance,
        mask=comp.mask,
        k=k,
        kind=kind,
        fit_delay=fit_delay,
    )
    return comp, lin


def _significant(joint: IdimResult, *, rms_force: float) -> bool:
    """The joint fit's Coulomb friction is above its noise and above the model error."""
    return (
        joint.Fc_stderr is not None
        and abs(joint.Fc) > FRICTION_SIGMAS * joint.Fc_stderr
        and abs(joint.Fc) > FRICTION_SHARE * rms_force
    )


@dataclass(frozen=True)
class _FrictionStep:
    """Step 5 of the module notes: what friction does to the compression estimate."""

    #: The compression's J, B with the friction found (the joint fit's when it replaces them).
    parameters: ParameterEstimate
    #: The constant force (N·m or N) the linear model carries, for simulating it.
    constant_force: float
    #: The joint time-domain fit, made when (and only when) the velocity reverses.
    joint: IdimResult | None
    #: The joint fit replaces the compression estimates.
    replaces: bool
    notes: tuple[str, ...]

    @property
    def velocity_reverses(self) -> bool:
        """The averaged velocity changes sign (the joint fit was made)."""
        return self.joint is not None


def _friction(
    log: AxisLog,
    segment: slice,
    response: np.ndarray,
    lin: FirstOrderFit,
    excitation: ExcitationSignal,
    *,
    k: float,
    friction: bool,
    cutoff_hz: float | None,
    zero_velocity: float | None,
    input_timing: str,
) -> _FrictionStep:
    """Friction from a one-sign velocity's constant force, or from the joint time-domain fit
    (the IDIM regression on the excitation's samples) when the velocity reverses.

    ``response`` is the velocity over ``segment`` (rad/s or m/s), the excitation's samples.
    """
    u = log.u[segment]
    average = synchronous_average(
        response, excitation.n_samples, periods=excitation.periods, warmup=excitation.warmup
    )
    if not _reverses(average.mean, average.std_of_mean):
        parameters, constant = _with_constant_force(
            u, average, lin, k=k, excitation=excitation, friction=friction
        )
        notes = (
            "velocity keeps one sign: Coulomb friction and offset act as one constant force, "
            "reported as Fc (offset assumed 0)",
        )
        return _FrictionStep(parameters, constant, None, False, notes if friction else ())
    joint = identify_idim(
        dataclasses.replace(log, u=u, y=log.y[segment]),
        k=k,
        cutoff_hz=cutoff_hz,
        zero_velocity=zero_velocity,
        closed_loop_warning=False,
        input_timing=input_timing,
    )
    if friction and _significant(joint, rms_force=abs(k) * float(np.std(u))):
        note = (
            f"velocity reverses during the measured periods and Coulomb friction is "
            f"significant (Fc = {joint.Fc:.4g} +/- {joint.Fc_stderr:.2g}): the linear "
            f"compression fit is biased (B = {lin.B:.4g}), the joint time-domain fit is used; "
            f"a velocity bias avoids this"
        )
        return _FrictionStep(joint.parameters, joint.offset, joint, True, (note,))
    note = (
        "velocity reverses during the measured periods; Coulomb friction would bias B "
        f"(joint fit: Fc = {joint.Fc:.3g} +/- {joint.Fc_stderr:.2g}, not significant)"
    )
    parameters, constant = _with_joint_friction(lin, joint if friction else None)
    return _FrictionStep(parameters, constant, joint, False, (note,))


def _with_constant_force(
    u: np.ndarray,
    average: Any,
    lin: FirstOrderFit,
    *,
    k: float,
    excitation: ExcitationSignal,
    friction: bool,
) -> tuple[ParameterEstimate, float]:
    """The compression's J, B with the constant force of a one-sign velocity as Fc (offset
    0; no friction without ``friction``), and the constant force to simulate the model with."""
    if not friction:
        return lin.parameters, 0.0
    force, force_err = _constant_force(u, average, lin, k=k, excitation=excitation)
    sign = 1.0 if average.mean.mean() > 0 else -1.0
    return replace(lin.parameters, Fc=sign * force, Fc_stderr=force_err), force


def _with_joint_friction(
    lin: FirstOrderFit, joint: IdimResult | None
) -> tuple[ParameterEstimate, float]:
    """The compression's J, B with the joint fit's Fc and offset (none without ``joint``),
    and the constant force the linear model then carries, for simulating it."""
    if joint is None:
        return lin.parameters, 0.0
    parameters = replace(
        lin.parameters,
        Fc=joint.Fc,
        Fc_stderr=joint.Fc_stderr,
        offset=joint.offset,
        offset_stderr=joint.offset_stderr,
    )
    return parameters, joint.offset


def _reverses(mean: np.ndarray, std_of_mean: np.ndarray | None) -> bool:
    """The averaged velocity is clearly positive somewhere and clearly negative elsewhere."""
    margin = 0.0 if std_of_mean is None else 3.0 * std_of_mean
    return bool(np.any(mean > margin) and np.any(mean < -margin))


def _constant_force(
    u: np.ndarray, average: Any, lin: FirstOrderFit, *, k: float, excitation: ExcitationSignal
) -> tuple[float, float | None]:
    """``F0 = k mean(u) - B mean(v)`` over the measured periods, with its standard error."""
    start = excitation.warmup * excitation.n_samples
    u_mean = float(np.mean(u[start:]))
    v_mean = float(np.mean(average.mean))
    force = k * u_mean - lin.B * v_mean
    if lin.B_stderr is None or average.std_of_mean is None:
        return force, None
    # The period mean of the velocity scatters with the RMS of the per-sample scatter / sqrt(N).
    v_mean_err = float(np.sqrt(np.mean(average.std_of_mean**2) / excitation.n_samples))
    return force, math.hypot(v_mean * lin.B_stderr, lin.B * v_mean_err)


def _simulation_fit(
    u: np.ndarray,
    response: np.ndarray,
    lin: FirstOrderFit,
    *,
    k: float,
    fs_hz: float,
    constant_force: float,
    kind: str,
    excitation: ExcitationSignal,
) -> float:
    """NRMSE fit (%) of the fitted ZOH model simulated from rest on the recorded input.

    ``u`` and ``response`` (a velocity, ``kind``, sampled at ``fs_hz``, Hz) cover the
    ``excitation``; ``constant_force``
    (N·m or N) is the friction and offset the model carries. The model's delay is applied to
    the nearest sample; the warm-up periods absorb the start-up transient and are not scored.
    A velocity log is compared as the synchronous average of its steady periods (what the
    compression works on); a position log as position, each series less its straight-line
    trend. Either way the score reflects the model, not differentiated encoder noise.
    """
    n_samples, periods = excitation.n_samples, excitation.periods
    skip = excitation.warmup * n_samples
    c = 1.0 / lin.B
    tau = lin.J / lin.B * fs_hz
    a = math.exp(-1.0 / tau)
    if kind == "velocity":
        b = [0.0, c * (1.0 - a)]
    else:
        first = 1.0 - tau * (1.0 - a)
        b = [0.0, c * first, c * (tau * (1.0 - a) ** 2 - a * first)]
    simulated = sps.lfilter(b, [1.0, -a], k * u - constant_force)
    shift = round(lin.delay_s * fs_hz)
    if shift > 0:
        simulated = np.concatenate([np.zeros(shift), simulated[:-shift]])
    stop = skip + periods * n_samples
    if kind == "velocity":
        measured = response[skip:stop].reshape(periods, n_samples).mean(axis=0)
        model = simulated[skip:stop].reshape(periods, n_samples).mean(axis=0)
        return fit_percent(measured, model)
    # Position log: compare positions (the logged output), integrated from the per-sample
    # differences; the ramp of the mean velocity and the unknown start position carry no
    # information on J and B, so each series loses its own straight-line trend.
    measured = _detrended(np.cumsum(response[skip:stop]) / fs_hz)
    model = _detrended(np.cumsum(simulated[skip:stop]) / fs_hz)
    return fit_percent(measured, model)


def _detrended(x: np.ndarray) -> np.ndarray:
    """``x`` less its least-squares straight line over the sample index."""
    n = np.arange(x.size, dtype=float)
    slope, intercept = np.polyfit(n, x, 1)
    return x - (slope * n + intercept)
