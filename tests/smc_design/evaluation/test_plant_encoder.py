"""A slide with its real encoder in the loop: what passed with an ideal measurement is checked
with the encoder, and the exported C law agrees with the validation's law on that plant.

The slide: J 3.2 kg (6.4 kg at full load), B 18 N·s/m, Coulomb friction 4 N, a 10 A drive of
10 N/A, a 1e-5 m encoder read by differencing at 1 kHz.
"""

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
from smcid.smc_design.plant._axes_loop import simulate_axes
from smcid.smc_design.plant._description import plant_from_dict

MODEL = {"schema": "smcid.model/1", "axes": [{
    "name": "slide", "method": "idim", "k": 10.0, "J": 3.2, "J_stderr": 0.005, "B": 18.0,
    "B_stderr": 0.05, "Fc": 4.0, "Fc_stderr": 0.02, "offset": 0.0, "offset_stderr": 0.01,
    "delay_s": 0.0, "fit_percent": 98.0, "fs_hz": 1000.0, "n_samples": 30000,
    "units": {"J": "kg", "B": "N*s/m", "Fc": "N", "offset": "N"}, "warnings": [],
    "input_timing": "held", "input_unit": "A"}]}  # fmt: skip
AXIS = {"name": "slide", "linear": True, "F_min": -10.0, "F_max": 10.0, "qd_max": 0.3,
        "qdd_max": 2.0, "u_max": 5.0, "range": [0.0, 0.5], "force_unit": "N",
        "J_range": [3.2, 6.4]}  # fmt: skip


def _plant(**extra):
    return plant_from_dict({"schema": "smcid.plant/1", "axes": [{**AXIS, **extra}]})


@pytest.fixture(scope="module")
def encoder_design():
    model = model_from_dict(MODEL)
    plant = _plant(measurement={"encoder_step": 1e-5})
    return model, plant, design_for_plant(model, plant).design


def test_the_encoder_is_in_the_design_and_in_the_validation(encoder_design):
    _, plant, design = encoder_design
    (axis,) = design.axes
    assert axis.load_estimate.resolution == 1e-5 and axis.position_unit == "m"
    ideal = validate_plant(design, plant, controllers=["smc", "smc-plain"], instruments=False)
    real = validate_plant(design, plant, controllers=["smc", "smc-plain"])
    quiet = [c for c in ideal.checks() if c.description.startswith("steady load")]
    assert [c.passed for c in quiet] == [True, True]  # ideal reading: 16 sign changes/s
    # with the 1e-5 m encoder the same gains hunt at rest: not signed off
    loud = {c.description: c for c in real.checks() if c.description.startswith("steady load")}
    changes = next(c for d, c in loud.items() if "sign changes" in d)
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
    compiled = compile_controller(generate_c(design, variant="smc"), tmp_path)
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
