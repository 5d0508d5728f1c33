"""Drift of a fleet's axes: per robot, axis and parameter, a baseline and a change detector.

For every robot and axis the database holds one estimate of J, B, Fc and offset per log, with
its standard error. Each parameter's series, ordered by ``recorded_at``, is watched as follows
(docs/fleet.md §3):

1. **Baseline**: the median mu0 of its first :data:`BASELINE_LOGS` estimates (robust to a bad
   log). A series with no more estimates than that is reported as baseline only.
2. **Scale**: an estimate's error is its standard error s (what the log itself says) plus the
   day-to-day scatter tau that the standard error does not cover (temperature, the day's moves,
   the loop): ``sigma^2 = s^2 + tau^2``. tau is the **fleet's own scatter**: pooled over all
   robots of the model, per axis and parameter, from the baselines' residuals about their
   medians (1.4826 x their median absolute deviation), less the median s, floored at 0. It is
   relative to mu0 for J, B and Fc (robots differ in size, not in how much their estimates
   scatter) and absolute for the offset (which may be near 0).
3. **Detector**: ``z = (x - mu0) / sqrt(sigma^2 + var(mu0))`` into the two-sided CUSUM of
   :mod:`smcid.identify.fleet._cusum` with its derived limits. An alarm names robot, axis,
   parameter,
   direction, the onset estimate (the first log of the change) and the size: the mean of the
   estimates from the onset to the alarm less mu0 (and in % of mu0 for J, B and Fc).

The "standardized drift" of a series, shown in the report's heat map, is the mean z of its last
:data:`RECENT_LOGS` estimates: how many standard deviations the axis stands from its baseline
now.

What is left out, and said: an estimate stored with quality flags (``smcid identify`` would exit
3 on it) and a stored value that is not a finite number (a database edited by hand) take no
part in the baselines, the scatter or the detector; the report counts them. An estimate
without a standard error takes the fleet's whole scatter as its sigma; a series whose sigma is
zero (no standard errors, and a fleet scatter of zero: its baselines do not vary) is *not
monitorable* and is reported so, never given z = 0.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid._common.verdict import Verdict

from . import _cusum as detector
from ._cusum import BASELINE_LOGS
from ._store import PARAMETERS

RECENT_LOGS = 5
#: Parameters whose scatter and size are relative to the baseline (the offset's are absolute).
RELATIVE = ("J", "B", "Fc")
MAD_TO_SIGMA = 1.4826
DRIFT_SCHEMA = "smcid.fleet-drift/1"


@dataclass(frozen=True)
class Series:
    """One parameter of one robot's axis over time, with its detector run.

    Attributes
    ----------
    robot, model, axis, parameter : str
    recorded_at : tuple of str
        ISO 8601 (UTC) time of each estimate, oldest first.
    values, stderrs : numpy.ndarray
        Estimates and their standard errors (NaN where the log gave none), parameter's unit.
    unit : str
    baseline : float or None
        mu0 (None while the series is shorter than the baseline plus one).
    sigma : numpy.ndarray or None
        sqrt(s^2 + tau^2) of each estimate.
    z : numpy.ndarray or None
        Standardized estimates after the baseline.
    result : smcid.identify.fleet._cusum.CusumResult or None
    unmonitorable : str or None
        Why the detector cannot watch the series (its sigma is zero), else None.
    """

    robot: str
    model: str
    axis: str
    parameter: str
    recorded_at: tuple[str, ...]
    values: np.ndarray
    stderrs: np.ndarray
    unit: str
    baseline: float | None = None
    sigma: np.ndarray | None = None
    z: np.ndarray | None = None
    result: detector.CusumResult | None = None
    unmonitorable: str | None = None

    @property
    def monitored(self) -> bool:
        """True when the series is long enough for the detector."""
        return self.result is not None

    @property
    def standardized_drift(self) -> float:
        """Mean z of the last :data:`RECENT_LOGS` estimates (0 while baseline only)."""
        if self.z is None or self.z.size == 0:
            return 0.0
        return float(np.mean(self.z[-RECENT_LOGS:]))


@dataclass(frozen=True)
class Alarm:
    """A detected change of one parameter of one robot's axis.

    Attributes
    ----------
    robot, model, axis : str
        The robot, its robot model and the axis.
    parameter : str
        ``"J"``, ``"B"``, ``"Fc"`` or ``"offset"``.
    direction : str
        ``"increase"`` or ``"decrease"``.
    onset, alarm_at : str
        ``recorded_at`` (ISO 8601, UTC) of the log where the change is estimated to start and of
        the log that raised the alarm.
    baseline : float
        The series' baseline (median of its first logs), in ``unit``.
    size : float
        Mean of the estimates from the onset to the alarm minus the baseline, in ``unit``.
    size_percent : float or None
        ``size`` in % of ``|baseline|`` for J, B and Fc (None for the offset, or a zero
        baseline).
    unit : str
        The parameter's unit.
    """

    robot: str
    model: str
    axis: str
    parameter: str
    direction: str
    onset: str
    alarm_at: str
    baseline: float
    size: float
    size_percent: float | None
    unit: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe fields."""
        return {
            "robot": self.robot,
            "model": self.model,
            "axis": self.axis,
            "parameter": self.parameter,
            "direction": self.direction,
            "onset": self.onset,
            "alarm_at": self.alarm_at,
            "baseline": self.baseline,
            "size": self.size,
            "size_percent": self.size_percent,
            "unit": self.unit,
        }


