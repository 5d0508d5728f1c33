"""Reference trajectories in joint space: quintic moves, straight Cartesian lines, CSV files.

Two built-in moves from the paper, by name:

``paper-sim``
    §3's simulation move (250, 100, 20 mm, 40°) → (250, −100, 200 mm, −40°): a straight line in
    Cartesian space (the paper planned it on its off-line programming system and converted it to
    joint angles), x, y, z, φ all on one quintic time law, right elbow, 1.0 s (the paper gives no
    duration; 1 s matches its experiment and keeps the 8 kg move well inside the ±10 V command).
``paper-exp``
    §4's experiment move (400, 150) → (400, −130) mm, a straight x–y line in 1 s, z = 200 mm.
    The experiment drove axes 1 and 2 only, so the tool angle follows θ1 + θ2 from end to end
    and axis 4 starts and ends at 0.

Trajectory file (``--trajectory FILE``): CSV with header ``time_s,q1,q2,q3,q4`` (any column order,
extra columns ignored), time in s strictly increasing from any start (shifted to 0), joints in
rad, rad, m, rad. Velocities and accelerations come from a not-a-knot cubic spline through the
rows (at least 4). Beyond the last row the final position is held at rest.
``data/example_trajectory.csv`` is ``paper-exp`` sampled every 10 ms in this format.
"""

from __future__ import annotations

import csv
import dataclasses
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from smcid._common.errors import DataError
from smcid._common.inputs import read_input_bytes
from smcid.smc_design.plant._kinematics import (
    Pose,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
)
from smcid.smc_design.plant._params import ScaraParams

PAPER_TRAJECTORIES = ("paper-sim", "paper-exp")
FILE_COLUMNS = ("time_s", "q1", "q2", "q3", "q4")
#: Largest trajectory file read, bytes (a million rows); checked before it is read.
MAX_TRAJECTORY_BYTES = 64 * 1024 * 1024
#: Longest move a file may describe, s, and its smallest time step, s: every validation run
#: simulates the whole move at sub-millisecond steps.
MAX_DURATION_S = 600.0
MIN_STEP_S = 1e-6
_SINGULAR_S2 = 1e-3  # |sin θ2| below this makes the line's joint rates blow up


