"""A flexible axis' design stays clear of its resonance (smc_design/design/_resonance.py,
docs/quiet_law.md "A flexible axis"): the loop's bandwidth by hand, the reduced layer, the far
resonance that changes nothing, the refusal naming the largest feasible slope, gains.json."""

import copy
import dataclasses
import json
import math
import re

import numpy as np
import pytest
from click.testing import CliRunner

from smcid._common.errors import DataError, DesignInfeasibleError
from smcid.cli import main
from smcid.identify._model import model_from_dict
from smcid.identify._twomass import TwoMassFit, TwoMassParameters
from smcid.smc_design.design._gains_json import gains_from_dict
from smcid.smc_design.design._options import DesignOptions
from smcid.smc_design.design._plant_design import design_for_plant
from smcid.smc_design.design._resonance import (
    gain_limit,
    loop_bandwidth,
    loop_crossover,
    with_resonance,
)
from smcid.smc_design.design._scara_design import design_for_scara
from tests.smc_design.slide import MODEL, slide_plant


def _open_loop(k, gain, c, J, B, omega):
    """|L(jω)| of k·G·(s + c)/(s·(J·s + B)), by complex arithmetic."""
    s = 1j * omega
    return abs(k * gain * (s + c) / (s * (J * s + B)))


def test_the_crossover_by_hand():
    # B = 0: ω⁴ − (kG)²ω² − (kG·c)² = 0 with kG = 3, c = 4: ω² = (9 + sqrt(81 + 576))/2
    assert loop_crossover(2.0, 1.5, 4.0, 1.0, 0.0) == pytest.approx(
        math.sqrt((9.0 + math.sqrt(657.0)) / 2.0), rel=1e-12
    )
    # c = 0, B = 0: the integrator k·G/(J·s) crosses at k·G/J
    assert loop_crossover(10.0, 32.0, 0.0, 3.2, 0.0) == pytest.approx(100.0, rel=1e-12)
    rng = np.random.default_rng(7)
    for k, gain, c, J, B in rng.uniform(0.1, 50.0, size=(20, 5)):
        w = loop_crossover(k, gain, c, J, B)
        assert _open_loop(k, gain, c, J, B, w) == pytest.approx(1.0, rel=1e-9)
        assert _open_loop(k, gain, c, J, B, 0.99 * w) > 1.0 > _open_loop(k, gain, c, J, B, 1.01 * w)
        limit = gain_limit(k, c, J, B, w)
        assert limit == pytest.approx(gain, rel=1e-9)  # the inverse of the crossover


def _flexible(f_ar_hz, f_r_hz, zeta=0.05):
    data = copy.deepcopy(MODEL)
    data["axes"][0]["flexible"] = {"model": "two-mass", "J": 3.2, "B": 18.0, "f_ar_hz": f_ar_hz,
                                   "zeta_ar": zeta, "f_r_hz": f_r_hz, "zeta_r": zeta}  # fmt: skip
    return model_from_dict(data)


def _budget(axis):
    """The layer's budget rho·G0 by hand: G0 = a/g at the lightest J, smallest over B's ends."""
    j_min = axis.J_design_range[0]
    held = [(math.exp(-b * axis.ts_s / j_min), axis.k / b * (1 - math.exp(-b * axis.ts_s / j_min)))
            for b in axis.B_range]  # fmt: skip
    return axis.boundary_layer.rho * min(a / g for a, g in held)


def _bandwidth_by_hand(axis):
    j_min, b_min = axis.J_design_range[0], axis.B_range[0]
    return max(axis.c, loop_crossover(axis.k, _budget(axis), axis.c, j_min, b_min))


def _lowest_by_hand(f_ar_hz, f_r_hz, j_max, J=3.2):
    """f_ar with the inertia above the model's J on the load side: J_load = J·(1 − (f_ar/f_r)²),
    K = J_load·ω_ar², f = sqrt(K/(J_load + j_max − J))/(2π)."""
    j_load = J * (1 - (f_ar_hz / f_r_hz) ** 2)
    stiffness = j_load * (2 * math.pi * f_ar_hz) ** 2
    return math.sqrt(stiffness / (j_load + j_max - J)) / (2 * math.pi)