@dataclass(frozen=True)
class Scatter:
    """The fleet's own day-to-day scatter of one parameter of one axis of a model."""

    model: str
    axis: str
    parameter: str
    tau: float
    relative: bool
    median_stderr: float
    series: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe fields (tau and the median standard error relative to mu0 if relative)."""
        return {
            "model": self.model,
            "axis": self.axis,
            "parameter": self.parameter,
            "relative": self.relative,
            "fleet_scatter": self.tau,
            "median_stderr": self.median_stderr,
            "series": self.series,
        }


@dataclass(frozen=True)
class DriftReport:
    """The drift analysis of a fleet database.

    Attributes
    ----------
    series : tuple of Series
        Every (robot, axis, parameter) series with its baseline and detector run.
    scatter : tuple of Scatter
        The fleet scatter per (model, axis, parameter).
    alarms : tuple of Alarm
        The alarms, by alarm time, robot, axis and parameter.
    baseline_logs : int
        Logs of each series whose median is its baseline.
    flagged, unreadable : int
        Database rows left out: flagged by the quality checks, and not finite numbers.
    """

    series: tuple[Series, ...]
    scatter: tuple[Scatter, ...]
    alarms: tuple[Alarm, ...]
    baseline_logs: int
    flagged: int = 0
    unreadable: int = 0

    def unmonitorable(self) -> tuple[Series, ...]:
        """The series the detector cannot watch (their sigma is zero)."""
        return tuple(s for s in self.series if s.unmonitorable is not None)

    def verdict(self) -> Verdict:
        """Failed when a series is not monitorable (``smcid fleet drift`` exits 3): the
        report cannot say whether it drifts."""
        blind = self.unmonitorable()
        if not blind:
            return Verdict()
        listed = ", ".join(f"{s.robot} {s.axis} {s.parameter}" for s in blind[:5])
        more = f" and {len(blind) - 5} more" if len(blind) > 5 else ""
        return Verdict(
            (f"{len(blind)} series not monitorable ({listed}{more}): {blind[0].unmonitorable}",),
            "Drift check",
        )

    def robots(self) -> tuple[str, ...]:
        """Robot names, sorted."""
        return tuple(sorted({s.robot for s in self.series}))

    def axes(self) -> tuple[str, ...]:
        """Axis names in order of first appearance."""
        return tuple(dict.fromkeys(s.axis for s in self.series))

    def largest_drift(self) -> dict[tuple[str, str], tuple[float, str]]:
        """Per (robot, axis): the largest ``|standardized drift|`` of its parameters and which."""
        out: dict[tuple[str, str], tuple[float, str]] = {}
        for s in self.series:
            key = (s.robot, s.axis)
            value = abs(s.standardized_drift)
            if key not in out or value > out[key][0]:
                out[key] = (value, s.parameter)
        return out

    def to_dict(self) -> dict[str, Any]:
        """The drift.json document (schema ``smcid.fleet-drift/1``)."""
        monitored = sum(s.monitored for s in self.series)
        blind = self.unmonitorable()
        return {
            "schema": DRIFT_SCHEMA,
            "baseline": {"logs": self.baseline_logs, "statistic": "median"},
            "detector": {
                "kind": "two-sided CUSUM of standardized estimates",
                "k": detector.K,
                "h": detector.H,
                "z_clip": detector.Z_CLIP,
                "false_alarm_probability_per_series": detector.false_alarm_probability(
                    detector.MONITORED_LOGS, baseline_logs=self.baseline_logs
                ),
                "over_monitored_logs": detector.MONITORED_LOGS,
            },
            "series": {
                "monitored": monitored,
                "baseline_only": len(self.series) - monitored - len(blind),
                "not_monitorable": len(blind),
            },
            "not_monitorable": [
                {
                    "robot": s.robot,
                    "axis": s.axis,
                    "parameter": s.parameter,
                    "reason": s.unmonitorable,
                }
                for s in blind
            ],
            "left_out": {"flagged": self.flagged, "unreadable": self.unreadable},
            "scatter": [s.to_dict() for s in self.scatter],
            "axes": [
                {"robot": robot, "axis": axis, "largest_standardized_drift": d, "parameter": p}
                for (robot, axis), (d, p) in sorted(self.largest_drift().items())
            ],
            "alarms": [a.to_dict() for a in self.alarms],
        }


def _number(value: Any) -> float:
    """A stored value as a float: NaN for NULL, text, or anything not a finite number."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return math.nan
    return float(value) if math.isfinite(value) else math.nan


