"""The reciprocating protocol on the virtual SCARA: inside the joint ranges, in closed loop.

Each axis strokes under its PD position loop with the test signal on its drive input, the
others held by theirs; the log is what a drive records (quantized encoder plus noise).
"""

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify._closed_loop import identify_closed_loop
from smcid.identify._logs import AxisLog
from smcid.sigcomp._protocol import COUNT_FRACTION, pd_peak_velocity_gain
from smcid.smc_design.control._baselines import paper_pd_gains
from smcid.smc_design.plant._params import AXIS_NAMES, load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import encoder_quantization
from smcid.smc_design.workflows._experiments import decoupled_elbow_rad
from smcid.smc_design.workflows._reciprocating import (
    PLANS,
    protocol_for_axis,
    run_protocol_batch,
    run_protocol_experiment,
)

SEEDS = 20


@pytest.fixture(scope="module")
def robot():
    return ScaraModel(load_scara_params())


def _fit(experiment, protocol):
    index = experiment.axis_index
    log = AxisLog(
        name=experiment.axis, u=experiment.u[index], y=experiment.q[index],
        output_kind="position", linear=index == 2, input_unit="V", fs_hz=protocol.fs_hz,
        t0_s=0.0, warnings=(), jitter=0.0,
    )  # fmt: skip
    return identify_closed_loop(log, protocol, k=experiment.excited_truth.k)


@pytest.mark.parametrize("axis", AXIS_NAMES)
def test_every_plan_strokes_inside_its_range_with_the_sized_amplitude(robot, axis):
    index = AXIS_NAMES.index(axis)
    protocol, q0 = protocol_for_axis(robot, axis)
    low, high = robot.params.joint_range[index]
    assert low < q0[index] and q0[index] + protocol.stroke < high
    if axis == "axis2":  # centred on the decoupled elbow angle
        assert q0[1] + 0.5 * protocol.stroke == pytest.approx(decoupled_elbow_rad(robot))
    step = encoder_quantization(robot, 8192)[index]
    counts = protocol.speed / (step * protocol.fs_hz)
    assert counts % 1.0 == pytest.approx(COUNT_FRACTION) or counts % 1.0 == pytest.approx(
        1.0 - COUNT_FRACTION
    )
    assert protocol.encoder_step == pytest.approx(step)
    assert abs(protocol.speed - PLANS[index].speed) <= 0.5 * step * protocol.fs_hz
    truth = robot.axis_models(q0)[index]
    peak = pd_peak_velocity_gain(float(paper_pd_gains().kd[index]), k=truth.k, B=truth.B)
    assert protocol.signal.amplitude == pytest.approx(0.5 * protocol.speed / peak)
    assert protocol.strokes >= 8


def test_a_plan_outside_the_range_is_refused(robot):
    narrow = robot.params.joint_range.copy()
    narrow[0] = [-0.5, 0.5]
    small = ScaraModel(robot.params.replace(joint_range=narrow))
    with pytest.raises(DataError, match=r"axis1: the stroke \[-1, 1\] leaves the joint range "
                       r"\[-0.5, 0.5\]"):  # fmt: skip
        protocol_for_axis(small, "axis1")


def test_a_plan_beyond_the_voltage_limit_is_refused(robot):
    weak = ScaraModel(robot.params.replace(voltage_limit_v=np.full(4, 1.0)))
    with pytest.raises(DataError, match=r"axis1: cruise .* V \+ amplitude .* V exceeds 80 % of "
                       r"the voltage limit 1 V"):  # fmt: skip
        protocol_for_axis(weak, "axis1")


def test_unknown_axes_are_named(robot):
    with pytest.raises(DataError, match=r"axis='axis5' must be one of"):
        protocol_for_axis(robot, "axis5")
    protocol, q0 = protocol_for_axis(robot, "axis3")
    with pytest.raises(DataError, match=r"axis='quill' must be one of"):
        run_protocol_experiment(robot, protocol, "quill", q0=q0)
    with pytest.raises(DataError, match=r"seeds is empty"):
        run_protocol_batch(robot, protocol, "axis3", q0=q0, seeds=())


