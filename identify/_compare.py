"""How well identified models explain a log (``smcid compare``; MATLAB's compare and resid).

Per axis, every model on one footing fixed by the **log**, not by the model (the pre-filter is
chosen from the log's own noise floor, or given, and recorded):

- **force fit**: the inverse model predicts the force ``k u`` from the filtered output (the
  zero-phase Butterworth, central differences and parallel low-pass of docs/method.md §6) with
  its friction curve; where the axis rests, friction holds the applied force up to the curve's
  breakaway levels (stiction), so the prediction there is the force itself within them.
  ``force_fit_percent = 100 (1 - |f - f̂| / |f - mean(f)|)`` on the decimated rows;
- **open-loop simulation** (the nonlinear-benchmark convention): the model is driven by the
  logged input from sample ``init_samples`` on, the state (position, velocity) taken from the
  first ``init_samples`` samples, with the exact stick-slip of the plant simulators
  (:mod:`smcid.identify._stickslip`); ``simulation_rmse`` in the output's unit and
  ``simulation_fit_percent`` over the samples after them, no drift removed;
- **residual**: the directed test of :mod:`smcid.identify._adequacy` (model errors the residual
  carries beyond its noise, whatever the noise colour), and, for the plot, the residual's
  autocorrelation and cross-correlation with the past force at lags 1..25 with 99 % bands.

Several models are ranked on one log by the force residual's or the simulation's RMS, each
difference with a paired test (:mod:`smcid.identify._ranking`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import signal as sps

from smcid._common.errors import DataError
from smcid._common.verdict import Verdict

from ._adequacy import (
    DELAY_SAMPLES,
    FORCE_FLOOR,
    TOLERANCES,
    AdequacyTest,
    adequacy_test,
    directions,
)
from ._bandwidth import choose_cutoff, quantization_step
from ._compare_json import SCHEMA
from ._filterbank import lowpass_taps
from ._friction import FrictionCurve
from ._logs import AxisLog
from ._model import AxisModel, IdentifiedModel
from ._ranking import AxisRanking, rank_axis

#: Lags of the correlation plots, in decimated rows.
MAX_LAG = 25
#: Two-sided 99 % point of the standard normal distribution.
Z99 = 2.5758293035489
#: Butterworth order of the output low-pass (as identification).
BUTTER_ORDER = 4
#: Half-length of the parallel FIR, in periods of its cut-off (as identification).
FIR_PERIODS = 10.0
#: Samples the open-loop simulation takes its initial state from (the benchmark convention).
INIT_SAMPLES = 20
#: The axis rests where the smoothed velocity is within this many of its noise's std.
REST_SIGMAS = 3.0
#: Ranking metrics: the force residual's RMS, or the open-loop simulation's.
METRICS = ("force", "simulation")


@dataclass(frozen=True)
class Prefilter:
    """The footing every model of a comparison is scored on, fixed by the log.

    Attributes
    ----------
    cutoff_hz : float
        Cut-off of the zero-phase Butterworth on the output, Hz.
    band_hz : float
        Cut-off of the parallel FIR on every column and the force (half the above), Hz.
    source : str
        ``"log"`` (chosen from the log's noise floor) or ``"given"``.
    """

    cutoff_hz: float
    band_hz: float
    source: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {"cutoff_hz": self.cutoff_hz, "band_hz": self.band_hz, "source": self.source}


def log_prefilter(log: AxisLog, cutoff_hz: float | None = None) -> Prefilter:
    """The pre-filter of a log: ``cutoff_hz`` when given, else chosen from the log.

    Parameters
    ----------
    log : AxisLog
        The validated log.
    cutoff_hz : float, optional
        The cut-off, Hz (default: :func:`choose_cutoff` of the log's output and input).

    Returns
    -------
    Prefilter
        The cut-off (Hz), the band every model is scored on (half the cut-off, Hz) and where
        the cut-off came from (``"given"`` or ``"log"``).

    Raises
    ------
    DataError
        ``cutoff_hz`` not inside (0, fs/2).
    """
    if cutoff_hz is None:
        choice = choose_cutoff(log.y, log.u, fs_hz=log.fs_hz, output_kind=log.output_kind)
        cutoff, source = float(choice.cutoff_hz), "log"
    else:
        cutoff, source = float(cutoff_hz), "given"
        if not (math.isfinite(cutoff) and 0 < cutoff < 0.5 * log.fs_hz):
            raise DataError(
                f"cutoff_hz={cutoff_hz!r} must be inside (0, {0.5 * log.fs_hz:g}) Hz, below "
                f"the Nyquist frequency of axis {log.name!r}"
            )
    return Prefilter(cutoff_hz=cutoff, band_hz=0.5 * cutoff, source=source)


@dataclass(frozen=True, eq=False)
class OpenLoopSimulation:
    """The model simulated open loop from the logged input (the benchmark's metric).

    Attributes
    ----------
    time_s, measured, simulated : numpy.ndarray
        The scored samples (after the initial ones): time (s), the logged and the simulated
        output (rad, m, rad/s or m/s).
    init_samples : int
        Samples the initial state came from (not scored).
    rmse : float
        RMS of ``measured - simulated``, the output's unit.
    fit_percent : float
        NRMSE fit over the scored samples, %.
    unit : str
        Unit of the output (``rad``, ``m``, ``rad/s``, ``m/s``).
    """

    time_s: np.ndarray
    measured: np.ndarray
    simulated: np.ndarray
    init_samples: int
    rmse: float
    fit_percent: float
    unit: str


@dataclass(frozen=True, eq=False)
class AxisComparison:
    """The comparison of one axis of a model with a log.

    Attributes
    ----------
    name : str
    force_fit_percent : float
        NRMSE fit of the predicted force, %.
    simulation_fit_percent : float or None
        NRMSE fit of the open-loop simulation, %; None when not meaningful (see the note).
    simulation_note : str
        What was simulated, or why nothing was.
    autocorrelation, input_crosscorrelation : numpy.ndarray
        Normalised correlations of the residual at lags 1..MAX_LAG.
    autocorrelation_band, crosscorrelation_band : float
        Half-widths of the 99 % bands of a white residual.
    time_s, force, predicted : numpy.ndarray
        The decimated rows: time (s), measured force k u and the model's prediction.
    force_unit : str
        Unit of the force (the model's, as its Fc: V, A, N*m or N); empty when unknown.
    prefilter : Prefilter or None
        The log's footing.
    adequacy : AdequacyTest or None
        The directed residual test.
    simulation : OpenLoopSimulation or None
        The open-loop simulation (None when it left the float range).
    """

    name: str
    force_fit_percent: float
    simulation_fit_percent: float | None
    simulation_note: str
    autocorrelation: np.ndarray
    input_crosscorrelation: np.ndarray
    autocorrelation_band: float
    crosscorrelation_band: float
    time_s: np.ndarray
    force: np.ndarray
    predicted: np.ndarray
    force_unit: str = ""
    prefilter: Prefilter | None = None
    adequacy: AdequacyTest | None = None
    simulation: OpenLoopSimulation | None = None

    @property
    def autocorrelation_outside_99(self) -> float:
        """Share of the lags whose autocorrelation is outside the white 99 % band."""
        return float(np.mean(np.abs(self.autocorrelation) > self.autocorrelation_band))

    @property
    def input_crosscorrelation_outside_99(self) -> float:
        """Share of the lags whose input cross-correlation is outside the 99 % band."""
        return float(np.mean(np.abs(self.input_crosscorrelation) > self.crosscorrelation_band))

    @property
    def force_rmse(self) -> float:
        """RMS of the force residual on the decimated rows, the force's unit."""
        return float(np.sqrt(np.mean((self.force - self.predicted) ** 2)))

    @property
    def white(self) -> bool:
        """The residual carries no material model error beyond its noise (the directed test of
        :mod:`smcid.identify._adequacy`; True where it could not run)."""
        return True if self.adequacy is None else self.adequacy.passed

    def to_dict(self) -> dict[str, Any]:
        """The compare.json axis entry."""
        sim = self.simulation_fit_percent
        run = self.simulation
        residual: dict[str, Any] = {
            "autocorrelation_outside_99": self.autocorrelation_outside_99,
            "input_crosscorrelation_outside_99": self.input_crosscorrelation_outside_99,
            "white": self.white,
        }
        if self.adequacy is not None:
            residual["test"] = self.adequacy.to_dict()
        return {
            "name": self.name,
            "force_fit_percent": float(self.force_fit_percent),
            "simulation_fit_percent": None if sim is None or not math.isfinite(sim) else sim,
            "simulation_note": self.simulation_note,
            "residual": residual,
            "force_rmse": self.force_rmse,
            "force_unit": self.force_unit,
            "simulation_rmse": None if run is None else _finite(run.rmse),
            "simulation_unit": None if run is None else run.unit,
            "init_samples": None if run is None else run.init_samples,
            "prefilter": None if self.prefilter is None else self.prefilter.to_dict(),
        }

    def failures(self, *, min_fit_percent: float) -> list[str]:
        """Reasons for exit code 3: model errors in the residual, a force fit below the
        threshold (%)."""
        out = []
        if self.adequacy is not None and not self.adequacy.passed:
            listed = ", ".join(
                f"{t.name} {t.estimate:+.4g} (+-{t.stderr:.2g}, tolerance {t.tolerance:.2g})"
                for t in self.adequacy.terms
                if t.fails
            )
            out.append(f"axis {self.name!r}: the residual carries model errors: {listed}")
        if not self.force_fit_percent >= min_fit_percent:
            out.append(
                f"axis {self.name!r}: force_fit_percent={self.force_fit_percent:.1f} "
                f"below {min_fit_percent:g} %"
            )
        return out


@dataclass(frozen=True)
class Comparison:
    """Every compared axis; ``to_dict()`` is compare.json (schema ``smcid.compare/1``)."""

    axes: tuple[AxisComparison, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"schema": SCHEMA, "axes": [a.to_dict() for a in self.axes]}

    def verdict(self, *, min_fit_percent: float) -> Verdict:
        """The comparison's :class:`~smcid._common.verdict.Verdict` (its :meth:`failures`)."""
        return Verdict(tuple(self.failures(min_fit_percent=min_fit_percent)))

    def failures(self, *, min_fit_percent: float) -> list[str]:
        """Reasons for exit code 3 of every axis (see :meth:`AxisComparison.failures`)."""
        return [f for a in self.axes for f in a.failures(min_fit_percent=min_fit_percent)]


@dataclass(frozen=True)
class ModelComparison:
    """Several models on the same logs, ranked per axis.

    Attributes
    ----------
    sources : tuple of str
        The models' names (their files), in the order given.
    comparisons : tuple of Comparison
        One per model, same order.
    rankings : tuple of AxisRanking
        One per axis.
    metric : str
        ``"force"`` or ``"simulation"`` (:data:`METRICS`).
    """

    sources: tuple[str, ...]
    comparisons: tuple[Comparison, ...]
    rankings: tuple[AxisRanking, ...]
    metric: str

    def to_dict(self) -> dict[str, Any]:
        """compare.json: the first model's ``axes`` (as for one model), then ``metric``,
        ``models`` (each source's axes) and ``ranking`` (per axis)."""
        return {
            "schema": SCHEMA,
            "axes": [a.to_dict() for a in self.comparisons[0].axes],
            "metric": self.metric,
            "models": [
                {"source": source, "axes": [a.to_dict() for a in comparison.axes]}
                for source, comparison in zip(self.sources, self.comparisons, strict=True)
            ],
            "ranking": [r.to_dict() for r in self.rankings],
        }

    def verdict(self, *, min_fit_percent: float) -> Verdict:
        """The :class:`~smcid._common.verdict.Verdict` of the comparison (its :meth:`failures`)."""
        return Verdict(tuple(self.failures(min_fit_percent=min_fit_percent)))

    def failures(self, *, min_fit_percent: float) -> list[str]:
        """Exit-3 reasons: those of each axis' best-ranked model (one model: its own)."""
        out = []
        for ranking in self.rankings:
            best = self.sources.index(ranking.order[0])
            for axis in self.comparisons[best].axes:
                if axis.name == ranking.axis:
                    prefix = "" if len(self.sources) == 1 else f"{ranking.order[0]}: "
                    out += [prefix + f for f in axis.failures(min_fit_percent=min_fit_percent)]
        return out


def compare_logs(
    model: IdentifiedModel,
    logs: Sequence[AxisLog],
    *,
    cutoff_hz: float | None = None,
    init_samples: int = INIT_SAMPLES,
) -> Comparison:
    """Compare each log's axis with the model axis of the same name (options as
    :func:`compare_axis`).

    Parameters
    ----------
    model : IdentifiedModel
        The model; it needs an axis of each log's name.
    logs : sequence of AxisLog
        The logs to compare with, each scored on its own pre-filter.
    cutoff_hz : float, optional
        The pre-filter's cut-off, Hz (default: chosen from each log, :func:`log_prefilter`).
    init_samples : int
        Samples the open-loop simulation takes its initial state from (>= 3).

    Returns
    -------
    Comparison
        One :class:`AxisComparison` per log, in the order of ``logs``; ``to_dict()`` is
        compare.json.
    """
    return Comparison(
        axes=tuple(
            compare_axis(
                model.axis(log.name), log, prefilter=log_prefilter(log, cutoff_hz),
                init_samples=init_samples,
            )
            for log in logs
        )
    )  # fmt: skip


def compare_models(
    models: Sequence[tuple[str, IdentifiedModel]],
    logs: Sequence[AxisLog],
    *,
    metric: str = "force",
    cutoff_hz: float | None = None,
    init_samples: int = INIT_SAMPLES,
) -> ModelComparison:
    """Score several models on the same logs, on one footing per log, and rank them per axis.

    Parameters
    ----------
    models : sequence of (str, IdentifiedModel)
        Each model with its name (its file).
    logs : sequence of AxisLog
        The logs; every model needs an axis of each log's name.
    metric : str
        ``"force"`` (RMS of the force residual) or ``"simulation"`` (RMS of the open-loop
        simulation error).
    cutoff_hz : float, optional
        The pre-filter's cut-off, Hz (default: chosen from each log).
    init_samples : int
        Samples the open-loop simulation takes its initial state from.

    Returns
    -------
    ModelComparison
        The models' names, one :class:`Comparison` per model (in the order of ``models``), the
        ranking of the models on each log's axis, and the metric ranked by.

    Raises
    ------
    DataError
        No model, an unknown metric, a model without one of the logs' axes, bad options.
    """
    if not models:
        raise DataError("compare needs at least one model")
    if metric not in METRICS:
        raise DataError(f"metric={metric!r} is not one of {', '.join(METRICS)}")
    prefilters = [log_prefilter(log, cutoff_hz) for log in logs]
    comparisons = []
    for _, model in models:
        axes = tuple(
            compare_axis(model.axis(log.name), log, prefilter=pf, init_samples=init_samples)
            for log, pf in zip(logs, prefilters, strict=True)
        )
        comparisons.append(Comparison(axes=axes))
    sources = tuple(source for source, _ in models)
    rankings = tuple(
        rank_axis(log.name, sources, [c.axes[i] for c in comparisons], metric=metric)
        for i, log in enumerate(logs)
    )
    return ModelComparison(sources, tuple(comparisons), rankings, metric)


def compare_axis(
    model: AxisModel,
    log: AxisLog,
    *,
    prefilter: Prefilter | None = None,
    init_samples: int = INIT_SAMPLES,
) -> AxisComparison:
    """Compare one axis of a model with a log of it.

    Parameters
    ----------
    model : AxisModel
        The identified axis (its ``input_timing``, delay and friction curve are used).
    log : AxisLog
        A log of the axis, ideally a fresh one (not the identification log).
    prefilter : Prefilter, optional
        The log's footing (default :func:`log_prefilter` of the log).
    init_samples : int
        Samples the open-loop simulation takes its initial state from (>= 3).

    Returns
    -------
    AxisComparison
        The force fit (%) and the open-loop simulation fit (% or None, with its note), the
        residual's autocorrelation and its cross-correlation with the past input with their 99 %
        bands, the measured and predicted force on the filtered rows (time in s, force in the
        model's unit of Fc), the pre-filter and the adequacy test.

    Raises
    ------
    DataError
        Sampling rate too low for the cut-off, a log too short for the filters or the
        simulation, bad ``init_samples``.
    """
    fs = log.fs_hz
    prefilter = log_prefilter(log) if prefilter is None else prefilter
    cutoff, band = prefilter.cutoff_hz, prefilter.band_hz
    # Rows at the band's Nyquist rate: a white equation error stays (nearly) white.
    step = max(1, math.floor(fs / (2.0 * band)))
    half = math.ceil(FIR_PERIODS * fs / band) + math.ceil(4.0 * fs / cutoff) + 2
    rows = np.arange(half, log.n_samples - half, step)
    if rows.size < 4 * MAX_LAG:
        raise DataError(
            f"axis {log.name!r}: {log.n_samples} samples leave {rows.size} rows after the "
            f"filters (cut-off {cutoff:g} Hz); need {4 * MAX_LAG}: use a longer log"
        )
    motion = _motion(model, log, cutoff)
    taps = lowpass_taps(2 * math.ceil(FIR_PERIODS * fs / band) + 1, band / fs)

    def lowpass(x: np.ndarray) -> np.ndarray:
        return sps.oaconvolve(x, taps, mode="same")[rows]

    measured = lowpass(motion.force)
    predicted = lowpass(motion.predicted)
    residual = measured - predicted
    spread = float(np.linalg.norm(measured - measured.mean()))
    fit = 100.0 * (1.0 - float(np.linalg.norm(residual)) / spread) if spread > 0 else math.nan
    auto, cross, auto_band, cross_band = _correlations(residual, measured - measured.mean())
    base, shapes = directions(
        motion.acceleration,
        motion.velocity,
        motion.moving,
        J=model.J,
        slopes=(motion.curve.Fv_pos, motion.curve.Fv_neg),
        fs_hz=fs,
    )
    adequacy = adequacy_test(
        residual,
        {name: lowpass(column) for name, column in base.items()},
        {vs: (lowpass(a), lowpass(b)) for vs, (a, b) in shapes.items()},
        _tolerances(motion, measured, fs),
    )
    simulation, note = _open_loop(model, log, init_samples)
    return AxisComparison(
        name=log.name,
        force_fit_percent=fit,
        simulation_fit_percent=None if simulation is None else simulation.fit_percent,
        simulation_note=note,
        autocorrelation=auto,
        input_crosscorrelation=cross,
        autocorrelation_band=auto_band,
        crosscorrelation_band=cross_band,
        time_s=log.t0_s + rows / fs,
        force=measured,
        predicted=predicted,
        force_unit=model.units.get("Fc", ""),
        prefilter=prefilter,
        adequacy=adequacy,
        simulation=simulation,
    )


@dataclass(frozen=True, eq=False)
class _Motion:
    """Sample-rate signals of one axis: the smoothed motion, the force and its prediction."""

    acceleration: np.ndarray
    velocity: np.ndarray
    moving: np.ndarray
    force: np.ndarray
    predicted: np.ndarray
    curve: FrictionCurve
    J: float


def _motion(model: AxisModel, log: AxisLog, cutoff: float) -> _Motion:
    """The output through the zero-phase Butterworth, differentiated; the force k u in the
    model's timing; the model's force at each sample (friction holding the force at rest)."""
    fs, ts = log.fs_hz, log.ts_s
    sos = sps.butter(BUTTER_ORDER, cutoff, fs=fs, output="sos")
    smooth = sps.sosfiltfilt(sos, log.y)
    if log.output_kind == "position":
        velocity = np.gradient(smooth, ts)
        acceleration = np.zeros_like(smooth)
        acceleration[1:-1] = (smooth[2:] - 2 * smooth[1:-1] + smooth[:-2]) / ts**2
    else:
        velocity = smooth
        acceleration = np.gradient(smooth, ts)
    u = log.u
    if model.input_timing == "held":
        held = np.empty_like(u)
        held[0] = u[0]
        held[1:] = 0.5 * (u[1:] + u[:-1])
        u = held
    force = model.k * u
    curve = _simulation_curve(model, force, float(np.mean(velocity)))
    moving = np.abs(velocity) > REST_SIGMAS * _velocity_noise(log, smooth, sos, cutoff)
    inertia = model.J * acceleration
    low, high = curve.holding_range()
    predicted = np.where(
        moving,
        inertia + curve.force(np.where(moving, velocity, 0.0)),
        inertia + np.clip(force - inertia, low, high),
    )
    return _Motion(acceleration, velocity, moving, force, predicted, curve, model.J)


def _velocity_noise(log: AxisLog, smooth: np.ndarray, sos: np.ndarray, cutoff: float) -> float:
    """Std of the smoothed velocity's noise: the output noise (at least an encoder step's
    ``d²/12``, else what the low-pass removed) through the low-pass and the derivative."""
    fs = log.fs_hz
    removed = float(np.var(log.y - smooth))
    step = quantization_step(log.y) if log.output_kind == "position" else None
    variance = max(removed, 0.0 if step is None else step**2 / 12.0)
    # The noise gain: the pipeline's response to one unit sample.
    probe = np.zeros(2 * int(20.0 * fs / cutoff) + 1)
    probe[probe.size // 2] = 1.0
    response = sps.sosfiltfilt(sos, probe)
    if log.output_kind == "position":
        response = np.gradient(response) * fs
    return math.sqrt(variance * float(response @ response))


def _tolerances(motion: _Motion, measured: np.ndarray, fs: float) -> dict[str, float]:
    """Materiality of each residual term, in its unit (see :data:`TOLERANCES`)."""
    curve = motion.curve
    force_rms = float(np.sqrt(np.mean((measured - measured.mean()) ** 2)))
    moving_v = motion.velocity[motion.moving]
    speed_rms = float(np.sqrt(np.mean(moving_v**2))) if moving_v.size else 1.0
    floor = FORCE_FLOOR * force_rms
    level = {"pos": curve.Fc_pos, "neg": curve.Fc_neg}
    slope = {"pos": curve.Fv_pos, "neg": curve.Fv_neg}
    out = {"J": TOLERANCES["J"] * abs(motion.J), "delay_s": DELAY_SAMPLES / fs}
    for side in ("pos", "neg"):
        out[f"Fv_{side}"] = TOLERANCES["viscous"] * slope[side] + floor / max(speed_rms, 1e-300)
        out[f"Fc_{side}"] = TOLERANCES["coulomb"] * level[side] + floor
        out[f"stribeck_{side}"] = TOLERANCES["stribeck"] * level[side] + floor
    return out


def _correlations(residual: np.ndarray, inputs: np.ndarray) -> tuple[np.ndarray, ...]:
    """Autocorrelation of the residual and its cross-correlation with past inputs at lags
    1..MAX_LAG, with the half-widths of their 99 % bands (Bartlett's for the cross one)."""
    r = residual - residual.mean()
    n = r.size
    lags = np.arange(1, MAX_LAG + 1)

    def normalised(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        scale = math.sqrt(float(a @ a) * float(b @ b))
        if scale == 0:
            return np.zeros(MAX_LAG)
        return np.array([float(a[lag:] @ b[: n - lag]) for lag in lags]) / scale

    auto = normalised(r, r)
    cross = normalised(r, inputs)
    auto_band = Z99 / math.sqrt(n)
    input_auto = normalised(inputs, inputs)
    # Bartlett: the variance of the cross-correlation of two independent series grows with
    # the product of their autocorrelations.
    cross_band = Z99 * math.sqrt(max(1.0 + 2.0 * float(input_auto @ auto), 1.0) / n)
    return auto, cross, auto_band, cross_band


def _open_loop(
    model: AxisModel, log: AxisLog, init_samples: int
) -> tuple[OpenLoopSimulation | None, str]:
    """The model simulated open loop from the logged input after the first ``init_samples``
    samples, its state taken from them (a least-squares parabola through them, evaluated at
    the first simulated sample); the output compared as it is, no drift removed."""
    from ._quality import fit_percent

    n0 = int(init_samples)
    delay = max(0, round(model.delay_s * log.fs_hz))
    if n0 < 3:
        raise DataError(f"init_samples={init_samples!r} must be >= 3 (a state needs a slope)")
    if n0 < delay or log.n_samples < n0 + 10:
        raise DataError(
            f"axis {log.name!r}: init_samples={n0} leaves {log.n_samples - n0} samples of "
            f"{log.n_samples} to simulate (need 10, and init_samples >= the model's delay of "
            f"{delay} samples)"
        )
    t = np.arange(n0, dtype=float) - n0
    coefficients = np.polyfit(t, log.y[:n0], 2)
    start, slope = float(coefficients[2]), float(coefficients[1]) * log.fs_hz
    u = log.u[n0 - delay : log.n_samples - delay]
    kind = log.output_kind
    velocity0 = start if kind == "velocity" else slope
    with np.errstate(all="ignore"):
        q, v = simulate(model, u, fs_hz=log.fs_hz, v0=velocity0)
    simulated = v if kind == "velocity" else q + start
    if not np.all(np.isfinite(simulated)):
        return None, "the open-loop simulation from u leaves the float range: not comparable"
    measured = log.y[n0:]
    unit = ("m" if log.linear else "rad") + ("/s" if kind == "velocity" else "")
    rmse = float(np.sqrt(np.mean((measured - simulated) ** 2)))
    run = OpenLoopSimulation(
        time_s=log.t0_s + np.arange(n0, log.n_samples) / log.fs_hz,
        measured=measured,
        simulated=simulated,
        init_samples=n0,
        rmse=rmse,
        fit_percent=fit_percent(measured, simulated),
        unit=unit,
    )
    note = (
        f"{kind} simulated open loop from u (exact stick-slip), state from the first {n0} "
        f"samples, scored after them; no drift removed"
    )
    return run, note


def simulate(
    model: AxisModel, u: np.ndarray, *, fs_hz: float, v0: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Position (from 0) and velocity of the model driven by the held input u.

    The exact stick-slip motion of :mod:`smcid.identify._stickslip` with the model's friction
    curve (:meth:`AxisModel.friction_curve`): the force k u held over each sample, a resting
    axis stays at rest while the force is inside the curve's holding range. A ``"sample"``-timing
    model takes the force k u[n] half a sample early, i.e. the held input of the next sample
    blended in (its convention). A negative Fc (the lumped constant of a one-direction log,
    docs/identification.md) is taken as part of the offset for the direction the log moves in.

    Parameters
    ----------
    model : AxisModel
    u : numpy.ndarray
        Input, in the model's input unit.
    fs_hz : float
        Sampling rate, Hz.
    v0 : float
        Initial velocity, rad/s or m/s.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Position (rad, m; 0 at sample 0) and velocity (rad/s, m/s) at the samples.
    """
    from ._stickslip import kernel_vector, simulate_held

    force = model.k * np.asarray(u, dtype=float)
    if model.input_timing == "sample":
        force = np.concatenate([0.5 * (force[:-1] + force[1:]), force[-1:]])
    vec = kernel_vector(model.J, _simulation_curve(model, force, v0))
    return simulate_held(force, vec, ts_s=1.0 / fs_hz, v0=v0)


def _simulation_curve(model: AxisModel, force: np.ndarray, v0: float) -> FrictionCurve:
    """The model's friction curve; a negative Fc folded into the offset for the direction of
    ``v0`` (else of the mean force): a one-direction log's lumped constant."""
    if model.Fc >= 0.0:
        return model.friction_curve()
    direction = float(np.sign(v0) or np.sign(np.mean(force) - model.offset) or 1.0)
    return FrictionCurve.coulomb(B=model.B, Fc=0.0, offset=model.offset + direction * model.Fc)


@dataclass(frozen=True)
class ComparePlot:
    """Handle of a drawn comparison: the figure and its three axes."""

    figure: Any
    force_axes: Any
    autocorrelation_axes: Any
    crosscorrelation_axes: Any


def plot_compare(comparison: AxisComparison, *, ax: Sequence[Any] | None = None) -> ComparePlot:
    """Measured against predicted force, and the two correlations with their 99 % bands.

    ``ax``: three axes to draw on (a new figure with them when None).

    Parameters
    ----------
    comparison : AxisComparison
        One compared axis (:func:`compare_axis`).
    ax : sequence of matplotlib.axes.Axes, optional
        Three axes to draw on (force, residual autocorrelation, residual against past input);
        a new figure with them when None.

    Returns
    -------
    ComparePlot
        The figure and its three axes.
    """
    from matplotlib.figure import Figure

    if ax is None:
        figure = Figure(figsize=(7.0, 7.5), layout="constrained")
        axes = figure.subplots(3, 1)
    else:
        axes = list(ax)
        figure = axes[0].figure
    force_ax, auto_ax, cross_ax = axes
    c = comparison
    force_ax.plot(c.time_s, c.force, lw=0.8, label="measured k·u")
    force_ax.plot(c.time_s, c.predicted, lw=0.8, label=f"model ({c.force_fit_percent:.1f} %)")
    force_ax.set_xlabel("time [s]")
    force_ax.set_ylabel(f"force k·u [{c.force_unit}]" if c.force_unit else "force k·u")
    force_ax.legend(loc="upper right", fontsize="small")
    force_ax.set_title(f"{c.name}: inverse-model force prediction", fontsize="medium")
    lags = np.arange(1, MAX_LAG + 1)
    for axis, values, band, title in (
        (auto_ax, c.autocorrelation, c.autocorrelation_band, "residual autocorrelation"),
        (cross_ax, c.input_crosscorrelation, c.crosscorrelation_band, "residual vs past input"),
    ):
        axis.bar(lags, values, color="C0", width=0.6)
        axis.axhspan(-band, band, color="0.85", zorder=0, label="99 % band")
        axis.set_xlabel("lag [rows]")
        axis.set_title(title, fontsize="medium")
        axis.legend(loc="upper right", fontsize="small")
    return ComparePlot(figure, force_ax, auto_ax, cross_ax)


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None
