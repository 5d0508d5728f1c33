"""A synthetic fleet: closed-loop logs of 4-axis robots whose parameters drift over days.

Each axis obeys ``J q'' + B q' + Fc sign(q') + offset = k u`` with stiction (the axis sticks
while the net drive force cannot overcome Coulomb friction), under a PD position loop that
tracks ordinary point-to-point moves (quintic profiles between random targets inside the joint
range, with dwells at rest). The position is measured by an encoder (integer counts, with one
count of noise before quantization), the drive command u is logged in V. The loop runs at the
log's rate with u held over each period; the plant is integrated exactly (exponential steps
between friction events) on sub-steps. Used by the fleet tests and the fleet bench.

Drifts are what fleets show: friction rising as lubrication ages (a ramp) and inertia jumping
when tooling changes (a step). Day-to-day, friction also scatters a little with temperature.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numba
import numpy as np

from smcid._common.atomic import write_text_atomic
from smcid._common.errors import DataError
from smcid.identify._logs import OutputScale

from ._config import AxisConfig, FleetConfig, ModelConfig

#: The parameters a drift can change.
DRIFT_PARAMETERS = ("J", "B", "Fc", "offset")
DRIFT_KINDS = ("ramp", "step")
#: Day 0 of a synthetic fleet; robot i records its daily log i minutes after 06:00 UTC.
FIRST_DAY = datetime(2025, 1, 6, 6, 0, tzinfo=UTC)


@dataclass(frozen=True)
class AxisSpec:
    """Nominal truth and loop of one axis.

    Attributes
    ----------
    name : str
    J, B, Fc, offset : float
        kg·m², N·m·s/rad, N·m, N·m.
    k : float
        Drive gain, N·m/V.
    range_rad : tuple of float
        Joint range (low, high), rad; moves stay inside it.
    v_max, a_max : float
        Largest speed (rad/s) and acceleration (rad/s²) of the moves.
    bandwidth_hz : float
        Position-loop bandwidth, Hz.
    counts_per_rad : float
        Encoder resolution, counts per rad.
    """

    name: str
    J: float
    B: float
    Fc: float
    offset: float
    k: float
    range_rad: tuple[float, float]
    v_max: float
    a_max: float
    bandwidth_hz: float = 12.0
    counts_per_rad: float = 2**18 / (2 * math.pi)


#: A SCARA-like 4-axis robot: two arm joints, the screw of the vertical axis (its offset is
#: the weight it carries) and the wrist.
SCARA_AXES = (
    AxisSpec("axis1", 0.40, 0.60, 1.8, 0.05, 10.0, (-2.5, 2.5), 2.5, 12.0),
    AxisSpec("axis2", 0.12, 0.30, 0.9, -0.03, 5.0, (-2.3, 2.3), 3.5, 20.0),
    AxisSpec("axis3", 0.05, 0.20, 0.6, 1.2, 2.0, (-6.0, 6.0), 8.0, 40.0),
    AxisSpec("axis4", 0.01, 0.03, 0.12, 0.01, 0.5, (-3.0, 3.0), 6.0, 40.0),
)


@dataclass(frozen=True)
class Drift:
    """A change of one parameter of one robot's axis, as a fraction of its nominal value.

    ``kind="ramp"`` grows linearly from 0 at ``start_day`` to ``size`` at ``end_day`` (and
    stays); ``kind="step"`` jumps to ``size`` at ``start_day``.

    Attributes
    ----------
    robot, axis : str
        The robot and the axis that drifts.
    parameter : str
        The parameter that changes: ``"J"``, ``"B"``, ``"Fc"`` or ``"offset"``.
    kind : str
        ``"ramp"`` or ``"step"``.
    start_day : float
        Day the change starts (ramp) or happens (step).
    size : float
        Final change as a fraction of the nominal value (0.1: +10 %).
    end_day : float or None
        Day a ramp reaches ``size`` (None for a step).
    """

    robot: str
    axis: str
    parameter: str
    kind: str
    start_day: float
    size: float
    end_day: float | None = None

    def __post_init__(self) -> None:
        if self.parameter not in DRIFT_PARAMETERS:
            raise DataError(f"drift parameter={self.parameter!r} must be one of J, B, Fc, offset")
        if self.kind not in DRIFT_KINDS:
            raise DataError(f"drift kind={self.kind!r} must be one of {', '.join(DRIFT_KINDS)}")
        if self.kind == "ramp" and (self.end_day is None or self.end_day <= self.start_day):
            raise DataError(f"ramp drift end_day={self.end_day} must be > start_day")

    def factor(self, day: float) -> float:
        """Multiplier of the parameter on ``day``."""
        if day < self.start_day:
            return 1.0
        if self.kind == "step":
            return 1.0 + self.size
        share = min((day - self.start_day) / (self.end_day - self.start_day), 1.0)
        return 1.0 + self.size * share


@dataclass(frozen=True)
class SyntheticFleet:
    """Robots of one model, their individual parameters, and the drifts injected.

    Attributes
    ----------
    n_robots : int
    seed : int
        Seed of every random draw (robot spread, moves, noise).
    axes : tuple of AxisSpec
        The model's nominal axes.
    spread : float
        Relative standard deviation of a robot's parameters about the nominal ones.
    daily_friction_scatter : float
        Relative day-to-day standard deviation of B and Fc (temperature).
    drifts : tuple of Drift
    model : str
        Robot model name (the key in fleet.json).
    """

    n_robots: int
    seed: int = 0
    axes: tuple[AxisSpec, ...] = SCARA_AXES
    spread: float = 0.05
    daily_friction_scatter: float = 0.005
    drifts: tuple[Drift, ...] = field(default=())
    model: str = "scara-s4"

    def robot_names(self) -> tuple[str, ...]:
        """``r000``, ``r001``, ..."""
        return tuple(f"r{i:03d}" for i in range(self.n_robots))

    def truth(self, robot: str, day: int) -> tuple[AxisSpec, ...]:
        """The axes of ``robot`` as they are on ``day`` (individual spread, scatter, drifts)."""
        index = self.robot_names().index(robot)
        rng = np.random.default_rng([self.seed, index])
        spread = np.exp(self.spread * rng.standard_normal((len(self.axes), 3)))
        daily = np.random.default_rng([self.seed, index, day, 1])
        scatter = 1.0 + self.daily_friction_scatter * daily.standard_normal((len(self.axes), 2))
        axes = []
        for i, spec in enumerate(self.axes):
            values = {
                "J": spec.J * spread[i, 0],
                "B": spec.B * spread[i, 1] * scatter[i, 0],
                "Fc": spec.Fc * spread[i, 2] * scatter[i, 1],
                "offset": spec.offset,
            }
            for drift in self.drifts:
                if drift.robot == robot and drift.axis == spec.name:
                    values[drift.parameter] *= drift.factor(day)
            axes.append(replace(spec, **values))
        return tuple(axes)


def point_to_point(
    spec: AxisSpec, n_samples: int, fs_hz: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Reference position (rad) and velocity (rad/s) of random moves inside the joint range.

    Each move is a quintic (minimum-jerk) profile to a random target in the inner 90 % of the
    range, as long as the speed and acceleration limits need, followed by a dwell of 0.1-0.6 s.
    """
    low, high = spec.range_rad
    margin = 0.05 * (high - low)
    q = np.empty(n_samples)
    v = np.empty(n_samples)
    position = 0.5 * (low + high)
    n = 0
    while n < n_samples:
        target = rng.uniform(low + margin, high - margin)
        distance = abs(target - position)
        # A quintic of duration T peaks at 1.875 d/T in speed and 5.77 d/T^2 in acceleration.
        seconds = max(1.875 * distance / spec.v_max, math.sqrt(5.774 * distance / spec.a_max), 0.05)
        s = np.arange(math.ceil(seconds * fs_hz)) / (seconds * fs_hz)
        shape = s**3 * (10 - 15 * s + 6 * s**2)
        rate = s**2 * (30 - 60 * s + 30 * s**2) / seconds
        dwell = int(rng.uniform(0.1, 0.6) * fs_hz)
        move_q = np.concatenate([position + (target - position) * shape, np.full(dwell, target)])
        move_v = np.concatenate([(target - position) * rate, np.zeros(dwell)])
        take = min(move_q.size, n_samples - n)
        q[n : n + take] = move_q[:take]
        v[n : n + take] = move_v[:take]
        n += take
        position = target
    return q, v