@pytest.mark.parametrize("options", [{}, {"slopes": 10.0, "s_gain": "auto"}])
def test_a_near_resonance_reduces_the_layer_below_half_of_it(options):
    """f_ar 30 Hz at J 3.2 kg, 19.6 Hz at the plant's 6.4 kg (the payload on the load side):
    the rigid design's loop crosses at 127 Hz, the flexible design's at 9.8 Hz."""
    plant = slide_plant()
    rigid = design_for_plant(model_from_dict(MODEL), plant, **options).design.axes[0]
    result = design_for_plant(_flexible(30.0, 60.0), plant, **options)
    (axis,) = result.design.axes
    assert _bandwidth_by_hand(rigid) / (2 * math.pi) > 100.0 and rigid.resonance is None
    assert _bandwidth_by_hand(axis) == pytest.approx(loop_bandwidth(axis), rel=1e-12)
    j_max = axis.J_design_range[1]
    lowest = _lowest_by_hand(30.0, 60.0, j_max)
    assert 19.0 < lowest < 20.0 and j_max == pytest.approx(6.4 + 3 * 0.005)
    omega = 2 * math.pi * 0.5 * lowest
    j_min, b_min = axis.J_design_range[0], axis.B_range[0]
    assert _open_loop(axis.k, _budget(axis), axis.c, j_min, b_min, omega) <= 1.0
    assert axis.c <= omega and axis.c == rigid.c and axis.s_gain == rigid.s_gain
    assert axis.boundary_layer.rho < rigid.boundary_layer.rho / 10
    assert axis.boundary_layer.phi > 10 * rigid.boundary_layer.phi  # the price: a wider layer
    res = axis.resonance
    assert (res.f_ar_hz, res.f_r_hz, res.share) == (30.0, 60.0, 0.5)
    assert res.f_ar_min_hz == pytest.approx(lowest, rel=1e-12)
    assert res.loop_bandwidth_hz == pytest.approx(0.5 * lowest, rel=1e-6) and res.margin >= 0.0
    (warning,) = [w for w in result.warnings if "anti-resonance" in w]
    assert warning.startswith(
        f"axis 'slide': the loop is kept below 0.5 of the anti-resonance f_ar={lowest:.4g} Hz "
        f"at J={j_max:.4g}: the boundary layer's share of the dead-beat gain is "
        f"{axis.boundary_layer.rho:.3g} instead of 0.8"
    )
    # gains.json records it (an additive key) and reads it back
    entry = result.design.to_dict()["axes"][0]["resonance"]
    assert entry["f_ar_hz"] == 30.0 and entry["margin"] == pytest.approx(res.margin)
    assert gains_from_dict(result.design.to_dict()).axes[0].resonance == res


def test_a_far_resonance_changes_nothing():
    """f_ar 400 Hz on a plant of one load (J 3.2 kg): 397 Hz at the box's 3.215 kg, above twice
    the rigid loop's 127 Hz: the same gains, a positive margin. With the plant's 6.4 kg the same
    model's anti-resonance falls to 193 Hz, and the layer is reduced."""
    plant = slide_plant(J_range=[3.2, 3.2])
    rigid = design_for_plant(model_from_dict(MODEL), plant).design
    result = design_for_plant(_flexible(400.0, 480.0), plant)
    flexible = result.design.to_dict()
    margin = flexible["axes"][0].pop("resonance")
    assert flexible == rigid.to_dict() and result.warnings == ()
    bandwidth_hz = loop_bandwidth(rigid.axes[0]) / (2 * math.pi)
    lowest = _lowest_by_hand(400.0, 480.0, 3.2 + 3 * 0.005)
    assert margin["f_ar_min_hz"] == pytest.approx(lowest, rel=1e-9)
    assert margin["margin"] == pytest.approx(1 - bandwidth_hz / (0.5 * lowest))
    assert 0.3 < margin["margin"] < 0.4
    loaded = design_for_plant(_flexible(400.0, 480.0), slide_plant()).design.axes[0]
    assert loaded.boundary_layer.rho < 0.8 and loaded.resonance.f_ar_min_hz < 200.0


def test_a_slope_the_resonance_does_not_allow_is_refused_naming_the_largest():
    """f_ar 3 Hz (1.96 Hz at 6.4 kg): c = 20 1/s needs a term in s the loop's budget below
    0.98 Hz cannot hold."""
    model, plant = _flexible(3.0, 6.0), slide_plant()
    with pytest.raises(DesignInfeasibleError) as info:
        design_for_plant(model, plant, slopes=20.0, s_gain="auto")
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith("axis 'slide': c=20 1/s puts the loop above 0.5 of the anti-resonance ")
    lowest = _lowest_by_hand(3.0, 6.0, 6.415)
    assert (
        f"f_ar={lowest:.4g} Hz at J=6.415 (model: f_ar=3 Hz at J=3.2, f_r=6 Hz; loop bandwidth "
        f"limit {0.5 * lowest:.4g} Hz)" in text
    )
    c_max = float(re.search(r"the largest feasible slope is c=([0-9.]+) 1/s", text).group(1))
    assert f"(give --slope {c_max:.4g} or less)" in text
    assert 1.0 < c_max < 2 * math.pi * 0.5 * lowest
    axis = design_for_plant(model, plant, slopes=c_max, s_gain="auto").design.axes[0]
    assert axis.resonance.margin >= -1e-6 and axis.s_gain > 0  # the slope named is feasible
    assert _bandwidth_by_hand(axis) <= 2 * math.pi * 0.5 * lowest * (1 + 1e-6)
    with pytest.raises(DesignInfeasibleError, match="the largest feasible slope"):
        design_for_plant(model, plant, slopes=1.05 * c_max, s_gain="auto")


