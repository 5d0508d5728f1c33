"""The reciprocating protocol on one axis of the virtual SCARA (what ``smcid demo`` runs).

The excited axis tracks ``q_start + q_ref`` (:class:`smcid.sigcomp._protocol.ReciprocatingProtocol`)
with the same PD position loop the others use to hold their start positions (the paper's gains,
:func:`smcid.smc_design.control._baselines.paper_pd_gains`), and the test signal is added to its
drive input, as a user would do on the real robot. Every axis stays inside its joint range: the
stroke is planned inside it, and the run reports its travel (``AxisExperiment.travel``).

Each axis' plan (:data:`PLANS`) is sized as docs/protocol.md describes:

* axis 1 strokes 2 rad, from -1 to 1 rad (range ±2.53), axis 2 held at the elbow angle where
  the two arm axes are inertially decoupled (see
  :func:`smcid.smc_design.workflows._experiments.decoupled_elbow_rad`);
* axis 2 strokes 0.25 rad centred on that angle (within ±0.125 rad of it the coupling to the
  held axis 1 lowers the measured inertia by well under 0.1 %) inside its ±2.62 rad range;
* the quill strokes 0.3 m, from 0.05 to 0.35 m of its 0.40 m;
* the wrist strokes 6 rad, from -3 to 3 rad (range ±6.28).

The amplitude keeps the test signal's velocity swing below half the speed:
``A = V / (2 k / (B + k kd))`` (:func:`smcid.sigcomp._protocol.amplitude_for_speed`) with the axis'
nominal k, B and its loop's kd. The protocol knows the encoder's step: the speed advances a
golden fraction of a count per sample and the strokes start at sub-count offsets, so that the
quantization error varies like noise (:class:`smcid.sigcomp._protocol.ReciprocatingProtocol`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smcid._common.errors import DataError
from smcid.sigcomp._protocol import (
    ReciprocatingProtocol,
    amplitude_for_speed,
    off_grid_speed,
    pd_peak_velocity_gain,
    reciprocating,
)
from smcid.smc_design.control._baselines import PDController, PDGains, paper_pd_gains
from smcid.smc_design.plant._params import AXIS_NAMES
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import encoder_quantization, simulate_batch
from smcid.smc_design.plant._trajectory import quintic_joint
from smcid.smc_design.workflows._experiments import (
    AxisExperiment,
    decoupled_elbow_rad,
    default_start_pose,
    experiment_from_run,
)


@dataclass(frozen=True)
class AxisPlan:
    """Where and how fast one axis strokes.

    Attributes
    ----------
    start : float or None
        Position at the start (the bottom of the stroke), rad (m); None for axis 2: centred on
        the decoupled elbow angle.
    stroke, speed : float
        S (rad, m) and V (rad/s, m/s).
    n_samples : int
        OATSP period, samples.
    periods : int
        Analysed periods in all.
    settle_s : float
        Cyclic prefix of each window, s (the loops settle in well under 0.1 s).
    """

    start: float | None
    stroke: float
    speed: float
    n_samples: int = 1024
    periods: int = 16
    settle_s: float = 0.25


#: The plan of every axis, by index.
PLANS = (
    AxisPlan(start=-1.0, stroke=2.0, speed=0.5, periods=24),
    AxisPlan(start=None, stroke=0.25, speed=0.2, n_samples=512, periods=16),
    AxisPlan(start=0.05, stroke=0.3, speed=0.1, periods=16),
    AxisPlan(start=-3.0, stroke=6.0, speed=2.0, periods=16),
)


def protocol_for_axis(
    model: ScaraModel,
    axis: str,
    *,
    counts_per_motor_rev: int | None = 8192,
    gains: PDGains | None = None,
    fs_hz: float = 1000.0,
    periods: int | None = None,
) -> tuple[ReciprocatingProtocol, np.ndarray]:
    """The protocol of ``axis`` (:data:`PLANS`) and the start pose of its run.

    ``periods`` replaces the plan's number of test-signal periods (a shorter or longer run of
    the same strokes, speed and amplitude).

    Parameters
    ----------
    model : ScaraModel
        The simulated robot.
    axis : str
        ``"axis1"`` .. ``"axis4"``.
    counts_per_motor_rev : int or None
        Motor encoder counts per revolution; the speed is moved off the encoder grid. None for
        an ideal encoder.
    gains : PDGains, optional
        PD gains of the loop (default :func:`paper_pd_gains` at ``fs_hz``).
    fs_hz : float
        Sample rate, Hz.
    periods : int, optional
        Test-signal periods (default the plan's).

    Returns
    -------
    protocol : ReciprocatingProtocol
        The strokes, speed and test signal (amplitude in V) of the axis.
    q0 : numpy.ndarray
        Start pose, shape (4,), rad / m: the axis at the bottom of its stroke.

    Raises
    ------
    DataError
        Unknown axis, or the plan leaves the joint's range or needs more than 80 % of the
        voltage limit.
    """
    if axis not in AXIS_NAMES:
        raise DataError(f"axis={axis!r} must be one of {list(AXIS_NAMES)}")
    index = AXIS_NAMES.index(axis)
    plan = PLANS[index]
    q0 = default_start_pose(model, None)
    start = decoupled_elbow_rad(model) - 0.5 * plan.stroke if plan.start is None else plan.start
    q0[index] = start
    low, high = model.params.joint_range[index]
    if not (low <= start and start + plan.stroke <= high):
        raise DataError(
            f"{axis}: the stroke [{start:.4g}, {start + plan.stroke:.4g}] leaves the joint "
            f"range [{low:.4g}, {high:.4g}]"
        )
    step = None
    speed = plan.speed
    if counts_per_motor_rev is not None:
        step = float(encoder_quantization(model, counts_per_motor_rev)[index])
        speed = off_grid_speed(speed, step, fs_hz)
    gains = paper_pd_gains(1.0 / fs_hz) if gains is None else gains
    truth = model.axis_models(q0)[index]
    peak = pd_peak_velocity_gain(float(gains.kd[index]), k=truth.k, B=truth.B)
    amplitude = amplitude_for_speed(speed, peak)
    cruise = (truth.B * speed + truth.Fc + abs(float(model.gravity(q0)[index]))) / truth.k
    limit = float(model.params.voltage_limit_v[index])
    if cruise + amplitude > 0.8 * limit:
        raise DataError(
            f"{axis}: cruise {cruise:.3g} V + amplitude {amplitude:.3g} V exceeds 80 % of the "
            f"voltage limit {limit:g} V"
        )
    protocol = reciprocating(
        plan.stroke,
        speed,
        n_samples=plan.n_samples,
        fs_hz=fs_hz,
        amplitude=amplitude,
        periods=plan.periods if periods is None else periods,
        settle_s=plan.settle_s,
        position_unit="m" if index == 2 else "rad",
        encoder_step=step,
    )
    return protocol, q0


class _ProtocolLoop:
    """PD position loops on every axis; the excited one tracks q_start + q_ref plus the signal.

    ``start`` is the excited axis' start position, one per robot of a batch (or a scalar).
    """

    def __init__(
        self,
        protocol: ReciprocatingProtocol,
        index: int,
        start: float | np.ndarray,
        loop: PDController,
    ):
        self.index = index
        self.loop = loop
        self.fs_hz = protocol.fs_hz
        self.q_ref, self.dq_ref = protocol.reference()
        self.start = np.asarray(start, dtype=float)
        self.test = protocol.waveform()

    def reset(self, n_batch: int | None = None) -> None:
        self.loop.reset(n_batch)

    def __call__(self, t_s, q, dq, qd, dqd, ddqd) -> np.ndarray:
        k = min(round(t_s * self.fs_hz), self.test.size - 1)
        qd = np.array(np.broadcast_to(qd, np.shape(q)), dtype=float)
        dqd = np.array(np.broadcast_to(dqd, np.shape(q)), dtype=float)
        qd[..., self.index] = self.start + self.q_ref[k]
        dqd[..., self.index] = self.dq_ref[k]
        u = np.array(self.loop(t_s, q, dq, qd, dqd, ddqd), dtype=float)
        u[..., self.index] += self.test[k]
        return u


def run_protocol_experiment(
    model: ScaraModel,
    protocol: ReciprocatingProtocol,
    axis: str,
    *,
    q0: np.ndarray,
    gains: PDGains | None = None,
    position_noise: float | np.ndarray | None = None,
    velocity_noise: float | np.ndarray | None = None,
    counts_per_motor_rev: int | None = 8192,
    seed: int = 0,
    substeps: int = 4,
) -> AxisExperiment:
    """Run ``protocol`` on ``axis`` in closed loop, the other axes held, logged like a drive.

    Parameters
    ----------
    model : ScaraModel
        The "true" plant.
    protocol : ReciprocatingProtocol
        The protocol (V for the test signal; rad or m for the reference).
    axis : str
        "axis1" .. "axis4".
    q0 : array (4,)
        Start pose, rad / m: the excited axis starts at the bottom of its stroke (moved by a
        random part of one encoder count, drawn from ``seed``), the others are held there.
    gains : PDGains, optional
        PD gains of every axis' loop (default :func:`paper_pd_gains`).
    position_noise, velocity_noise, counts_per_motor_rev, seed, substeps
        As :func:`smcid.smc_design.workflows._experiments.run_axis_experiment`.

    Returns
    -------
    AxisExperiment
        Its ``u`` is the total drive input (loop output plus test signal); ``travel`` reports
        every joint against its range.
    """
    (experiment,) = run_protocol_batch(
        model, protocol, axis, q0=q0, seeds=(seed,), gains=gains,
        position_noise=position_noise, velocity_noise=velocity_noise,
        counts_per_motor_rev=counts_per_motor_rev, substeps=substeps,
    )  # fmt: skip
    return experiment


def run_protocol_batch(
    model: ScaraModel,
    protocol: ReciprocatingProtocol,
    axis: str,
    *,
    q0: np.ndarray,
    seeds: Sequence[int],
    gains: PDGains | None = None,
    position_noise: float | np.ndarray | None = None,
    velocity_noise: float | np.ndarray | None = None,
    counts_per_motor_rev: int | None = 8192,
    substeps: int = 4,
) -> tuple[AxisExperiment, ...]:
    """:func:`run_protocol_experiment` once per seed, simulated as one batch.

    Each seed draws its own start within an encoder count and its own measurement noise.

    Parameters
    ----------
    model : ScaraModel
        The "true" plant.
    protocol : ReciprocatingProtocol
        The protocol (:func:`protocol_for_axis`).
    axis : str
        ``"axis1"`` .. ``"axis4"``.
    q0 : array (4,)
        Start pose, rad / m (each seed moves the excited axis by a random part of one encoder
        count).
    seeds : sequence of int
        One run per seed (at least one).
    gains, position_noise, velocity_noise, counts_per_motor_rev, substeps
        As :func:`run_protocol_experiment`.

    Returns
    -------
    tuple of AxisExperiment
        One experiment per seed, in the order of ``seeds``.
    """
    if axis not in AXIS_NAMES:
        raise DataError(f"axis={axis!r} must be one of {list(AXIS_NAMES)}")
    seeds = tuple(int(seed) for seed in seeds)
    if not seeds:
        raise DataError("seeds is empty; give at least one")
    index = AXIS_NAMES.index(axis)
    q0 = np.array(q0, dtype=float)
    starts = np.tile(q0, (len(seeds), 1))
    step = None
    if counts_per_motor_rev is not None:
        step = encoder_quantization(model, counts_per_motor_rev)
        # A real axis starts anywhere within an encoder count; where it does decides the
        # quantization error's realization (one and the same for every seed otherwise).
        for row, seed in enumerate(seeds):
            starts[row, index] += step[index] * np.random.default_rng([seed, index]).uniform()
    gains = paper_pd_gains(1.0 / protocol.fs_hz) if gains is None else gains
    controller = _ProtocolLoop(protocol, index, starts[:, index], PDController.from_gains(gains))
    n, ts_s = protocol.total_samples, 1.0 / protocol.fs_hz
    batch = simulate_batch(
        [model] * len(seeds),
        controller,
        quintic_joint(q0, q0, n * ts_s, name="hold"),
        ts_s=ts_s,
        substeps=substeps,
        t_end_s=(n - 1) * ts_s,
        q0=starts,
        dq0=np.zeros(4),
        quantization=step,
    )
    hold = (
        f"{axis} tracks q0 + q_ref with smcid.smc_design.control._baselines.paper_pd_gains(), the "
        "test signal added to its drive input; the other axes are held at q0 by the same gains"
    )
    noise = {"position_noise": position_noise, "velocity_noise": velocity_noise}
    return tuple(
        experiment_from_run(
            model,
            protocol,
            axis,
            batch.run(row),
            q0=starts[row],
            encoder_step=step,
            seed=seed,
            hold=hold,
            **noise,
        )
        for row, seed in enumerate(seeds)
    )
