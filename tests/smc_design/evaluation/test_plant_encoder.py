"""A slide with its real encoder in the loop (tests/smc_design/slide.py): the quiet law's
targets are met with the 1e-5 m encoder read through the designed velocity observer, not with
the differenced reading, and the exported C law agrees with the validation's law on that plant.
"""

import dataclasses
import shutil

import pytest

from smcid.smc_design.control._axis_baselines import model_values
from smcid.smc_design.control._export_c import compile_controller, generate_c
from smcid.smc_design.evaluation._axis_validation import (
    LOAD_SHARES,
    _load_inertia,
    _Plan,
    validate_plant,
)
from smcid.smc_design.plant._axes_loop import simulate_axes
from tests.smc_design.slide import slide_design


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
