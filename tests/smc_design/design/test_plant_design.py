"""The design for a described plant: hand-computed gains, axis matching, the SCARA paths meet."""

import dataclasses
import re

import numpy as np
import pytest

from smcid._common.errors import DataError, DesignInfeasibleError
from smcid.identify._model import IdentifiedModel
from smcid.smc_design.design._plant_design import (
    DEFAULT_SLOPE_SHARE,
    OBSERVER_SLOPE_RATIO,
    design_for_plant,
    encoder_slope,
    plant_envelope,
)
from smcid.smc_design.design._sampled import deadbeat_gain
from smcid.smc_design.design._scara_design import PAPER_SLOPES, scara_plant_description
from smcid.smc_design.plant._description import PlantAxis, PlantDescription
from smcid.smc_design.plant._instruments import Measurement


def _plant(*axes):
    return PlantDescription(tuple(axes))


def _x(name="x", **changes):
    values = {"linear": False, "F_min": -1.0, "F_max": 3.0, "qd_max": 1.0, "qdd_max": 1.0}
    return PlantAxis(name, **(values | changes))


def test_one_axis_gains_match_hand_computed_values(axis_model):
    model = IdentifiedModel((axis_model("x", 2.0, 10.0),))
    result = design_for_plant(model, _plant(_x()), slopes=2.0)
    gains = result.design.axis("x")
    # the bounds of the built-in path's hand-computed axis: alpha -12, beta 10, gamma 2
    assert (gains.alpha.pos, gains.alpha.neg) == pytest.approx((-13.2, -10.8))
    assert (gains.beta.pos, gains.beta.neg) == pytest.approx((9.0, 11.0))
    assert (gains.gamma.pos, gains.gamma.neg) == pytest.approx((1.8, 2.2))
    assert (gains.M1S.pos, gains.M1S.neg) == pytest.approx((-1.3, 3.3))
    assert (gains.M1L.pos, gains.M1L.neg) == pytest.approx((-1.9, 3.9))
    # nothing known about where the axis rests: the zones hold the whole range
    assert (gains.F_rest_min, gains.F_rest_max) == (-1.0, 3.0)
    assert gains.continuous_dead_zone.center == pytest.approx(1.0)
    assert result.plant.names == ("x",) and result.warnings == ()


def test_rates_become_every_corner_of_the_velocity_and_acceleration():
    env = plant_envelope(_x(qd_max=0.5, qdd_max=4.0))
    corners = set(zip(env.dqd.tolist(), env.ddqd.tolist(), strict=True))
    assert corners == {(v, a) for v in (-0.5, 0.0, 0.5) for a in (-4.0, 0.0, 4.0)}
    assert (env.F_min, env.F_max, env.dF_de_max, env.J_true_range) == (-1.0, 3.0, 0.0, None)


def test_the_drive_limit_is_checked_at_the_worst_corner(axis_model):
    model = IdentifiedModel((axis_model("x", 2.0, 10.0),))
    design = design_for_plant(model, _plant(_x(u_max=100.0)), slopes=2.0).design
    g = design.axis("x")
    # Eq. 13 at e = 0: M1L + beta*dq_d + gamma*ddq_d at the corner that adds up
    needed = abs(g.M1L.neg) + max(abs(g.beta.neg), abs(g.beta.pos)) + abs(g.gamma.neg)
    with pytest.raises(DesignInfeasibleError) as info:
        design_for_plant(model, _plant(_x(u_max=0.99 * needed)), slopes=2.0)
    assert f"needs |u|={needed:.4g} V" in str(info.value)
    design_for_plant(model, _plant(_x(u_max=1.01 * needed)), slopes=2.0)