@numba.njit(cache=True)
def _closed_loop(q_ref, v_ref, J, B, Fc, offset, k, kp, kd, quantum, noise, fs_hz, substeps):
    """PD loop at fs_hz around the stick-slip axis; returns u (V) and encoder counts."""
    n = q_ref.size
    u = np.empty(n)
    counts = np.empty(n, dtype=np.int64)
    h = 1.0 / (fs_hz * substeps)
    a = math.exp(-B * h / J)
    tau = J / B
    # The drive differentiates the measured position through a first-order 200 Hz low-pass.
    alpha = math.exp(-2.0 * math.pi * 200.0 / fs_hz)
    q = q_ref[0]
    v = 0.0
    q_prev = round(q / quantum) * quantum
    dq_f = 0.0
    for i in range(n):
        c = round((q + noise[i]) / quantum)
        q_m = c * quantum
        dq_f = alpha * dq_f + (1.0 - alpha) * (q_m - q_prev) * fs_hz
        q_prev = q_m
        counts[i] = c
        u_i = kp * (q_ref[i] - q_m) + kd * (v_ref[i] - dq_f)
        u[i] = u_i
        force = k * u_i - offset
        for _ in range(substeps):
            if v == 0.0 and abs(force) <= Fc:
                continue
            direction = 1.0 if (v > 0.0 or (v == 0.0 and force > 0.0)) else -1.0
            vss = (force - direction * Fc) / B
            v_new = vss + (v - vss) * a
            q += vss * h + (v - vss) * tau * (1.0 - a)
            # A reversal inside the sub-step ends in stick (an O(h) error).
            v = 0.0 if v_new * direction < 0.0 else v_new
    return u, counts


