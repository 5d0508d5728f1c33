"""Virtual identification experiments: an excitation signal on one axis of the simulated SCARA.

The excited axis is driven open loop by the signal's voltage (bias included); the other three are
held at their start positions by the paper's PD gains. The log is what a real drive would record:
encoder positions (quantized, plus white noise) and a tachometer-like velocity (true velocity plus
white noise), sampled at t = n/fs while u[n] is held over [n/fs, (n+1)/fs) (sigcomp's convention).

Log file (CSV, SI units): ``time_s,u1,u2,u3,u4,q1,q2,q3,q4,dq1,dq2,dq3,dq4`` — u in V, q in rad
(axis 3: m), dq in rad/s (axis 3: m/s). Every joint has a range (``joint_range`` of the
parameter file): :func:`biased_tsp_for_axis` sizes the bias so that the run stays inside it, and
every experiment reports its travel against it (``joint_travel`` in the sidecar). A run that
needs more travel than a joint has is the reciprocating protocol's job
(:mod:`smcid.smc_design.workflows._reciprocating`), which also runs the excited axis in closed loop.

Sidecar JSON (``"schema": "smcid.experiment/1"``): the excited axis, the signal's parameters, the
noise and quantization, the start pose and the true Eq. 6 values of every axis at that pose
(J, B, k, Fc and ``offset`` = the constant gravity force), so identification can be scored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smcid._common.atomic import atomic_path
from smcid._common.errors import DataError
from smcid._common.jsonio import dumps_json
from smcid.identify._model import AxisModel, IdentifiedModel, parameter_units
from smcid.identify._parameters import ParameterEstimate
from smcid.sigcomp._protocol import ReciprocatingProtocol
from smcid.sigcomp._signals import ExcitationSignal, oatsp
from smcid.smc_design.control._baselines import PDController, PDGains, paper_pd_gains
from smcid.smc_design.plant._params import AXIS_NAMES
from smcid.smc_design.plant._ranges import TravelReport
from smcid.smc_design.plant._scara import AxisTruth, ScaraModel
from smcid.smc_design.plant._simulate import SimulationResult, encoder_quantization, simulate
from smcid.smc_design.plant._trajectory import quintic_joint

EXPERIMENT_SCHEMA = "smcid.experiment/1"
LOG_COLUMNS = (
    "time_s",
    *(f"u{i}" for i in range(1, 5)),
    *(f"q{i}" for i in range(1, 5)),
    *(f"dq{i}" for i in range(1, 5)),
)
# Quill height of the default start pose: near the top, so a downward-biased axis 3 has its stroke.
DEFAULT_START_D3_M = 0.02
# White measurement noise per axis: encoder (rad, m) and tachometer (rad/s, m/s).
DEFAULT_POSITION_NOISE = np.array([2e-6, 2e-6, 2e-7, 1e-5])
DEFAULT_VELOCITY_NOISE = np.array([1e-3, 1e-3, 1e-4, 5e-3])
# Share of the joint's range left ahead of q0 that a velocity-biased run may use.
BIAS_TRAVEL_SHARE = 0.8
# Travel of axis 2 over a run, rad, centred on the decoupled pose (see default_start_pose).
AXIS2_TRAVEL_RAD = 0.6


@dataclass(frozen=True, eq=False)
class AxisExperiment:
    """A logged excitation run on one axis; series (4, n) with time on the last axis.

    Attributes
    ----------
    axis : str
        The excited axis, "axis1" .. "axis4".
    signal : ExcitationSignal or ReciprocatingProtocol
        What was played on it (V): a test signal, or the reciprocating protocol.
    time_s : (n,) sample times, s.
    u : command voltages, V.
    q : measured (quantized, noisy) positions, rad / m.
    dq : measured velocities, rad/s / m/s.
    truth : the true Eq. 6 values of every axis at the start pose.
    offset : (4,) constant force of each axis at the start pose (gravity), N·m / N.
    q0 : (4,) start pose, rad / m.
    payload_kg, position_noise, velocity_noise, quantization, seed : the run's settings.
    travel : every joint's extremes (true positions) against its range.
    hold : how the axes were driven (for the sidecar).
    """

    axis: str
    signal: ExcitationSignal | ReciprocatingProtocol
    time_s: np.ndarray
    u: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    truth: tuple[AxisTruth, ...]
    offset: np.ndarray
    q0: np.ndarray
    payload_kg: float
    position_noise: np.ndarray
    velocity_noise: np.ndarray
    quantization: np.ndarray
    seed: int
    travel: TravelReport | None = None
    hold: str = "other axes held at q0 by smcid.smc_design.control._baselines.paper_pd_gains()"

    @property
    def axis_index(self) -> int:
        """0-based index of the excited axis."""
        return AXIS_NAMES.index(self.axis)

    @property
    def excited_truth(self) -> AxisTruth:
        """The true Eq. 6 values of the excited axis."""
        return self.truth[self.axis_index]

    def to_dict(self) -> dict[str, Any]:
        """The sidecar JSON (no series)."""
        return {
            "schema": EXPERIMENT_SCHEMA,
            "axis": self.axis,
            "columns": list(LOG_COLUMNS),
            "units": {"time_s": "s", "u": "V", "q": "rad (axis3: m)", "dq": "rad/s (axis3: m/s)"},
            "fs_hz": self.signal.fs_hz,
            "n_rows": int(self.time_s.size),
            "signal": self.signal.to_dict(),
            "payload_kg": self.payload_kg,
            "q0": self.q0.tolist(),
            "position_noise_std": self.position_noise.tolist(),
            "velocity_noise_std": self.velocity_noise.tolist(),
            "quantization": self.quantization.tolist(),
            "seed": self.seed,
            "hold": self.hold,
            "truth": [
                {**t.to_dict(), "offset": float(self.offset[i])} for i, t in enumerate(self.truth)
            ],
            "joint_travel": None if self.travel is None else self.travel.to_dict(),
        }

    def log_array(self) -> np.ndarray:
        """The log as an (n, 13) array in :data:`LOG_COLUMNS` order."""
        return np.column_stack([self.time_s, self.u.T, self.q.T, self.dq.T])


def decoupled_elbow_rad(model: ScaraModel) -> float:
    """The elbow angle θ2 (rad) at which axes 1 and 2 are inertially decoupled, H12 = 0.

    Held by a servo of finite bandwidth, a coupled neighbour stops being held at high
    frequency, and the excited axis then shows the Schur complement H11 − H12²/(H22 + n²J_m)
    instead of its Eq. 6 inertia H11 + n²J_m (13 % lower on axis 1 at θ2 = 90°). At
    cos θ2 = −H22/b, H12 = 0 and the experiment measures the Eq. 6 values; the only remaining
    coupling is the tool inertia I4 (< 0.1 %).
    """
    m = model.mass_matrix(np.zeros(4))
    # H12(θ2) = H22 + b cos θ2 and H12(0) = H22 + b
    h22 = m[1, 1]
    b = m[0, 1] - h22
    return float(np.arccos(np.clip(-h22 / b, -1.0, 1.0)))


def default_start_pose(model: ScaraModel, axis: str | None = None) -> np.ndarray:
    """Start pose (rad, rad, m, rad) of an experiment on ``axis``.

    θ2 at the decoupled elbow angle (:func:`decoupled_elbow_rad`), except for an axis-2 run,
    which starts :data:`AXIS2_TRAVEL_RAD`/2 before it so its travel is centred there (H12
    then stays within ±0.3·b, < 2 % of J2); the quill near the top (d3 = 20 mm).
    """
    q2 = decoupled_elbow_rad(model)
    if axis is not None and _axis_index(axis) == 1:
        q2 -= 0.5 * AXIS2_TRAVEL_RAD
    return np.array([0.0, q2, DEFAULT_START_D3_M, 0.0])


class _OneAxisExcitation:
    """Open-loop signal on one axis, PD hold on the others (the simulator's controller)."""

    def __init__(self, waveform: np.ndarray, index: int, fs_hz: float, hold: PDController):
        self.waveform = waveform
        self.index = index
        self.fs_hz = fs_hz
        self.hold = hold

    def reset(self, n_batch: int | None = None) -> None:
        self.hold.reset(n_batch)

    def __call__(self, t_s, q, dq, qd, dqd, ddqd) -> np.ndarray:
        u = np.array(self.hold(t_s, q, dq, qd, dqd, ddqd), dtype=float)
        k = min(round(t_s * self.fs_hz), self.waveform.size - 1)
        u[..., self.index] = self.waveform[k]
        return u


def _axis_index(axis: str) -> int:
    if axis not in AXIS_NAMES:
        raise DataError(f"axis={axis!r} must be one of {list(AXIS_NAMES)}")
    return AXIS_NAMES.index(axis)


def _per_axis(value: object, name: str) -> np.ndarray:
    arr = np.array(np.broadcast_to(np.asarray(value, dtype=float), (4,)))
    if not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise DataError(f"{name}={arr.tolist()} must be 4 finite values >= 0")
    return arr


def biased_tsp_for_axis(
    model: ScaraModel,
    axis: str,
    *,
    q0: np.ndarray | None = None,
    n_samples: int = 4096,
    stretch: int | None = None,
    periods: int = 4,
    warmup: int = 1,
    fs_hz: float = 1000.0,
) -> ExcitationSignal:
    """A velocity-biased OATSP for one axis: the axis keeps moving one way through the run.

    The bias voltage drives the axis at a mean velocity v0: on axis 2, AXIS2_TRAVEL_RAD over
    the run (its inertial coupling to axis 1 varies with θ2); on the others, 80 % of the joint's
    range left ahead of q0 (upward; the quill downward) over the run, so that it stays inside.
    The TSP amplitude is 0.5·v0·B/k, so the velocity swing (at most amplitude·k/B at low
    frequency) stays below v0/2 and the velocity never reverses.

    Parameters
    ----------
    model : ScaraModel
        The plant (its true Eq. 6 values at ``q0`` size the signal).
    axis : str
        "axis1" .. "axis4".
    q0 : array (4,), optional
        Start pose, rad / m (default :func:`default_start_pose`).
    n_samples, stretch, periods, warmup, fs_hz
        As :func:`smcid.sigcomp._signals.oatsp` (fs in Hz).

    Raises
    ------
    DataError
        Unknown axis, or the bias plus amplitude exceeds 80 % of the voltage limit, or the
        joint has no range left ahead of ``q0``.
    """
    index = _axis_index(axis)
    q0 = default_start_pose(model, axis) if q0 is None else np.asarray(q0, dtype=float)
    truth = model.axis_models(q0)[index]
    duration_s = n_samples * (periods + warmup) / fs_hz
    if index == 1:
        v0 = AXIS2_TRAVEL_RAD / duration_s
    else:
        room = float(model.params.joint_range[index, 1] - q0[index])
        if room <= 0.0:
            raise DataError(
                f"q0[{index}]={q0[index]} leaves no range ahead for a biased {axis} run "
                f"(range {model.params.joint_range[index].tolist()})"
            )
        v0 = BIAS_TRAVEL_SHARE * room / duration_s
    constant_force = truth.Fc + float(model.gravity(q0)[index])
    bias = (truth.B * v0 + constant_force) / truth.k
    amplitude = 0.5 * v0 * truth.B / truth.k
    limit = float(model.params.voltage_limit_v[index])
    if abs(bias) + amplitude > 0.8 * limit:
        raise DataError(
            f"{axis}: bias {bias:.3g} V + amplitude {amplitude:.3g} V exceeds 80 % of the "
            f"voltage limit {limit:g} V"
        )
    return oatsp(
        n_samples,
        stretch,
        fs_hz=fs_hz,
        amplitude=amplitude,
        bias=bias,
        periods=periods,
        warmup=warmup,
    )


def run_axis_experiment(
    model: ScaraModel,
    signal: ExcitationSignal,
    axis: str,
    *,
    q0: np.ndarray | None = None,
    hold_gains: PDGains | None = None,
    position_noise: float | np.ndarray | None = None,
    velocity_noise: float | np.ndarray | None = None,
    counts_per_motor_rev: int | None = 8192,
    seed: int = 0,
    substeps: int = 4,
) -> AxisExperiment:
    """Play ``signal`` (V) on ``axis`` of the virtual robot and log it like a real drive.

    Parameters
    ----------
    model : ScaraModel
        The "true" plant.
    signal : ExcitationSignal
        Excitation in V; its ``fs_hz`` is the sample rate of the run and of the log.
    axis : str
        "axis1" .. "axis4".
    q0 : array (4,), optional
        Start pose, rad / m (default :func:`default_start_pose`); the others are held there.
    hold_gains : PDGains, optional
        PD gains holding the other axes (default :func:`paper_pd_gains`).
    position_noise, velocity_noise : float or array (4,), optional
        Std of white noise on the logged q (rad / m) and dq (rad/s / m/s); defaults
        :data:`DEFAULT_POSITION_NOISE`, :data:`DEFAULT_VELOCITY_NOISE`.
    counts_per_motor_rev : int or None
        Motor encoder resolution for quantizing q (None: no quantization).
    seed : int
        Seed of the noise draws.
    substeps : int
        RK4 steps per sample.

    Returns
    -------
    AxisExperiment
    """
    index = _axis_index(axis)
    q0 = default_start_pose(model, axis) if q0 is None else np.array(q0, dtype=float)
    gains = paper_pd_gains(1.0 / signal.fs_hz) if hold_gains is None else hold_gains
    waveform = signal.waveform()
    controller = _OneAxisExcitation(waveform, index, signal.fs_hz, PDController.from_gains(gains))
    return logged_experiment(
        model, signal, axis, controller, q0=q0, n_samples=waveform.size,
        position_noise=position_noise, velocity_noise=velocity_noise,
        counts_per_motor_rev=counts_per_motor_rev, seed=seed, substeps=substeps,
    )  # fmt: skip


def logged_experiment(
    model: ScaraModel,
    signal: ExcitationSignal | ReciprocatingProtocol,
    axis: str,
    controller: Any,
    *,
    q0: np.ndarray,
    n_samples: int,
    position_noise: float | np.ndarray | None = None,
    velocity_noise: float | np.ndarray | None = None,
    counts_per_motor_rev: int | None = 8192,
    seed: int = 0,
    substeps: int = 4,
    hold: str | None = None,
) -> AxisExperiment:
    """Simulate ``controller`` from rest at ``q0`` for ``n_samples`` and log it like a drive.

    The controller sees the encoder (quantized) position, as in :func:`run_axis_experiment`,
    whose parameters these are; ``hold`` describes how the axes were driven (for the sidecar).
    """
    step = (
        None if counts_per_motor_rev is None else encoder_quantization(model, counts_per_motor_rev)
    )
    ts_s = 1.0 / signal.fs_hz
    run = simulate(
        model,
        controller,
        quintic_joint(q0, q0, n_samples * ts_s, name="hold"),
        ts_s=ts_s,
        substeps=substeps,
        t_end_s=(n_samples - 1) * ts_s,
        q0=q0,
        dq0=np.zeros(4),
        quantization=step,
    )
    return experiment_from_run(
        model, signal, axis, run, q0=q0, position_noise=position_noise,
        velocity_noise=velocity_noise, encoder_step=step, seed=seed, hold=hold,
    )  # fmt: skip


def experiment_from_run(
    model: ScaraModel,
    signal: ExcitationSignal | ReciprocatingProtocol,
    axis: str,
    run: SimulationResult,
    *,
    q0: np.ndarray,
    position_noise: float | np.ndarray | None = None,
    velocity_noise: float | np.ndarray | None = None,
    encoder_step: np.ndarray | None = None,
    seed: int = 0,
    hold: str | None = None,
) -> AxisExperiment:
    """Log a simulated run like a drive: q quantized to ``encoder_step`` (rad / m; None for
    none) plus white noise, dq plus white noise (defaults as :func:`run_axis_experiment`)."""
    pos_noise = _per_axis(
        DEFAULT_POSITION_NOISE if position_noise is None else position_noise, "position_noise"
    )
    vel_noise = _per_axis(
        DEFAULT_VELOCITY_NOISE if velocity_noise is None else velocity_noise, "velocity_noise"
    )
    step = np.zeros(4) if encoder_step is None else np.asarray(encoder_step, dtype=float)
    rng = np.random.default_rng(seed)
    q_meas = run.q
    if encoder_step is not None:
        q_meas = np.round(q_meas / step[:, None]) * step[:, None]
    q_meas = q_meas + pos_noise[:, None] * rng.standard_normal(q_meas.shape)
    dq_meas = run.dq + vel_noise[:, None] * rng.standard_normal(run.dq.shape)
    extra = {} if hold is None else {"hold": hold}
    return AxisExperiment(
        axis=axis,
        signal=signal,
        time_s=run.t_s,
        u=run.u,
        q=q_meas,
        dq=dq_meas,
        truth=model.axis_models(q0),
        offset=model.gravity(q0),
        q0=np.asarray(q0, dtype=float),
        payload_kg=model.payload_kg,
        position_noise=pos_noise,
        velocity_noise=vel_noise,
        quantization=step,
        seed=int(seed),
        travel=run.travel(),
        **extra,
    )


@dataclass(frozen=True)
class ExperimentFiles:
    """Where :func:`write_experiment` put the log, its sidecar and (optionally) signal.json."""

    csv_path: Path
    json_path: Path
    signal_path: Path | None = None


def write_experiment(
    experiment: AxisExperiment,
    csv_path: str | Path,
    *,
    json_path: str | Path | None = None,
    signal_path: str | Path | None = None,
) -> ExperimentFiles:
    """Write the log CSV (:data:`LOG_COLUMNS`) and its sidecar JSON, each atomically.

    Parameters
    ----------
    experiment : AxisExperiment
    csv_path : path
        The log; the sidecar defaults to the same name with suffix ``.json``.
    json_path : path, optional
        The sidecar with the truth.
    signal_path : path, optional
        Also write the played signal (or protocol) as a ``signal.json`` (what ``smcid identify
        --excitation`` reads).

    Returns
    -------
    ExperimentFiles
        The paths written: the log, the sidecar and, with ``signal_path``, the signal.
    """
    csv_path = Path(csv_path)
    json_path = csv_path.with_suffix(".json") if json_path is None else Path(json_path)
    paths = [csv_path, json_path] + ([] if signal_path is None else [Path(signal_path)])
    if len(set(paths)) != len(paths):
        raise DataError(f"output paths {[str(p) for p in paths]} must all differ")
    header = ",".join(LOG_COLUMNS)
    with atomic_path(csv_path) as tmp:
        np.savetxt(tmp, experiment.log_array(), fmt="%.10g", delimiter=",", header=header,
                   comments="")  # fmt: skip
    text = dumps_json(experiment.to_dict())
    with atomic_path(json_path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    if signal_path is None:
        return ExperimentFiles(csv_path, json_path)
    with atomic_path(Path(signal_path)) as tmp:
        tmp.write_text(dumps_json(experiment.signal.to_dict()), encoding="utf-8")
    return ExperimentFiles(csv_path, json_path, Path(signal_path))


def true_model(
    model: ScaraModel,
    q: np.ndarray,
    *,
    rel_stderr: float = 0.0,
    fs_hz: float = 1000.0,
    n_samples: int = 4096,
) -> IdentifiedModel:
    """The virtual robot's own Eq. 6 values at pose ``q`` as a model.json model.

    What a perfect identification would return: a reference for Bode plots and for designing
    gains without an experiment. Each axis has ``method="reference"``, the true J, B, k and Fc
    (offset 0: gravity is part of the disturbance) and standard errors of ``rel_stderr`` times
    J and B (0: exactly known).

    Parameters
    ----------
    model : ScaraModel
        The plant.
    q : array (4,)
        Pose, rad (axis 3: m).
    rel_stderr : float
        Relative standard error given to J and B.
    fs_hz : float
        Sampling rate recorded in the model, Hz.
    n_samples : int
        Number of samples recorded in the model.

    Returns
    -------
    IdentifiedModel
        The four axes (``method="reference"``) in physical units, with the input in V (k the
        drive gain, N·m/V or N/V), fit 100 %.
    """
    if not (math.isfinite(rel_stderr) and rel_stderr >= 0.0):
        raise DataError(f"rel_stderr={rel_stderr} must be a finite number >= 0")
    axes = []
    for index, truth in enumerate(model.axis_models(np.asarray(q, dtype=float))):
        axes.append(
            AxisModel(
                name=truth.name,
                method="reference",
                k=truth.k,
                parameters=ParameterEstimate(
                    J=truth.J,
                    B=truth.B,
                    Fc=truth.Fc,
                    J_stderr=rel_stderr * truth.J,
                    B_stderr=rel_stderr * truth.B,
                    Fc_stderr=0.0,
                    offset_stderr=0.0,
                ),
                delay_s=0.0,
                fit_percent=100.0,
                fs_hz=float(fs_hz),
                n_samples=int(n_samples),
                units=parameter_units(linear=index == 2, input_unit="V", physical=True),
                input_unit="V",
            )
        )
    return IdentifiedModel(tuple(axes))
