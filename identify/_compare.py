"""How well an identified model explains a log (``smcid compare``; MATLAB's compare and resid).

Per axis, with the conventions the model records (input timing, cut-off):

- **force fit**: the inverse model predicts the force ``k u`` from the filtered output (the
  zero-phase Butterworth, central differences and parallel low-pass of docs/method.md §6);
  ``force_fit_percent = 100 (1 - |f - f̂| / |f - mean(f)|)`` on the decimated rows;
- **simulation fit**: the model is simulated from u (the exact stick-slip kernel) and
  compared with the output: a velocity log directly, a position log after removing the linear
  drift of the error (an integrating axis drifts from any small force error); null with the
  reason when the simulation cannot be compared (it leaves the float range);
- **residual**: the force residual on rows decimated to the band used (so that a white equation
  error stays white), its autocorrelation and its cross-correlation with the past force at lags
  1..25, and the share of lags outside the 99 % band. A correct model leaves a white residual
  uncorrelated with the input; an unmodelled pole or delay, or friction that ``Fc sign(q')``
  does not describe, leaves structure in it.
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

from ._bandwidth import choose_cutoff
from ._filterbank import lowpass_taps
from ._friction import FrictionCurve
from ._logs import AxisLog
from ._model import AxisModel, IdentifiedModel

SCHEMA = "smcid.compare/1"
#: Lags of the correlation tests, in decimated rows.
MAX_LAG = 25
#: Two-sided 99 % point of the standard normal distribution.
Z99 = 2.5758293035489
#: A residual is white when at most this share of the lags is outside the band, each test
#: (2 of 25: under whiteness 0.25 lags are expected outside, 3 or more happen 0.2 % of the time).
MAX_OUTSIDE = 2 / MAX_LAG
#: Butterworth order of the output low-pass (as identification).
BUTTER_ORDER = 4
#: Half-length of the parallel FIR, in periods of its cut-off (as identification).
FIR_PERIODS = 10.0


@dataclass(frozen=True)
class AxisComparison:
    """The comparison of one axis of a model with a log.

    Attributes
    ----------
    name : str
    force_fit_percent : float
        NRMSE fit of the predicted force, %.
    simulation_fit_percent : float or None
        NRMSE fit of the simulated output, %; None when not meaningful (see the note).
    simulation_note : str
        What was simulated, or why nothing was.
    autocorrelation, input_crosscorrelation : numpy.ndarray
        Normalised correlations of the residual at lags 1..MAX_LAG.
    autocorrelation_band, crosscorrelation_band : float
        Half-widths of the 99 % bands.
    time_s, force, predicted : numpy.ndarray
        The decimated rows: time (s), measured force k u and the model's prediction.
    force_unit : str
        Unit of the force (the model's, as its Fc: V, A, N*m or N); empty when unknown.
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

    @property
    def autocorrelation_outside_99(self) -> float:
        """Share of the lags whose autocorrelation is outside the 99 % band."""
        return float(np.mean(np.abs(self.autocorrelation) > self.autocorrelation_band))

    @property
    def input_crosscorrelation_outside_99(self) -> float:
        """Share of the lags whose input cross-correlation is outside the 99 % band."""
        return float(np.mean(np.abs(self.input_crosscorrelation) > self.crosscorrelation_band))

    @property
    def white(self) -> bool:
        """Both shares at most :data:`MAX_OUTSIDE`."""
        return (
            self.autocorrelation_outside_99 <= MAX_OUTSIDE + 1e-12
            and self.input_crosscorrelation_outside_99 <= MAX_OUTSIDE + 1e-12
        )

    def to_dict(self) -> dict[str, Any]:
        """The compare.json axis entry."""
        sim = self.simulation_fit_percent
        return {
            "name": self.name,
            "force_fit_percent": float(self.force_fit_percent),
            "simulation_fit_percent": None if sim is None or not math.isfinite(sim) else sim,
            "simulation_note": self.simulation_note,
            "residual": {
                "autocorrelation_outside_99": self.autocorrelation_outside_99,
                "input_crosscorrelation_outside_99": self.input_crosscorrelation_outside_99,
                "white": self.white,
            },
        }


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
        """Reasons for exit code 3: a residual that is not white, or a force fit below the
        threshold (%)."""
        out = []
        for axis in self.axes:
            if not axis.white:
                out.append(
                    f"axis {axis.name!r}: residual not white (autocorrelation "
                    f"{100 * axis.autocorrelation_outside_99:.0f} %, input cross-correlation "
                    f"{100 * axis.input_crosscorrelation_outside_99:.0f} % of lags 1..{MAX_LAG} "
                    f"outside the 99 % band)"
                )
            if not axis.force_fit_percent >= min_fit_percent:
                out.append(
                    f"axis {axis.name!r}: force_fit_percent={axis.force_fit_percent:.1f} "
                    f"below {min_fit_percent:g} %"
                )
        return out


def compare_logs(model: IdentifiedModel, logs: Sequence[AxisLog]) -> Comparison:
    """Compare each log's axis with the model axis of the same name."""
    return Comparison(axes=tuple(compare_axis(model.axis(log.name), log) for log in logs))


def compare_axis(model: AxisModel, log: AxisLog) -> AxisComparison:
    """Compare one axis of a model with a log of it.

    Parameters
    ----------
    model : AxisModel
        The identified axis (its ``input_timing`` and, when recorded, its cut-off are used).
    log : AxisLog
        A log of the axis, ideally a fresh one (not the identification log).

    Raises
    ------
    DataError
        Sampling rate too low for the cut-off, or a log too short for the filters.
    """
    fs = log.fs_hz
    cutoff = _cutoff(model, log)
    band = 0.5 * cutoff
    # Rows at the band's Nyquist rate: a white equation error stays (nearly) white.
    step = max(1, math.floor(fs / (2.0 * band)))
    columns, force = _filtered_columns(model, log, cutoff, band)
    half = math.ceil(FIR_PERIODS * fs / band) + math.ceil(4.0 * fs / cutoff) + 2
    rows = np.arange(half, log.n_samples - half, step)
    if rows.size < 4 * MAX_LAG:
        raise DataError(
            f"axis {log.name!r}: {log.n_samples} samples leave {rows.size} rows after the "
            f"filters (cut-off {cutoff:g} Hz); need {4 * MAX_LAG}: use a longer log"
        )
    acceleration, velocity, sign = (c[rows] for c in columns)
    measured = force[rows]
    predicted = model.J * acceleration + model.B * velocity + model.Fc * sign + model.offset
    residual = measured - predicted
    spread = float(np.linalg.norm(measured - measured.mean()))
    fit = 100.0 * (1.0 - float(np.linalg.norm(residual)) / spread) if spread > 0 else math.nan
    auto, cross, auto_band, cross_band = _correlations(residual, measured - measured.mean())
    sim_fit, note = _simulation_fit(model, log)
    return AxisComparison(
        name=log.name,
        force_fit_percent=fit,
        simulation_fit_percent=sim_fit,
        simulation_note=note,
        autocorrelation=auto,
        input_crosscorrelation=cross,
        autocorrelation_band=auto_band,
        crosscorrelation_band=cross_band,
        time_s=log.t0_s + rows / fs,
        force=measured,
        predicted=predicted,
        force_unit=model.units.get("Fc", ""),
    )


def _cutoff(model: AxisModel, log: AxisLog) -> float:
    """The model's recorded IDIM cut-off (the one chosen from its log's noise floor, before
    the band search narrowed it: the residual test needs the band), else one chosen from this
    log (Hz)."""
    diagnostics = model.diagnostics or {}
    recorded = (diagnostics.get("cutoff_choice") or {}).get("cutoff_hz")
    if recorded is None:
        recorded = diagnostics.get("cutoff_hz")
    if isinstance(recorded, int | float) and 0 < recorded < 0.5 * log.fs_hz:
        return float(recorded)
    return choose_cutoff(log.y, log.u, fs_hz=log.fs_hz, output_kind=log.output_kind).cutoff_hz


def _filtered_columns(
    model: AxisModel, log: AxisLog, cutoff: float, band: float
) -> tuple[list[np.ndarray], np.ndarray]:
    """q'', q', sign(q') and the force k u, all through the same zero-phase low-pass."""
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
    taps = lowpass_taps(2 * math.ceil(FIR_PERIODS * fs / band) + 1, band / fs)
    columns = [
        sps.oaconvolve(c, taps, mode="same") for c in (acceleration, velocity, np.sign(velocity))
    ]
    return columns, model.k * sps.oaconvolve(u, taps, mode="same")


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


def _simulation_fit(model: AxisModel, log: AxisLog) -> tuple[float | None, str]:
    """NRMSE fit of the model simulated from u, and what was simulated."""
    from ._quality import fit_percent

    q, v = simulate(model, log.u, fs_hz=log.fs_hz, v0=_initial_velocity(log))
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
        return None, "the simulation from u leaves the float range: not comparable"
    if log.output_kind == "velocity":
        return fit_percent(log.y, v), "velocity simulated from u (ZOH steps, Coulomb with stick)"
    error = log.y - (q + log.y[0])
    t = np.arange(log.n_samples, dtype=float)
    drift = np.polyval(np.polyfit(t, error, 1), t)
    return (
        fit_percent(log.y, q + log.y[0] + drift),
        "position simulated from u (ZOH steps, Coulomb with stick), linear drift removed",
    )


def _initial_velocity(log: AxisLog) -> float:
    if log.output_kind == "velocity":
        return float(log.y[0])
    return float((log.y[min(1, log.n_samples - 1)] - log.y[0]) * log.fs_hz)


def simulate(
    model: AxisModel, u: np.ndarray, *, fs_hz: float, v0: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Position (from 0) and velocity of the model driven by the held input u.

    The exact stick-slip motion of :mod:`smcid.identify._stickslip` with the model's friction
    curve (:meth:`AxisModel.friction_curve`): the force k u held over each sample, a resting
    axis stays at rest while the force is inside the curve's holding range. A ``"sample"``-timing
    model takes the force k u[n] half a sample early, i.e. the held input of the next sample
    blended in (its convention). A negative Fc (the lumped constant of a one-direction log)
    is taken as part of the offset for the direction the log moves in.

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
