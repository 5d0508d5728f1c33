"""Gain design from Eq. 15: hand-computed values, dead zones, infeasibility, options."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from smcid._common.errors import DataError, DesignInfeasibleError
from smcid.identify._model import IdentifiedModel
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.design._envelope import AxisEnvelope, disturbance_envelope
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.design._gains_json import gains_from_dict
from smcid.smc_design.design._scara_design import PAPER_SLOPES, design_for_scara
from smcid.smc_design.design._synthesis import (
    DesignOptions,
    RelayCoupling,
    design_axis_gains,
    design_gains,
)
from smcid.smc_design.design._zones import dead_zones
from smcid.smc_design.plant._params import load_scara_params

#: Desired velocity and acceleration of the hand-made envelopes (rad/s, rad/s²).
MOTION = np.linspace(0.0, 1.0, 11)


def _envelope(F_min, F_max, *, name="x", motion=MOTION, **known):
    """A hand-made envelope whose desired velocity and acceleration are both ``motion``."""
    return AxisEnvelope.from_bounds(name, F_min, F_max, dqd=motion, ddqd=motion, **known)


def _exact(J, B):
    """Identified J, B with zero standard errors."""
    return ParameterEstimate(J=J, B=B, J_stderr=0.0, B_stderr=0.0)


def test_single_axis_gains_match_hand_computed_values():
    gains = design_axis_gains(
        _exact(2.0, 10.0), 1.0, _envelope(-1.0, 3.0), c=2.0, options=DesignOptions(margin=0.1)
    )
    # bounds: alpha c(Jc-B)/k = -12; beta B/k = 10; gamma J/k = 2; phi_f -1 and 3 (ref 3)
    assert gains.alpha.pos == pytest.approx(-13.2)
    assert gains.alpha.neg == pytest.approx(-10.8)
    assert (gains.beta.pos, gains.beta.neg) == pytest.approx((9.0, 11.0))
    assert (gains.gamma.pos, gains.gamma.neg) == pytest.approx((1.8, 2.2))
    assert (gains.M1S.pos, gains.M1S.neg) == pytest.approx((-1.3, 3.3))
    assert (gains.M1L.pos, gains.M1L.neg) == pytest.approx((-1.9, 3.9))
    assert (gains.M2.pos, gains.M2.neg) == (0.0, 0.0)
    assert gains.continuous_dead_zone.center == pytest.approx(1.0)
    assert gains.warnings == ()


def test_m2_opposes_s_and_covers_the_position_sensitivity(scara):
    _, env, design = scara
    for g in design.axes:
        slope = env.axis(g.name).dF_de_max
        assert g.M2.pos <= 0.0 <= g.M2.neg
        assert g.M2.neg * g.k >= slope * (1 + design.margin) - 1e-12


def test_convergence_direction_gain_is_larger_and_bounds_asymmetric(scara):
    _, _, design = scara
    for g in design.axes:
        assert g.M1L.pos < g.M1S.pos and g.M1L.neg > g.M1S.neg
    axis3 = design.axis("axis3")
    # gravity: both ends of the axis-3 envelope are negative, so both switching values lean down
    assert axis3.F_max < 0.0
    assert abs(axis3.M1S.pos) > 3 * abs(axis3.M1S.neg)


def test_paper_table3_gives_table4_pattern(axis_model):
    """Table 3 (J, B) with c = 4 and a friction+offset disturbance: asymmetric M1 as in Table 4."""
    table3 = {"axis1": (0.20438, 1.2703), "axis2": (0.06162, 0.7864)}
    model = IdentifiedModel(axes=tuple(axis_model(n, J, B) for n, (J, B) in table3.items()))
    fc = np.array([[0.05], [0.04]])  # Coulomb level per unit input, V
    offset = np.array([[-0.02], [0.015]])  # a constant load, V: makes the bound asymmetric
    jb = np.array([[v[0] for v in table3.values()], [v[1] for v in table3.values()]])

    class FrictionPlant:
        def input_for(self, q, dq, ddq):
            return jb[0][:, None] * ddq + jb[1][:, None] * dq + fc * np.tanh(dq / 1e-4) + offset

    def sample(t):
        w = 2.0 * np.pi * np.asarray(t, dtype=float)
        d = np.array([[0.3], [-0.2]])
        return SimpleNamespace(q=d * np.sin(w), dq=d * 2 * np.pi * np.cos(w),
                               ddq=-d * (2 * np.pi) ** 2 * np.sin(w))  # fmt: skip

    traj = SimpleNamespace(name="sine", duration_s=1.0, sample=sample)
    env = disturbance_envelope(lambda m: FrictionPlant(), model, traj, error_allowance=0.0)
    for i, name in enumerate(table3):
        assert env.axis(name).F_min == pytest.approx(offset[i, 0] - fc[i, 0], rel=1e-6)
        assert env.axis(name).F_max == pytest.approx(offset[i, 0] + fc[i, 0], rel=1e-6)
    design = design_gains(model, env, slopes=4.0)
    for g, off in zip(design.axes, offset[:, 0], strict=True):
        # Table 4: M1 differs in magnitude between s > 0 and s < 0, the larger on the side
        # that must push against the constant load.
        assert g.M1S.pos < 0 < g.M1S.neg
        big, small = (g.M1S.pos, g.M1S.neg) if off < 0 else (g.M1S.neg, g.M1S.pos)
        assert abs(big) > 1.5 * abs(small)
        assert g.alpha.pos < 0 and g.M1L.pos < g.M1S.pos


def test_dead_zones_are_centred_on_the_at_rest_part_and_m1d_holds_it():
    """Hand-computed: rest part [-4, -2] inside the envelope [-5, 1], margin 0.1, inner 0.05."""
    identified = ParameterEstimate(J=2.0, B=10.0)
    at_rest = _envelope(-5.0, 1.0, F_rest=(-4.0, -2.0))
    options = DesignOptions(margin=0.1)
    g = design_axis_gains(identified, 2.0, at_rest, c=2.0, options=options)
    zones = dead_zones(2.0, 2.0, at_rest, g.M1S, 2.0, g.B_range, options, RelayCoupling())
    cdz = zones.continuous  # Fig. 18's zone, the smc law of designs without a boundary layer
    assert cdz.center == pytest.approx(-1.5)  # (-4 - 2) / (2 k)
    # M1d: the rest bounds / k with 10 % of max|F_rest| / k = 0.2 slack
    assert (g.M1d.pos, g.M1d.neg) == pytest.approx((-2.2, -0.8)) == (zones.M1d.pos, zones.M1d.neg)
    assert cdz.ML == pytest.approx(0.5 + 0.05 * 2.0)  # half rest range + inner slack
    # MH reaches both M1S values (-2.75, 0.75) from the centre
    assert cdz.MH == pytest.approx(max(-1.5 + 2.75, 0.75 + 1.5))
    assert cdz.center - cdz.MH <= g.M1S.pos and cdz.center + cdz.MH >= g.M1S.neg
    assert g.margins["M1d_s_pos"] == pytest.approx(0.1) and g.margins["M1d_s_pos"] >= 0.1
    assert g.margins["M1d_s_neg"] == pytest.approx(0.2 / 1.0)
    # D holds one sample of the zone relay (k·ΔM1d·Ts/J) with 25 % room, and is >= DH
    norm = np.hypot(2.0, 1.0)
    assert g.dead_zone_D == pytest.approx(max(cdz.DH, 1.25 * 2.0 * 1.4 * 1e-3 / 2.0 / norm))
    assert g.dead_zone_D >= cdz.DH > cdz.DL > 0
    # the other axes' zone relays (RelayCoupling.zone, in s units) widen D, not DL
    shaken = design_axis_gains(identified, 2.0, at_rest, c=2.0, coupling=RelayCoupling(zone=0.01))
    assert shaken.dead_zone_D == pytest.approx(1.25 * (2.0 * 1.4e-3 / 2.0 + 0.01) / norm)
    shaken_zones = dead_zones(
        2.0, 2.0, at_rest, g.M1S, 2.0, g.B_range, options, RelayCoupling(zone=0.01)
    )
    assert shaken_zones.continuous == cdz
    assert (g.F_rest_min, g.F_rest_max) == (-4.0, -2.0)
    # gains.json's zone object describes the boundary layer: a continuous law from 0 to phi
    layer, estimate = g.boundary_layer, g.load_estimate
    assert g.continuous_dead_zone.DH == pytest.approx(layer.phi / norm)
    assert (g.continuous_dead_zone.ML, g.continuous_dead_zone.DL) == (0.0, 0.0)
    assert g.continuous_dead_zone.center == estimate.w0 == pytest.approx(-1.5)
    # without a rest part the whole envelope is assumed: M1d then holds all of it
    whole = design_axis_gains(identified, 2.0, _envelope(-5.0, 1.0), c=2.0)
    assert (whole.M1d.pos, whole.M1d.neg) == pytest.approx((whole.M1S.pos, whole.M1S.neg))


def test_gravity_free_axes_get_no_disturbance_term_in_their_zones(scara):
    """SCARA: only axis 3 carries weight at rest; its zones hold the 0-8 kg weight range."""
    _, env, design = scara
    for g in design.axes:
        rest = env.axis(g.name)
        assert (g.F_rest_min, g.F_rest_max) == (rest.F_rest_min, rest.F_rest_max)
        if g.name != "axis3":
            assert rest.F_rest_min == rest.F_rest_max == 0.0
            assert (g.M1d.pos, g.M1d.neg) == (0.0, 0.0)
            assert g.continuous_dead_zone.ML == 0.0 and g.continuous_dead_zone.center == 0.0
            assert g.load_estimate.w0 == 0.0
    axis3 = design.axis("axis3")
    g_n = 9.80665  # the payload's weight range is part of the rest range
    assert axis3.F_rest_max - axis3.F_rest_min == pytest.approx(8.0 * g_n, rel=1e-3)
    assert axis3.M1d.pos * axis3.k <= axis3.F_rest_min - 0.1 * abs(axis3.F_rest_min) + 1e-9
    assert axis3.M1d.neg * axis3.k >= axis3.F_rest_max + 0.1 * abs(axis3.F_rest_min) - 1e-9
    assert axis3.M1S.pos < axis3.M1d.pos < axis3.M1d.neg < axis3.M1S.neg


def test_slope_at_or_above_b_over_j_is_infeasible_and_names_the_numbers(axis_model):
    model = IdentifiedModel(axes=(axis_model("axis1", 0.20438, 1.2703, J_stderr=0.001),))
    env = SimpleNamespace(
        axis=lambda name: _envelope(-0.1, 0.1, name=name, motion=np.zeros(3)), move_names=()
    )
    with pytest.raises(DesignInfeasibleError) as info:
        design_gains(model, env, slopes=7.0)
    message = str(info.value)
    assert "axis1" in message and "c < B/J" in message and "c=7" in message
    assert "\n" not in message


def test_input_beyond_actuator_limit_is_infeasible():
    envelope = _envelope(-5.0, 0.0, name="axis3", motion=np.zeros(3))
    with pytest.raises(DesignInfeasibleError, match=r"axis3: the switching input .* u_limit=1 V"):
        design_axis_gains(
            ParameterEstimate(J=2.0, B=10.0), 1.0, envelope, c=2.0,
            options=DesignOptions(u_limit_v=1.0),
        )  # fmt: skip


def _design_x(*, k=1.0, J=2.0, J_stderr=None, F=(-1.0, 1.0), F_rest=None, **options):
    """Axis "x" (B = 10, c = 2, at rest) with one input changed."""
    envelope = _envelope(*F, F_rest=F_rest, motion=np.zeros(2))
    identified = ParameterEstimate(J=J, B=10.0, J_stderr=J_stderr)
    return design_axis_gains(identified, k, envelope, c=2.0, options=DesignOptions(**options))


@pytest.mark.parametrize(
    ("changes", "pattern"),
    [
        ({"k": 0.0}, r"x: k=0.0 must be > 0"),
        ({"k": float("inf")}, r"x: k=inf must be finite"),
        ({"J": -2.0}, r"x: J=-2.0 must be > 0"),
        ({"J_stderr": 1.0}, r"J=2 ± 3·J_stderr=1.0 reaches J <= 0"),
        ({"F": (1.0, 0.0)}, r"x: F_max=0.0 must be >= F_min=1.0"),
        ({"margin": 0.0}, r"^margin=0.0 must be > 0"),
        ({"margin": float("nan")}, r"^margin=nan must be finite"),
        ({"sigma": -1.0}, r"^sigma=-1.0 must be >= 0"),
        ({"ts_s": 0.0}, r"^ts_s=0.0 must be > 0"),
        ({"layer_gain": 1.5}, r"^layer_gain=1.5 must be in \(0, 1\]"),
        ({"inner_margin": 0.5}, r"^inner_margin=0.5 must be in \[0, margin=0.1\]"),
        ({"convergence_margin": 0.05}, r"^convergence_margin=0.05 must be >= margin=0.1"),
        ({"F_rest": (0.5, -0.5)}, r"x: F_rest=\(0.5, -0.5\) must be finite with min <= max"),
        ({"F_rest": (float("nan"), 0.0)}, r"x: F_rest=\(nan, 0.0\)"),
    ],
)
def test_bad_inputs_raise_data_errors(changes, pattern):
    with pytest.raises(DataError, match=pattern):
        _design_x(**changes)


def test_options_are_one_or_one_per_axis_with_one_margin(scara):
    model, env, _ = scara
    with pytest.raises(DataError, match=r"options has 2 entries; give 1 or one per axis \(4\)"):
        design_gains(model, env, slopes=PAPER_SLOPES, options=[DesignOptions()] * 2)
    mixed = [DesignOptions(margin=0.1)] * 3 + [DesignOptions(margin=0.2)]
    with pytest.raises(DataError, match=r"options require margins \[0.1, 0.2\]"):
        design_gains(model, env, slopes=PAPER_SLOPES, options=mixed)


def test_slopes_count_must_match_axes(scara):
    model, env, _ = scara
    with pytest.raises(DataError, match=r"slopes has 3 values; give 1 or one per axis \(4\)"):
        design_gains(model, env, slopes=(1.0, 2.0, 3.0), options=DesignOptions())


def test_design_is_deterministic(scara):
    model, env, design = scara
    again = design_gains(model, env, slopes=PAPER_SLOPES, options=DesignOptions(u_limit_v=10.0))
    assert json.dumps(again.to_dict()) == json.dumps(design.to_dict())


def test_per_unit_model_gives_the_same_volts(scara, axis_model):
    """k = 1 with J/k, B/k (parameters per volt) must design the same input in V."""
    model, _, design = scara
    per_unit = IdentifiedModel(
        axes=tuple(
            axis_model(a.name, a.J / a.k, a.B / a.k, 1.0, a.J_stderr / a.k, a.B_stderr / a.k)
            for a in model.axes
        )
    )
    again = design_for_scara(per_unit, params=load_scara_params()).design
    for ours, theirs in zip(design.axes, again.axes, strict=True):
        for key in ("alpha", "beta", "gamma", "M1L", "M1S", "M2", "M1d"):
            a, b = getattr(ours, key), getattr(theirs, key)
            assert (a.pos, a.neg) == pytest.approx((b.pos, b.neg), rel=1e-9, abs=1e-12), key
        assert ours.dead_zone_D == pytest.approx(theirs.dead_zone_D, rel=1e-9)
        assert ours.eps == pytest.approx(theirs.eps, rel=1e-9)
        for key in ("w_min", "w_max", "w0"):
            value = getattr(theirs.load_estimate, key)
            assert getattr(ours.load_estimate, key) == pytest.approx(value, rel=1e-9, abs=1e-12)
        assert ours.boundary_layer.phi == pytest.approx(theirs.boundary_layer.phi, rel=1e-9)


def test_design_warnings_name_the_axis_and_numbers():
    envelope = _envelope(-1.0, 1.0, name="ax", motion=np.zeros(2))
    near = design_axis_gains(_exact(2.0, 10.0), 1.0, envelope, c=4.8)  # B/J = 5
    assert near.warnings == ("ax: c=4.8 is within 10% of B/J=5",)
    strict = DesignOptions(allowable_error=1e-9)
    tight = design_axis_gains(_exact(2.0, 10.0), 1.0, envelope, c=2.0, options=strict)
    assert len(tight.warnings) == 1 and "allowable_error=1e-09" in tight.warnings[0]
    design = GainDesign(axes=(near,), margin=0.1, warnings=near.warnings)
    assert gains_from_dict(json.loads(json.dumps(design.to_dict()))).warnings == near.warnings


def test_unknown_standard_errors_are_designed_as_exact_with_a_warning():
    envelope = _envelope(-1.0, 1.0, name="ax", motion=np.zeros(2))
    identified = ParameterEstimate(J=2.0, B=10.0, J_stderr=None, B_stderr=0.1)
    gains = design_axis_gains(identified, 1.0, envelope, c=2.0)
    assert gains.warnings == ("ax: J_stderr is unknown: the design treats J=2 as exact",)
    assert gains.J_range == (2.0, 2.0)