@dataclass(frozen=True)
class TrajectorySample:
    """Desired joint motion at some times: shape (4,) for a scalar time, (4, n) for n times.

    q in rad / m, dq in rad/s / m/s, ddq in rad/s² / m/s².
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


@dataclass(frozen=True)
class Trajectory:
    """A desired joint trajectory defined for all t ≥ 0 (held at rest after ``duration_s``).

    Attributes
    ----------
    name : str
        "paper-sim", "paper-exp", "quintic-joint", "cartesian-line" or the file path.
    duration_s : float
        Length of the move, s.
    description : str
        One line: what the move is.
    """

    name: str
    duration_s: float
    description: str
    _sampler: Callable[[np.ndarray], TrajectorySample] = field(repr=False, compare=False)

    def sample(self, t_s: float | np.ndarray) -> TrajectorySample:
        """Desired q, dq, ddq at time(s) ``t_s`` (s); (4,) for a scalar, (4, n) for an array."""
        t = np.asarray(t_s, dtype=float)
        if not np.all(np.isfinite(t)):
            raise DataError(f"t_s contains non-finite values: {t[~np.isfinite(t)][:3].tolist()}")
        out = self._sampler(np.atleast_1d(t).ravel())
        if t.ndim == 0:
            return TrajectorySample(out.q[:, 0], out.dq[:, 0], out.ddq[:, 0])
        return out

    @property
    def start(self) -> np.ndarray:
        """Joint positions at t = 0, (4,)."""
        return self.sample(0.0).q

    @property
    def end(self) -> np.ndarray:
        """Joint positions at the end of the move, (4,)."""
        return self.sample(self.duration_s).q

    def to_dict(self) -> dict[str, object]:
        """JSON-safe summary: name, duration, description, start and end joints."""
        return {
            "name": self.name,
            "duration_s": self.duration_s,
            "description": self.description,
            "start_q": self.start.tolist(),
            "end_q": self.end.tolist(),
        }


def quintic_profile(t_s: np.ndarray, duration_s: float) -> tuple[np.ndarray, ...]:
    """Quintic time law s(t) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/T clipped to [0, 1]; returns s, ṡ, s̈."""
    tau = np.clip(np.asarray(t_s, dtype=float) / duration_s, 0.0, 1.0)
    s = tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))
    ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / duration_s
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration_s**2
    return s, ds, dds


def _check_duration(duration_s: float) -> float:
    duration_s = float(duration_s)
    if not np.isfinite(duration_s) or duration_s <= 0.0:
        raise DataError(f"duration_s={duration_s} must be a finite number > 0")
    return duration_s


def _joint_vector(q: np.ndarray, name: str) -> np.ndarray:
    q = np.array(q, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise DataError(f"{name}={q.tolist()} must be 4 finite joint values (rad, rad, m, rad)")
    return q


def quintic_joint(
    q0: np.ndarray, q1: np.ndarray, duration_s: float, *, name: str = "quintic-joint"
) -> Trajectory:
    """Point-to-point move in joint space with a quintic time law (rest to rest).

    Parameters
    ----------
    q0, q1 : array (4,)
        Start and end joints, rad / m.
    duration_s : float
        Move time, s.
    """
    q0 = _joint_vector(q0, "q0")
    q1 = _joint_vector(q1, "q1")
    duration_s = _check_duration(duration_s)
    delta = (q1 - q0)[:, None]

    def sampler(t: np.ndarray) -> TrajectorySample:
        s, ds, dds = quintic_profile(t, duration_s)
        return TrajectorySample(q0[:, None] + delta * s, delta * ds, delta * dds)

    return Trajectory(name, duration_s, f"quintic joint move in {duration_s:g} s", sampler)


def cartesian_line(
    params: ScaraParams,
    p0: Pose,
    p1: Pose,
    duration_s: float,
    *,
    elbow: str = "right",
    name: str = "cartesian-line",
) -> Trajectory:
    """Straight tool line p0 → p1 (x, y, z and φ together) on a quintic time law.

    Parameters
    ----------
    params : ScaraParams
    p0, p1 : Pose
        Start and end pose, m and rad (scalars).
    duration_s : float
        Move time, s.
    elbow : {"right", "left"}
        Arm configuration kept along the line.

    Raises
    ------
    DataError
        A point of the line is unreachable or (near-)singular, or ``duration_s`` ≤ 0.
    """
    duration_s = _check_duration(duration_s)
    a = p0.as_array()
    b = p1.as_array()
    if a.shape != (4,) or b.shape != (4,):
        raise DataError("p0 and p1 must be single poses (scalars), not time series")
    delta = (b - a)[:, None]
    check = inverse_kinematics(
        params, Pose(*(a[:, None] + delta * np.linspace(0, 1, 201))), elbow=elbow
    )
    s2 = np.abs(np.sin(check[1]))
    if np.min(s2) < _SINGULAR_S2:
        raise DataError(
            f"line from (x={a[0] * 1e3:.1f}, y={a[1] * 1e3:.1f}) mm to (x={b[0] * 1e3:.1f}, "
            f"y={b[1] * 1e3:.1f}) mm passes through the arm singularity |sin θ2|={np.min(s2):.2e}"
        )
    l1, l2 = params.link_length_m[:2]
    q1_start = check[0, 0]

    def sampler(t: np.ndarray) -> TrajectorySample:
        s, ds, dds = quintic_profile(t, duration_s)
        pose = a[:, None] + delta * s
        q = inverse_kinematics(params, Pose(*pose), elbow=elbow)
        # inverse_kinematics wraps θ1 into [-π, π); a line crossing the −x axis must not jump.
        # Along a straight line θ1 moves by less than π, so unwrapping around the start suffices.
        q[0] = q1_start + np.mod(q[0] - q1_start + np.pi, 2.0 * np.pi) - np.pi
        q[3] = q[0] + q[1] - pose[3]
        jac = np.moveaxis(jacobian(params, q), -1, 0)
        dq = np.linalg.solve(jac, (delta * ds).T[..., None])[..., 0].T
        q12, dq12 = q[0] + q[1], dq[0] + dq[1]
        bias = np.zeros_like(q)
        bias[0] = -l1 * np.cos(q[0]) * dq[0] ** 2 - l2 * np.cos(q12) * dq12**2
        bias[1] = -l1 * np.sin(q[0]) * dq[0] ** 2 - l2 * np.sin(q12) * dq12**2
        ddq = np.linalg.solve(jac, (delta * dds - bias).T[..., None])[..., 0].T
        return TrajectorySample(q, dq, ddq)

    return Trajectory(name, duration_s, f"straight tool line in {duration_s:g} s", sampler)


def paper_trajectory(name: str, params: ScaraParams | None = None) -> Trajectory:
    """The paper's simulation (``"paper-sim"``) or experiment (``"paper-exp"``) move.

    Parameters
    ----------
    name : {"paper-sim", "paper-exp"}
    params : ScaraParams, optional
        Robot parameters (default: the project's parameter file).
    """
    if name not in PAPER_TRAJECTORIES:
        raise DataError(f"trajectory name={name!r} must be one of {list(PAPER_TRAJECTORIES)}")
    if params is None:
        from smcid.smc_design.plant._params import load_scara_params

        params = load_scara_params()
    if name == "paper-sim":
        traj = cartesian_line(
            params,
            Pose.from_mm_deg(250.0, 100.0, 20.0, 40.0),
            Pose.from_mm_deg(250.0, -100.0, 200.0, -40.0),
            1.0,
            name=name,
        )
        description = (
            "paper §3 simulation move (250,100,20 mm,40°)→(250,-100,200 mm,-40°), line, 1 s"
        )
    else:
        ends = []
        for y_mm in (150.0, -130.0):
            q = inverse_kinematics(params, Pose.from_mm_deg(400.0, y_mm, 200.0, 0.0))
            ends.append(Pose(400e-3, y_mm * 1e-3, 0.2, float(q[0] + q[1])))
        traj = cartesian_line(params, ends[0], ends[1], 1.0, name=name)
        description = "paper §4 experiment move (400,150)→(400,-130) mm in the x-y plane, line, 1 s"
    return dataclasses.replace(traj, description=description)


def load_trajectory(name_or_path: str | Path, params: ScaraParams | None = None) -> Trajectory:
    """A built-in move by name (``paper-sim``, ``paper-exp``) or a trajectory CSV file.

    Raises
    ------
    DataError
        Unknown name that is not an existing file, a malformed file (the message names the
        file, the column or row and the value), or a move that leaves a joint's range
        (``params.joint_range``): no robot could follow it.
    """
    text = str(name_or_path)
    if text in PAPER_TRAJECTORIES:
        return paper_trajectory(text, params)
    path = Path(text)
    if not path.is_file():
        raise DataError(
            f"trajectory={text!r} is neither a built-in name {list(PAPER_TRAJECTORIES)} nor a file"
        )
    if params is None:
        from smcid.smc_design.plant._params import load_scara_params

        params = load_scara_params()
    limits = [
        (f"q{index + 1}", "m" if index == 2 else "rad", (float(low), float(high)))
        for index, (low, high) in enumerate(params.joint_range)
    ]
    return _file_trajectory(path, FILE_COLUMNS, limits)


def load_axes_trajectory(
    path: str | Path,
    names: Sequence[str],
    *,
    units: Sequence[str] | None = None,
    ranges: Sequence[tuple[float, float] | None] | None = None,
) -> Trajectory:
    """A trajectory CSV for any axes: columns ``time_s`` and one per axis name (rad or m).

    Same rules as the robot's trajectory file (:func:`load_trajectory`): time strictly
    increasing, at least 4 rows, a spline through them, held at rest after the last.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    names : sequence of str
        The axes' names, one column each.
    units : sequence of str, optional
        Each axis' position unit ("rad" or "m"), for the messages; default "rad".
    ranges : sequence of (float, float) or None, optional
        Each axis' position limits (rad or m; None: unlimited). The rows must lie inside,
        the spline between them within a thousandth of the span.

    Raises
    ------
    DataError
        A missing file or column, a malformed row (names the file, the column or row, the
        value), or a move that leaves an axis' range.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"trajectory={str(path)!r} is not a file")
    units = list(units) if units is not None else ["rad"] * len(names)
    ranges = list(ranges) if ranges is not None else [None] * len(names)
    if not len(units) == len(ranges) == len(names):
        raise ValueError("names, units and ranges must have one entry per axis")
    limits = list(zip(names, units, ranges, strict=True))
    return _file_trajectory(path, ("time_s", *names), limits)


def _file_trajectory(
    path: Path,
    columns: Sequence[str],
    limits: Sequence[tuple[str, str, tuple[float, float] | None]],
) -> Trajectory:
    """The spline trajectory through the rows of a CSV file with ``columns``, kept inside
    ``limits`` (per joint column: label, unit, range or None)."""
    t, q = _read_trajectory_csv(path, tuple(columns))
    from scipy.interpolate import CubicSpline  # scipy.interpolate is slow to import

    spline = CubicSpline(t, q, axis=1, bc_type="not-a-knot")
    velocity, accel = spline.derivative(1), spline.derivative(2)
    duration = float(t[-1])
    # The rows exactly; the spline between them within a thousandth of each range (it may
    # overshoot a limit the rows only touch by a rounding error).
    _check_inside(path, t, q, limits, tolerance=0.0)
    times = np.linspace(0.0, duration, max(2001, 4 * t.size))
    _check_inside(path, times, spline(times), limits, tolerance=1e-3)

    def sampler(times: np.ndarray) -> TrajectorySample:
        tc = np.clip(times, 0.0, duration)
        moving = (times >= 0.0) & (times <= duration)
        return TrajectorySample(spline(tc), velocity(tc) * moving, accel(tc) * moving)

    return Trajectory(str(path), duration, f"trajectory file {path.name}, {len(t)} rows", sampler)


def _check_inside(
    path: Path,
    times: np.ndarray,
    q: np.ndarray,
    limits: Sequence[tuple[str, str, tuple[float, float] | None]],
    *,
    tolerance: float,
) -> None:
    """DataError naming the first joint, time and value of ``q`` (one row per joint) outside
    its range (widened by ``tolerance`` times the range's span).

    ``limits`` holds per row the joint's label, its unit and its range (None: no limit).
    """
    for index, (label, unit, bounds) in enumerate(limits):
        if bounds is None:
            continue
        low, high = bounds
        slack = tolerance * (high - low)
        outside = np.flatnonzero((q[index] < low - slack) | (q[index] > high + slack))
        if outside.size:
            at = int(outside[0])
            raise DataError(
                f"{path}: {label} reaches {q[index, at]:.6g} {unit} at t = {times[at]:.6g} "
                f"s, outside the joint's range [{low:g}, {high:g}] {unit}: no robot could "
                f"follow this move"
            )


def _read_trajectory_csv(
    path: Path, columns: tuple[str, ...] = FILE_COLUMNS
) -> tuple[np.ndarray, np.ndarray]:
    """Rows of a trajectory CSV as time (n,) starting at 0 and one row per joint column."""
    raw = read_input_bytes(path, max_bytes=MAX_TRAJECTORY_BYTES, what="trajectory CSV")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise DataError(f"{path}: not a CSV table ({exc})") from None
    if not rows:
        raise DataError(f"{path}: empty file; expected header {','.join(columns)}")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in columns if c not in header]
    if missing:
        raise DataError(f"{path}: column(s) {missing} missing; header is {header}")
    cols = [header.index(c) for c in columns]
    data = []
    linenos = []
    for lineno, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        try:
            values = [float(row[c]) for c in cols]
        except (IndexError, ValueError) as exc:
            raise DataError(f"{path}: row {lineno} {row}: {list(columns)} must be numbers") from exc
        bad = [columns[i] for i, v in enumerate(values) if not np.isfinite(v)]
        if bad:
            raise DataError(f"{path}: row {lineno} column {bad[0]} is not finite: {row}")
        data.append(values)
        linenos.append(lineno)
    if len(data) < 4:
        raise DataError(f"{path}: {len(data)} data rows; at least 4 are needed for the spline")
    arr = np.array(data)
    dt = np.diff(arr[:, 0])
    if np.any(dt <= 0.0):
        k = int(np.flatnonzero(dt <= 0.0)[0])
        raise DataError(
            f"{path}: time_s must increase strictly; row {linenos[k + 1]} has "
            f"{arr[k + 1, 0]} after {arr[k, 0]}"
        )
    if np.any(dt < MIN_STEP_S):
        k = int(np.flatnonzero(dt < MIN_STEP_S)[0])
        raise DataError(
            f"{path}: row {linenos[k + 1]}: time step {dt[k]:.3g} s is below {MIN_STEP_S:g} s "
            f"(is time_s in seconds?)"
        )
    duration = float(arr[-1, 0] - arr[0, 0])
    if duration > MAX_DURATION_S:
        raise DataError(
            f"{path}: the move lasts {duration:.6g} s, more than {MAX_DURATION_S:g} s "
            f"(is time_s in seconds?)"
        )
    return arr[:, 0] - arr[0, 0], arr[:, 1:].T