def _flagged(text: Any) -> bool:
    """The stored ``flags`` (JSON list) name a failed check; unreadable flags count as one."""
    if text is None or text == "[]":
        return False
    try:
        flags = json.loads(text)
    except (TypeError, ValueError):
        return True
    return not (isinstance(flags, list) and not flags)


def usable_rows(rows: Sequence[dict[str, Any]]) -> tuple[list[dict[str, Any]], int, int]:
    """The rows drift may use, and how many were left out as flagged and as unreadable (an
    estimate that is not a finite number, or a standard error that is neither NULL nor a
    finite number >= 0)."""
    usable, flagged, unreadable = [], 0, 0
    for row in rows:
        if _flagged(row.get("flags")):
            flagged += 1
            continue
        values = [_number(row[p]) for p in PARAMETERS]
        errors = [row[f"{p}_stderr"] for p in PARAMETERS]
        if not all(math.isfinite(v) for v in values) or not all(
            e is None or _number(e) >= 0 for e in errors
        ):
            unreadable += 1
            continue
        if not isinstance(row["recorded_at_s"], int | float) or not math.isfinite(
            row["recorded_at_s"]
        ):
            unreadable += 1
            continue
        usable.append(row)
    return usable, flagged, unreadable


def collect_series(rows: Sequence[dict[str, Any]]) -> list[Series]:
    """Group database rows (:meth:`FleetStore.series_rows`, already :func:`usable_rows`) into
    per-parameter series."""
    grouped: dict[tuple[str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        grouped[(str(row["robot"]), str(row["model"]), str(row["axis"]))].append(row)
    series = []
    for (robot, model, axis), items in grouped.items():
        items.sort(key=lambda r: (r["recorded_at_s"], str(r["content_hash"])))
        times = tuple(str(r["recorded_at"]) for r in items)
        units = _units(items[0]["units"])
        for p in PARAMETERS:
            values = np.array([_number(r[p]) for r in items], dtype=float)
            errors = np.array([_number(r[f"{p}_stderr"]) for r in items], dtype=float)
            series.append(Series(robot, model, axis, p, times, values, errors, units.get(p, "")))
    return series


def _units(text: str) -> dict[str, str]:
    try:
        units = json.loads(text)
    except (TypeError, ValueError):
        return {}
    return units if isinstance(units, dict) else {}


def fleet_scatter(series: Sequence[Series], baseline_logs: int) -> dict[tuple, Scatter]:
    """The pooled day-to-day scatter tau per (model, axis, parameter) from the baselines."""
    pooled: dict[tuple[str, str, str], tuple[list[np.ndarray], list[np.ndarray]]] = defaultdict(
        lambda: ([], [])
    )
    for s in series:
        if s.values.size <= baseline_logs:
            continue
        base = s.values[:baseline_logs]
        mu0 = float(np.median(base))
        scale = abs(mu0) if s.parameter in RELATIVE and mu0 != 0 else 1.0
        residuals, errors = pooled[(s.model, s.axis, s.parameter)]
        residuals.append((base - mu0) / scale)
        errors.append(s.stderrs[:baseline_logs] / scale)
    out = {}
    for key, (residuals, errors) in pooled.items():
        r = np.concatenate(residuals)
        spread = MAD_TO_SIGMA * float(np.median(np.abs(r)))
        known = np.concatenate(errors)
        known = known[np.isfinite(known)]
        median_error = float(np.median(known)) if known.size else 0.0
        tau = math.sqrt(max(spread**2 - median_error**2, 0.0))
        out[key] = Scatter(*key, tau, key[2] in RELATIVE, median_error, len(residuals))
    return out


def watch(s: Series, scatter: Scatter, baseline_logs: int) -> Series:
    """Run the detector on one series (unchanged when it is baseline only).

    An estimate without a standard error takes the fleet's whole scatter (tau and the median
    standard error, quadratically) as its sigma. A series with a zero sigma anywhere is
    returned not monitorable, with the reason, rather than standardized by zero.
    """
    if s.values.size <= baseline_logs:
        return s
    mu0 = float(np.median(s.values[:baseline_logs]))
    scale = abs(mu0) if scatter.relative and mu0 != 0 else 1.0
    whole = math.hypot(scatter.tau, scatter.median_stderr) * scale
    own = np.where(np.isfinite(s.stderrs), s.stderrs, whole)
    sigma = np.sqrt(own**2 + (scatter.tau * scale) ** 2)
    baseline_var = detector.baseline_variance(baseline_logs) * float(
        np.mean(sigma[:baseline_logs] ** 2)
    )
    total = np.sqrt(sigma[baseline_logs:] ** 2 + baseline_var)
    fields = {f: getattr(s, f) for f in ("robot", "model", "axis", "parameter", "recorded_at")}
    if not np.all(total > 0):
        missing = int(np.count_nonzero(~np.isfinite(s.stderrs)))
        reason = (
            f"sigma is zero: {missing} of {s.values.size} estimates have no standard error and "
            f"the fleet's scatter of {s.parameter} on {s.axis} is zero (its baselines do not "
            f"vary), so no change can be judged against them"
        )
        return Series(
            **fields,
            values=s.values,
            stderrs=s.stderrs,
            unit=s.unit,
            baseline=mu0,
            unmonitorable=reason,
        )
    z = (s.values[baseline_logs:] - mu0) / total
    return Series(
        **fields,
        values=s.values,
        stderrs=s.stderrs,
        unit=s.unit,
        baseline=mu0,
        sigma=sigma,
        z=z,
        result=detector.cusum(z),
    )


def _alarm(s: Series, baseline_logs: int) -> Alarm | None:
    result = s.result
    if result is None or result.alarm is None:
        return None
    onset = baseline_logs + result.onset
    at = baseline_logs + result.alarm
    size = float(np.mean(s.values[onset : at + 1]) - s.baseline)
    relative = s.parameter in RELATIVE and s.baseline != 0
    return Alarm(
        robot=s.robot,
        model=s.model,
        axis=s.axis,
        parameter=s.parameter,
        direction="increase" if result.direction > 0 else "decrease",
        onset=s.recorded_at[onset],
        alarm_at=s.recorded_at[at],
        baseline=s.baseline,
        size=size,
        size_percent=100.0 * size / abs(s.baseline) if relative else None,
        unit=s.unit,
    )


def analyse_drift(
    rows: Sequence[dict[str, Any]], *, baseline_logs: int = BASELINE_LOGS
) -> DriftReport:
    """Baselines, fleet scatter, detector and alarms for every series of the database rows.

    Flagged and unreadable rows are left out (:func:`usable_rows`) and counted in the report.

    Parameters
    ----------
    rows : sequence of dict
        The database's estimate rows (:meth:`FleetStore.series_rows`): robot, model, axis,
        ``recorded_at`` (and ``recorded_at_s``, s), ``content_hash``, J, B, Fc, offset and their
        ``_stderr``, units and the quality ``flags``.
    baseline_logs : int
        Logs of each series (the first, in time) whose median is its baseline; >= 5.

    Returns
    -------
    DriftReport
        Every series with its detector run, the fleet scatter per (model, axis, parameter), the
        alarms sorted by time, robot, axis and parameter, and the counts of flagged and
        unreadable rows left out.

    Raises
    ------
    DataError
        No rows (or none usable), or ``baseline_logs`` below 5.
    """
    if baseline_logs < 5:
        raise DataError(f"baseline_logs={baseline_logs} must be >= 5")
    if not rows:
        raise DataError("the fleet database holds no identified logs")
    usable, flagged, unreadable = usable_rows(rows)
    if not usable:
        raise DataError(
            f"the fleet database holds no estimates drift can use: {flagged} flagged by the "
            f"quality checks and {unreadable} not finite numbers, of {len(rows)}"
        )
    raw = collect_series(usable)
    scatter = fleet_scatter(raw, baseline_logs)
    watched = tuple(
        watch(s, scatter[(s.model, s.axis, s.parameter)], baseline_logs)
        if (s.model, s.axis, s.parameter) in scatter
        else s
        for s in raw
    )
    alarms = tuple(a for s in watched if (a := _alarm(s, baseline_logs)) is not None)
    alarms = tuple(sorted(alarms, key=lambda a: (a.alarm_at, a.robot, a.axis, a.parameter)))
    return DriftReport(
        series=watched,
        scatter=tuple(scatter[k] for k in sorted(scatter)),
        alarms=alarms,
        baseline_logs=baseline_logs,
        flagged=flagged,
        unreadable=unreadable,
    )
