"""A slide with its real encoder in the loop (tests/smc_design/slide.py): the quiet law's
targets are met with the 1e-5 m encoder read through the designed velocity observer, not with
the differenced reading, and the exported C law agrees with the validation's law on that plant.
"""

import dataclasses
import math
import shutil

import pytest

from smcid.identify._model import model_from_dict
from smcid.smc_design.control._axis_baselines import model_values
from smcid.smc_design.control._export_c import compile_controller, generate_c
from smcid.smc_design.design._plant_design import design_for_plant
from smcid.smc_design.evaluation._axis_validation import (
    LOAD_SHARES,
    _load_inertia,
    _Plan,
    validate_plant,
)
from smcid.smc_design.evaluation._checks import tv_ratio
from smcid.smc_design.plant._axes_loop import simulate_axes
from smcid.smc_design.plant._description import plant_from_dict
from tests.smc_design.slide import MODEL, slide_design, slide_plant


@pytest.fixture(scope="module")
def encoder_design():
    return slide_design()


def _targets(report):
    return {c.description: c for c in report.checks()}


def test_with_the_encoder_in_the_loop_every_target_is_met(encoder_design):
    _, plant, design = encoder_design
    (axis,) = design.axes
    assert axis.load_estimate.resolution == 1e-5 and axis.position_unit == "m"
    assert axis.velocity_observer is not None
    report = validate_plant(design, plant, controllers=["smc", "smc-plain"])
    checks = _targets(report)
    assert all(c.passed for c in checks.values()), checks
    changes = next(c for d, c in checks.items() if "sign changes" in d)
    ratio = next(c for d, c in checks.items() if "smc / smc-plain" in d)
    assert changes.measured <= 50 and ratio.measured <= 0.2
    # loads 0, 50 and 100 % of the range under every disturbance, the encoder in the loop
    assert {r.load_share for r in report.runs} == set(LOAD_SHARES)
    _assert_every_load_meets_the_targets(report)


def _assert_every_load_meets_the_targets(report):
    """Per load share: the quiet-law targets under the steady load, and no sliding-mode run
    (every disturbance) with a discrete existence violation outside the claimed band."""
    runs = {(r.controller, r.disturbance, r.load_share): r.metrics for r in report.runs}
    for share in LOAD_SHARES:
        smc, plain = runs["smc", "steady-load", share], runs["smc-plain", "steady-load", share]
        assert max(smc.sign_changes_per_s) <= 50, (share, smc.sign_changes_per_s)
        assert tv_ratio(smc.tv_rate, plain.tv_rate) <= 0.2, share
    for (controller, disturbance, share), m in runs.items():
        assert max(m.existence_violation_fraction) == 0.0, (controller, disturbance, share)


def test_the_differenced_reading_hunts_where_the_observer_is_quiet(encoder_design):
    """The same gains with the law's velocity by differencing (no observer): at rest the
    count pulses of a creeping axis go through the layer's slope."""
    _, plant, design = encoder_design
    axis = dataclasses.replace(design.axes[0], velocity_observer=None)
    differenced = dataclasses.replace(design, axes=(axis,))
    report = validate_plant(differenced, plant, controllers=["smc", "smc-plain"])
    changes = next(c for d, c in _targets(report).items() if "sign changes" in d)
    assert not changes.passed and changes.measured > 100


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler on PATH")
def test_the_exported_c_law_on_the_true_plant_agrees_with_validate(encoder_design, tmp_path):
    _, plant, design = encoder_design
    plan = _Plan.of(design, plant, ["smc"], None, 0.5, "plant.json", True)
    axis = design.axes[0]
    plants = [[plan.true_axis(0, _load_inertia(axis, plant.axes[0], s), model_values(axis)[1])]
              for s in LOAD_SHARES]  # fmt: skip
    disturbance = plan.disturbances([0] * 3, LOAD_SHARES)["steady-load"]
    python = plan.simulate("smc", plants, disturbance)
    export = generate_c(design, variant="smc")
    assert "#define SMCID_OBSERVER 1" in export.header
    assert "velocity observer at" in export.header
    compiled = compile_controller(export, tmp_path)
    c_run = simulate_axes(
        plants, compiled, plan.move, names=design.names, disturbance=disturbance,
        ts_s=plan.ts_s, t_end_s=plan.t_end_s, u_limit=[5.0],
        measurements=[plant.axes[0].measurement], actuators=[plant.axes[0].actuator],
    )  # fmt: skip
    for b in range(len(LOAD_SHARES)):
        ours = plan.metrics(python.run(b), "smc")
        theirs = plan.metrics(c_run.run(b), "smc")
        for key in ("sign_changes_per_s", "tv_rate", "max_error"):
            a, c = getattr(ours, key)[0], getattr(theirs, key)[0]
            assert c == pytest.approx(a, rel=0.10, abs=1e-9), (key, LOAD_SHARES[b])
    assert (python.u == c_run.u).all()  # a double build is the Python law bit for bit