def test_rest_part_inertia_range_and_position_slope_reach_the_design(axis_model):
    model = IdentifiedModel((axis_model("x", 2.0, 10.0),))
    plant = _plant(_x(F_rest=(0.5, 1.5), J_range=(1.5, 3.0), dF_dq_max=4.0))
    g = design_for_plant(model, plant, slopes=2.0).design.axis("x")
    assert (g.F_rest_min, g.F_rest_max) == (0.5, 1.5)
    assert g.continuous_dead_zone.center == pytest.approx(1.0)
    assert g.J_design_range == (1.5, 3.0)  # the hull of J = 2 (exact) and the load range
    assert g.gamma.neg == pytest.approx(1.1 * 3.0) and g.gamma.pos == pytest.approx(0.9 * 1.5)
    assert (g.M2.pos, g.M2.neg) == pytest.approx((-4.4, 4.4))


@pytest.mark.parametrize(
    ("J_range", "warned"), [((3.5, 5.0), True), ((0.5, 1.6), True), ((2.2, 3.0), False)]
)
def test_an_identified_inertia_outside_the_load_range_is_a_warning(axis_model, J_range, warned):
    # J = 2 ± 3 x 0.1: [1.7, 2.3] overlaps (2.2, 3.0) but neither (3.5, 5.0) nor (0.5, 1.6).
    model = IdentifiedModel((axis_model("x", 2.0, 10.0, J_stderr=0.1),))
    result = design_for_plant(model, _plant(_x(J_range=J_range)), slopes=1.0, source="p.json")
    lo, hi = J_range
    expected = (
        f"axis 'x': the identified J=2 (± 3 standard errors: ± 0.3) lies outside p.json's "
        f"J_range [{lo:g}, {hi:g}]; the design covers both"
    )
    assert any(w.startswith(expected) for w in result.warnings) == warned
    assert len(result.warnings) == warned


def test_default_slope_is_half_the_bound_over_the_box(axis_model):
    model = IdentifiedModel((axis_model("x", 2.0, 10.0, J_stderr=0.1, B_stderr=0.5),))
    g = design_for_plant(model, _plant(_x(J_range=(1.0, 2.5)))).design.axis("x")
    assert g.c == pytest.approx(DEFAULT_SLOPE_SHARE * (10.0 - 1.5) / (2.5 + 0.3))
    assert g.c < g.B_range[0] / g.J_design_range[1]


def test_axes_are_matched_by_name_in_the_plant_order(axis_model):
    model = IdentifiedModel(tuple(axis_model(n, 2.0, 10.0) for n in ("a", "b", "c")))
    plant = _plant(_x("c"), _x("b"), _x("w"))
    result = design_for_plant(model, plant, slopes=2.0, source="p.json")
    assert result.design.names == ("c", "b")  # the hierarchy follows the plant
    assert result.warnings == ("model axis 'a' is not designed: p.json does not describe it",)
    chosen = design_for_plant(model, plant, axes=["b"], slopes=2.0, source="p.json")
    assert chosen.design.names == ("b",)
    with pytest.raises(DataError, match=r"^p.json: axis 'a' is missing \(plant axes: c, b, w\)$"):
        design_for_plant(model, plant, axes=["a"], source="p.json")
    with pytest.raises(DataError, match=r"^the model has no axis 'w' \(model axes: a, b, c\)$"):
        design_for_plant(model, plant, axes=["w"], source="p.json")
    with pytest.raises(DataError, match=r"axes=b,b must list one or more axes, each once"):
        design_for_plant(model, plant, axes=["b", "b"])
    with pytest.raises(DataError, match=r"p.json names none of the model's axes \(model: a, b, c"):
        design_for_plant(model, _plant(_x("w")), source="p.json")


def test_units_that_disagree_with_the_model_are_refused(scara_truth_model):
    plant = _plant(_x("axis3", linear=False))
    with pytest.raises(DataError, match=r"^p.json: axis 'axis3': linear=False \(rotary, per rad\)"):
        design_for_plant(scara_truth_model, plant, source="p.json")
    per_unit = _plant(_x("axis1", force_unit="V"))
    with pytest.raises(DataError, match=r"force_unit='V' does not match the model's force unit"):
        design_for_plant(scara_truth_model, per_unit, source="p.json")