def trajectory_pose(params: ScaraParams, trajectory: Trajectory, t_s: np.ndarray) -> Pose:
    """Desired tool pose along ``trajectory`` at times ``t_s`` (s)."""
    return forward_kinematics(params, trajectory.sample(t_s).q)


def hold_axes(trajectory: Trajectory, held: Sequence[int]) -> Trajectory:
    """``trajectory`` with the joints ``held`` (indices 0..3) kept at their start, at rest.

    The move of an experiment that drives some axes only (the paper's §4 drives axes 1 and 2):
    the held joints' reference is their position at t = 0 with zero velocity and acceleration.
    The name is kept, so runs on the held move report the move they came from.

    Raises
    ------
    DataError
        An index outside 0..3 or listed twice.
    """
    indices = sorted(int(i) for i in held)
    if len(set(indices)) != len(indices) or any(not 0 <= i < 4 for i in indices):
        raise DataError(f"held={list(held)} must list distinct joint indices in 0..3")
    if not indices:
        return trajectory
    start = trajectory.start

    def sampler(t: np.ndarray) -> TrajectorySample:
        out = trajectory.sample(t)
        q, dq, ddq = (np.array(x, dtype=float) for x in (out.q, out.dq, out.ddq))
        for i in indices:
            q[i], dq[i], ddq[i] = start[i], 0.0, 0.0
        return TrajectorySample(q, dq, ddq)

    held_names = ", ".join(f"axis{i + 1}" for i in indices)
    description = f"{trajectory.description}; {held_names} held at the start"
    return Trajectory(trajectory.name, trajectory.duration_s, description, sampler)