ARM_MODEL = {"schema": "smcid.model/1", "axes": [{
    "name": "arm", "method": "idim", "k": 0.5, "J": 0.02, "J_stderr": 1e-4, "B": 0.05,
    "B_stderr": 2.5e-4, "Fc": 0.1, "Fc_stderr": 0.001, "offset": 0.0, "offset_stderr": 0.001,
    "delay_s": 0.0, "fit_percent": 98.0, "fs_hz": 1000.0, "n_samples": 30000,
    "units": {"J": "kg*m^2", "B": "N*m*s/rad", "Fc": "N*m", "offset": "N*m"}, "warnings": [],
    "input_timing": "held", "input_unit": "A"}]}  # fmt: skip
ARM = {"name": "arm", "linear": False, "F_min": -0.3, "F_max": 0.3, "qd_max": 3.0,
       "qdd_max": 30.0, "u_max": 4.0, "range": [-2.0, 2.0], "force_unit": "N*m",
       "J_range": [0.02, 0.035],
       "measurement": {"counts_per_unit": 65536 / (2 * math.pi)}}  # fmt: skip


def _arm():
    model = model_from_dict(ARM_MODEL)
    plant = plant_from_dict({"schema": "smcid.plant/1", "axes": [ARM]})
    return model, plant, design_for_plant(model, plant, slopes=20.0, s_gain="auto").design


@pytest.mark.parametrize("case", ["slide, 2e-5 m", "slide, 5e-6 m", "rotary arm, 65536 counts"])
def test_other_encoders_and_a_rotary_axis_meet_the_targets(case):
    """The design rule is not the slide's: two other encoder steps and a rotary arm (J
    0.02-0.035 kg m^2, B/J 2.5 1/s, Coulomb 0.1 N m) with their encoders in the loop."""
    if case.startswith("slide"):
        _, plant, design = slide_design(step=float(case.split(", ")[1].split()[0]))
    else:
        _, plant, design = _arm()
    report = validate_plant(design, plant, controllers=["smc", "smc-plain"])
    checks = _targets(report)
    assert all(c.passed for c in checks.values()), {d: c.measured for d, c in checks.items()}
    _assert_every_load_meets_the_targets(report)


@pytest.mark.parametrize("case", ["slide, 1e-5 m", "rotary arm, 65536 counts"])
def test_the_default_slope_meets_the_targets_with_the_encoder(case):
    """The default design rule sizes the slope from the encoder (docs/quiet_law.md): the
    observer's bandwidth over 8 with the term in s it needs; half of B_min/J_max (1.39 1/s on
    the slide, 0.70 1/s on the arm) crept count by count at 58 and 56 sign changes/s."""
    if case.startswith("slide"):
        model = model_from_dict(MODEL)
        plant = slide_plant(measurement={"encoder_step": 1e-5})
    else:
        model = model_from_dict(ARM_MODEL)
        plant = plant_from_dict({"schema": "smcid.plant/1", "axes": [ARM]})
    design = design_for_plant(model, plant).design
    (axis,) = design.axes
    assert axis.c > 10.0 and axis.s_gain > 0.0 and axis.velocity_observer is not None
    report = validate_plant(design, plant, controllers=["smc", "smc-plain"])
    checks = _targets(report)
    assert all(c.passed for c in checks.values()), {d: c.measured for d, c in checks.items()}
    _assert_every_load_meets_the_targets(report)