def test_the_scara_through_its_plant_description_gives_the_built_in_gains(
    scara_truth_model, scara_design, scara_params
):
    plant = scara_plant_description(scara_truth_model, params=scara_params)
    assert plant.names == ("axis1", "axis2", "axis3", "axis4")
    assert [a.linear for a in plant.axes] == [False, False, True, False]
    assert [a.force_unit for a in plant.axes] == ["N*m", "N*m", "N", "N*m"]
    for axis, env in zip(plant.axes, scara_design.envelope.axes, strict=True):
        assert axis.qd_max == pytest.approx(np.max(np.abs(env.dqd)))
        assert axis.u_max == 10.0
    assert [a.range for a in plant.axes] == [tuple(r) for r in scara_params.joint_range.tolist()]
    through = design_for_plant(scara_truth_model, plant, slopes=PAPER_SLOPES).design
    built_in = scara_design.design
    # the gains, zones, layer, band and box of every axis agree to rounding; only the load
    # estimate's start value differs: a plant records no start poses, so it starts at the
    # middle of the at-rest part instead of the minimax over the moves' starts
    for mine, theirs in zip(through.axes, built_in.axes, strict=True):
        a, b = mine.to_dict(), theirs.to_dict()
        # a described axis records its kind, its friction curve and its (ideal) instruments
        assert a.pop("position_unit") == ("m" if mine.name == "axis3" else "rad")
        assert a.pop("measurement") == {"encoder_step": 0.0, "delay_samples": 0}
        assert a.pop("actuator") == {"resolution": 0.0, "delay_samples": 0}
        assert a.pop("friction")["Fc_pos"] == pytest.approx(mine.friction.Fc_pos)
        assert a.keys() == b.keys()
        rest = 0.5 * (mine.F_rest_min + mine.F_rest_max) / mine.k
        assert a["load_estimate"]["w0"] == pytest.approx(rest, abs=1e-15)
        assert a["continuous_dead_zone"]["center"] == a["load_estimate"]["w0"]
        for d in (a, b):
            del d["load_estimate"]["w0"], d["continuous_dead_zone"]["center"]
            del d["margins"]["MH_s_pos"], d["margins"]["MH_s_neg"]
        for key in a:
            np.testing.assert_allclose(_numbers(a[key]), _numbers(b[key]), rtol=1e-12, err_msg=key)
    with pytest.raises(DataError, match=r"the model has 2 axes; describing the robot needs all 4"):
        scara_plant_description(
            dataclasses.replace(scara_truth_model, axes=scara_truth_model.axes[:2])
        )


def _numbers(value):
    if isinstance(value, dict):
        return [x for v in value.values() for x in _numbers(v)]
    if isinstance(value, list | tuple):
        return [x for v in value for x in _numbers(v)]
    return [float("nan") if value is None else float(value)] if not isinstance(value, str) else []


def test_the_load_range_check_takes_the_identifications_model_error(axis_model):
    # J = 2 ± 3 x 0.1 misses [2.9, 3.0]; with a model error of 0.3 the interval the design's
    # box takes (± 3 x 0.316) reaches it: no warning, as the design covers it anyway.
    base = axis_model("x", 2.0, 10.0, J_stderr=0.1)
    plant = _plant(_x(J_range=(2.9, 3.0)))
    assert len(design_for_plant(IdentifiedModel((base,)), plant, slopes=1.0).warnings) == 1
    widened = dataclasses.replace(
        base, diagnostics={"sensitivity": {"model_error": {"J": 0.3, "B": 0.0}}}
    )
    warnings = design_for_plant(IdentifiedModel((widened,)), plant, slopes=1.0).warnings
    assert not any("lies outside" in w for w in warnings), warnings