def test_the_quill_run_tracks_its_stroke_and_logs_the_truth(robot):
    protocol, q0 = protocol_for_axis(robot, "axis3")
    experiment = run_protocol_experiment(robot, protocol, "axis3", q0=q0, seed=1)
    assert experiment.travel.inside
    quill = experiment.travel.axis("axis3")
    assert quill.low == pytest.approx(q0[2], abs=1e-3)
    assert quill.high == pytest.approx(q0[2] + protocol.stroke, abs=2e-3)
    held = [j for j in range(4) if j != 2]
    assert np.max(np.abs(experiment.q[held] - q0[held, None])) < 1e-4
    sidecar = experiment.to_dict()
    assert sidecar["joint_travel"]["inside"] is True
    assert sidecar["signal"]["protocol"] == "reciprocating"
    assert "axis3 tracks q0 + q_ref" in sidecar["hold"]
    fit = _fit(experiment, protocol)
    truth = experiment.excited_truth
    assert fit.J == pytest.approx(truth.J, rel=0.005)
    assert fit.B == pytest.approx(truth.B, rel=0.005)
    assert fit.offset == pytest.approx(experiment.offset[2], abs=0.05)  # gravity, -24.5 N


@pytest.fixture(scope="module")
def seeded(robot):
    out = {}
    for axis in AXIS_NAMES:
        protocol, q0 = protocol_for_axis(robot, axis)
        runs = run_protocol_batch(robot, protocol, axis, q0=q0, seeds=range(SEEDS))
        out[axis] = [(run, _fit(run, protocol)) for run in runs]
    return out


@pytest.mark.slow
@pytest.mark.parametrize("axis", AXIS_NAMES)
def test_every_seed_stays_inside_every_joint_range(seeded, axis):
    assert all(run.travel.inside for run, _ in seeded[axis])


@pytest.mark.slow
@pytest.mark.parametrize("axis", AXIS_NAMES)
def test_j_and_b_within_half_a_percent_on_every_axis_and_seed(seeded, axis):
    for run, fit in seeded[axis]:
        truth = run.excited_truth
        assert fit.J == pytest.approx(truth.J, rel=0.005)
        assert fit.B == pytest.approx(truth.B, rel=0.005)
        assert fit.Fc == pytest.approx(truth.Fc, rel=0.03)
        assert fit.offset == pytest.approx(run.offset[run.axis_index], abs=0.01)


# The tool's inertia I4 couples axis 4 to the held arm axes (H14 = H24 = -I4): above their
# loops' bandwidth the arm follows and the wrist sees 0.4-0.5 % less inertia than its Eq. 6
# value, which the fit averages into a J about 0.1 % (2 sigma) high. That is a property of the
# robot, not noise, so axis 4's J interval is not expected to cover its Eq. 6 value.
COVERED = [
    (axis, key) for axis in AXIS_NAMES for key in ("J", "B") if (axis, key) != ("axis4", "J")
]


@pytest.mark.slow
@pytest.mark.parametrize(("axis", "key"), COVERED)
def test_95_percent_intervals_contain_the_truth_in_90_percent_of_seeds(seeded, axis, key):
    inside = [
        abs(getattr(fit, key) - getattr(run.excited_truth, key))
        <= 1.96 * getattr(fit, f"{key}_stderr")
        for run, fit in seeded[axis]
    ]
    assert np.mean(inside) >= 0.9


@pytest.mark.slow
def test_the_wrist_coupling_is_what_moves_its_inertia(seeded, robot):
    errors = [fit.J / run.excited_truth.J - 1.0 for run, fit in seeded["axis4"]]
    q0 = seeded["axis4"][0][0].q0
    mass = robot.mass_matrix(q0)
    inertia = mass + np.diag(robot.params.gear_ratio**2 * robot.params.motor_inertia_kgm2)
    arm, tool = inertia[np.ix_([0, 1], [0, 1])], inertia[np.ix_([0, 1], [3])]
    free = inertia[3, 3] - float((tool.T @ np.linalg.solve(arm, tool))[0, 0])
    lowest = free / inertia[3, 3] - 1.0  # the arm free to follow: about -0.5 %
    assert -0.006 < lowest < -0.003
    assert abs(np.mean(errors)) < abs(lowest)