def simulate_axis(
    spec: AxisSpec,
    *,
    seconds: float,
    fs_hz: float = 1000.0,
    seed: int | Sequence[int] = 0,
    substeps: int = 10,
) -> tuple[np.ndarray, np.ndarray]:
    """One axis under its PD loop on point-to-point moves: u (V) and position (counts).

    Parameters
    ----------
    spec : AxisSpec
        The axis as it is (true parameters).
    seconds : float
        Log length, s.
    fs_hz : float
        Loop and logging rate, Hz.
    seed : int or sequence of int
        Seed of the moves and the encoder noise.
    substeps : int
        Plant integration sub-steps per sample.
    """
    rng = np.random.default_rng(seed)
    n = round(seconds * fs_hz)
    q_ref, v_ref = point_to_point(spec, n, fs_hz, rng)
    wn = 2 * math.pi * spec.bandwidth_hz
    kp = spec.J * wn**2 / spec.k
    kd = (2 * 0.8 * wn * spec.J - spec.B) / spec.k
    quantum = 1.0 / spec.counts_per_rad
    noise = quantum * rng.standard_normal(n)
    return _closed_loop(
        q_ref,
        v_ref,
        spec.J,
        spec.B,
        spec.Fc,
        spec.offset,
        spec.k,
        kp,
        kd,
        quantum,
        noise,
        fs_hz,
        substeps,
    )


def model_config(fleet: SyntheticFleet) -> ModelConfig:
    """The fleet.json entry of the synthetic model: encoder counts, drive gains, IDIM."""
    resolution = {spec.counts_per_rad for spec in fleet.axes}
    if len(resolution) != 1:
        raise DataError("the axes of one model must share one encoder resolution")
    return ModelConfig(
        name=fleet.model,
        axes=tuple(
            AxisConfig(spec.name, f"{spec.name}_u", f"{spec.name}_y", spec.k) for spec in fleet.axes
        ),
        output=OutputScale("counts", resolution.pop(), "rad"),
        method="idim",
    )


def fleet_config(fleet: SyntheticFleet) -> FleetConfig:
    """A fleet.json with the synthetic model as every robot's (``default_model``)."""
    model = model_config(fleet)
    return FleetConfig(models={model.name: model}, default_model=model.name)


def recorded_at(fleet: SyntheticFleet, robot: str, day: int) -> datetime:
    """When ``robot`` records its log of ``day``."""
    return FIRST_DAY + timedelta(days=day, minutes=fleet.robot_names().index(robot))


def log_text(axes: Sequence[AxisSpec], *, seconds: float, fs_hz: float, seed: Sequence[int]) -> str:
    """The CSV text of one log: ``time_s`` and per axis ``NAME_u`` (V), ``NAME_y`` (counts)."""
    columns = [np.arange(round(seconds * fs_hz)) / fs_hz]
    for index, spec in enumerate(axes):
        u, counts = simulate_axis(spec, seconds=seconds, fs_hz=fs_hz, seed=[*seed, index])
        columns += [u, counts]
    header = ",".join(["time_s", *(f"{s.name}_{c}" for s in axes for c in ("u", "y"))])
    row = ",".join(["%.6f", *(["%.6g", "%d"] * len(axes))])
    lists = [column.tolist() for column in columns]
    return header + "\n" + "\n".join(row % values for values in zip(*lists, strict=True)) + "\n"


def write_robot_day(
    directory: str | Path,
    fleet: SyntheticFleet,
    robot: str,
    day: int,
    *,
    seconds: float = 60.0,
    fs_hz: float = 1000.0,
) -> tuple[str, str, str]:
    """Write the log of ``robot`` on ``day`` as ``DIR/ROBOT/dayNNN.csv``.

    Returns the manifest row ``(path, robot, recorded_at)``, the path relative to ``directory``.
    """
    relative = Path(robot) / f"day{day:03d}.csv"
    index = fleet.robot_names().index(robot)
    text = log_text(
        fleet.truth(robot, day), seconds=seconds, fs_hz=fs_hz, seed=[fleet.seed, index, day]
    )
    write_text_atomic(Path(directory) / relative, text)
    return str(relative), robot, recorded_at(fleet, robot, day).isoformat()


def manifest_text(rows: Sequence[tuple[str, str, str]]) -> str:
    """A manifest (path,robot,recorded_at) of ``rows``."""
    return "path,robot,recorded_at\n" + "".join(f"{p},{r},{t}\n" for p, r, t in rows)


def reference_drifts(robots: Sequence[str]) -> tuple[Drift, ...]:
    """Coulomb friction +30 % over days 30-60 on one axis of three robots, and +10 % inertia
    from day 40 on a fourth: the drifts a fleet monitor must catch (``robots`` names the four).
    """
    if len(robots) != 4:
        raise DataError(f"reference_drifts needs 4 robots, got {len(robots)}")
    return (
        Drift(robots[0], "axis1", "Fc", "ramp", 30, 0.30, 60),
        Drift(robots[1], "axis2", "Fc", "ramp", 30, 0.30, 60),
        Drift(robots[2], "axis4", "Fc", "ramp", 30, 0.30, 60),
        Drift(robots[3], "axis3", "J", "step", 40, 0.10),
    )