def _encoder_axis(**changes):
    values = {"J_range": (1.5, 3.0), "u_max": 50.0, "measurement": Measurement(encoder_step=1e-4)}
    return _x(**(values | changes))


def test_an_encoder_axis_takes_its_default_slope_from_the_observer(axis_model):
    """With a quantized measurement the default slope is the observer's bandwidth over
    OBSERVER_SLOPE_RATIO, settled against the observer it serves, with the term in s it needs."""
    model = IdentifiedModel((axis_model("x", 2.0, 10.0, J_stderr=0.01, B_stderr=0.05),))
    ideal = design_for_plant(model, _plant(_encoder_axis(measurement=Measurement()))).design
    g = design_for_plant(model, _plant(_encoder_axis())).design.axis("x")
    floor = ideal.axis("x").c
    assert floor == pytest.approx(DEFAULT_SLOPE_SHARE * (10.0 - 0.15) / (3.0 + 0.03))
    assert ideal.axis("x").s_gain == 0.0 and ideal.axis("x").velocity_observer is None
    omega = 2 * np.pi * g.velocity_observer.bandwidth_hz
    assert g.c == pytest.approx(omega / OBSERVER_SLOPE_RATIO) and g.c > 3 * floor
    assert g.c * g.J_design_range[1] < g.B_range[0] + g.k * g.s_gain  # Eq. 15 with K
    assert encoder_slope(g, floor, 0.1) == pytest.approx(g.c)  # settled


def test_the_encoder_slope_keeps_its_floor_and_ceiling(axis_model):
    model = IdentifiedModel((axis_model("x", 2.0, 10.0, J_stderr=0.01, B_stderr=0.05),))
    g = design_for_plant(model, _plant(_encoder_axis())).design.axis("x")
    assert encoder_slope(g, 1e3, 0.1) == 1e3  # never below the half-B/J floor
    assert encoder_slope(dataclasses.replace(g, velocity_observer=None), 2.0, 0.1) == 2.0
    fast = dataclasses.replace(
        g, velocity_observer=dataclasses.replace(g.velocity_observer, bandwidth_hz=1e6)
    )
    (b_min, _), (j_min, j_max) = g.B_range, g.J_design_range
    k_max = 0.5 * g.boundary_layer.rho * deadbeat_gain(g.k, j_min, g.B_range, g.ts_s)
    ceiling = DEFAULT_SLOPE_SHARE * 0.9 * (b_min + g.k * k_max) / j_max
    assert encoder_slope(fast, 1.0, 0.1) == pytest.approx(ceiling)


def test_a_given_term_in_s_keeps_the_half_bound_slope_with_a_warning(axis_model):
    model = IdentifiedModel((axis_model("x", 2.0, 10.0, J_stderr=0.01, B_stderr=0.05),))
    result = design_for_plant(model, _plant(_encoder_axis()), s_gain=0.0, source="p.json")
    g = result.design.axis("x")
    assert g.c == pytest.approx(DEFAULT_SLOPE_SHARE * (10.0 - 0.15) / (3.0 + 0.03))
    assert g.s_gain == 0.0
    (warning,) = result.warnings
    assert warning.startswith(
        "axis 'x': with s_gain=0.0 given, the default slope stays at half of B_min/J_max (c="
    )
    assert float(re.search(r"\(c=([0-9.eE+-]+) 1/s\)", warning).group(1)) == pytest.approx(
        g.c, rel=1e-3
    )
    assert "may creep count by count at rest" in warning
    auto = design_for_plant(model, _plant(_encoder_axis()), s_gain="auto").design.axis("x")
    assert auto.c > 3 * g.c and auto.s_gain > 0.0  # 'auto' lets the encoder size the slope
    given = design_for_plant(model, _plant(_encoder_axis()), slopes=2.0).design.axis("x")
    assert given.c == 2.0 and given.s_gain == 0.0  # a given slope is the user's