def test_a_gains_file_with_a_margin_that_disagrees_is_refused():
    data = design_for_plant(_flexible(30.0, 60.0), slide_plant()).design.to_dict()
    data["axes"][0]["resonance"]["margin"] = 0.5
    with pytest.raises(DataError, match=r"resonance: margin=0.5 must be = 1 - loop_bandwidth_hz"):
        gains_from_dict(data)
    del data["axes"][0]["resonance"]["margin"]
    data["axes"][0]["resonance"]["f_ar"] = 30.0
    with pytest.raises(DataError, match="f_ar"):
        gains_from_dict(data)


def _fit(axis, f_ar_hz, f_r_hz):
    parameters = TwoMassParameters(J=axis.J, B=axis.B, f_ar_hz=f_ar_hz, zeta_ar=0.05,
                                   f_r_hz=f_r_hz, zeta_r=0.05, k=axis.k)  # fmt: skip
    return TwoMassFit(parameters, stderr={}, delay_s=0.0, chi2_reduced=None, n_bins=0)


def test_the_built_in_robot_with_a_flexible_joint(scara):
    """axis2 given a 20 Hz anti-resonance (a harmonic drive): its layer is reduced, its paper
    slope kept; the other axes are the rigid design's; a steep given slope is refused."""
    model, _, rigid = scara
    axis2 = model.axis("axis2")
    flexible = dataclasses.replace(
        model,
        axes=tuple(dataclasses.replace(a, flexible=_fit(a, 20.0, 35.0)) if a is axis2 else a
                   for a in model.axes),
    )  # fmt: skip
    design = design_for_scara(flexible).design
    for name in ("axis1", "axis3", "axis4"):
        assert design.axis(name).to_dict() == rigid.axis(name).to_dict()
    got, was = design.axis("axis2"), rigid.axis("axis2")
    assert got.c == was.c == 15.0 and got.boundary_layer.rho < was.boundary_layer.rho
    limit = 2 * math.pi * 0.5 * got.resonance.f_ar_min_hz
    assert loop_bandwidth(was) > limit >= loop_bandwidth(got) * (1 - 1e-6)
    assert got.resonance.f_ar_hz == 20.0 and got.resonance.margin >= -1e-6
    assert got.resonance.f_ar_min_hz <= 20.0
    with pytest.raises(DesignInfeasibleError, match=r"axis 'axis2': c=100 1/s puts the loop"):
        design_for_scara(flexible, slopes=[15.0, 100.0, 12.0, 20.0], s_gain="auto")


def test_a_loop_left_above_the_resonance_is_an_error_not_a_result():
    """with_resonance checks the design it records: a rigid design's 127 Hz loop on an axis
    whose model has a 30 Hz anti-resonance is refused."""
    rigid = design_for_plant(model_from_dict(MODEL), slide_plant())
    fit = _fit(model_from_dict(MODEL).axes[0], 30.0, 60.0)
    options = [DesignOptions()]
    with pytest.raises(DesignInfeasibleError) as info:
        with_resonance(rigid.design, [fit], options)
    text = str(info.value)
    assert text.startswith("axis 'slide': the designed loop's bandwidth 127")
    assert "above 0.5 of the anti-resonance f_ar=19.61 Hz at J=6.415 (resonance f_r=60 Hz)" in text


def test_design_on_the_command_line(tmp_path, assert_clean_failure):
    """`smcid design --plant` with a flexible model.json: gains.json carries the margin; a
    slope the resonance does not allow is one error line naming it and the largest slope."""
    data = copy.deepcopy(MODEL)
    data["axes"][0]["flexible"] = {"model": "two-mass", "J": 3.2, "B": 18.0, "f_ar_hz": 3.0,
                                   "zeta_ar": 0.05, "f_r_hz": 6.0, "zeta_r": 0.05}  # fmt: skip
    model, plant = tmp_path / "model.json", tmp_path / "plant.json"
    model.write_text(json.dumps(data))
    plant.write_text(json.dumps(slide_plant().to_dict()))
    run = CliRunner().invoke(main, ["design", str(model), "--plant", str(plant)])
    assert run.exit_code == 0, run.output
    (axis,) = json.loads(run.stdout)["axes"]
    assert axis["resonance"]["f_ar_hz"] == 3.0 and axis["resonance"]["margin"] >= -1e-6
    assert "the loop is kept below 0.5 of the anti-resonance f_ar=1.961 Hz" in run.stderr
    args = ["design", str(model), "--plant", str(plant), "--slope", "20", "--s-gain", "auto"]
    assert_clean_failure(
        CliRunner().invoke(main, args),
        "axis 'slide': c=20 1/s puts the loop above 0.5 of the anti-resonance f_ar=1.961 Hz",
        "the largest feasible slope is c=4.058 1/s",
    )
