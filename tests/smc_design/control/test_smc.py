"""Sliding-mode controller: Eq. 13-14 branches, dead zones, hierarchy, closed-loop figures."""

import json
from dataclasses import replace

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.control._baselines import ComputedTorqueController, PDController
from smcid.smc_design.control._factory import make_controller
from smcid.smc_design.control._smc import SlidingModeController
from smcid.smc_design.design._envelope import AxisEnvelope
from smcid.smc_design.design._gains import ContinuousDeadZone, GainDesign
from smcid.smc_design.design._gains_json import gains_from_dict
from smcid.smc_design.design._synthesis import design_axis_gains
from smcid.smc_design.evaluation import _metrics as metrics
from smcid.smc_design.plant._kinematics import forward_kinematics
from smcid.smc_design.plant._params import load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import simulate, simulate_batch
from smcid.smc_design.plant._trajectory import paper_trajectory

#: The paper's Table 2 slopes (1/s) for the closed-loop figures.
SLOPES = (15.0, 15.0, 12.0, 20.0)


def _two_axis_design():
    t = np.linspace(0.0, 1.0, 11)
    axes = []
    for name, J, F in (("a1", 2.0, (-1.0, 3.0)), ("a2", 1.0, (-2.0, 1.0))):
        envelope = AxisEnvelope.from_bounds(name, *F, dqd=t, ddqd=t, dF_de_max=0.5)
        axes.append(design_axis_gains(ParameterEstimate(J=J, B=10.0), 1.0, envelope, c=2.0))
    return GainDesign(axes=tuple(axes), margin=0.1)


def _expected_plain(g, e, de, dqd, ddqd):
    s = g.c * e + de
    alpha = g.alpha.pos if s * e > 0 else g.alpha.neg
    beta = g.beta.pos if s * dqd > 0 else g.beta.neg
    gamma = g.gamma.pos if s * ddqd > 0 else g.gamma.neg
    m1_pair = g.M1L if s * e > 0 else g.M1S
    m1 = m1_pair.pos if s > 0 else m1_pair.neg
    m2 = g.M2.pos if s > 0 else g.M2.neg
    return alpha * e + m1 + m2 * abs(e) + beta * dqd + gamma * ddqd


@pytest.mark.parametrize("e", [0.3, -0.3])
@pytest.mark.parametrize("de", [2.0, -2.0, 0.1])
@pytest.mark.parametrize("dqd", [0.5, -0.5])
@pytest.mark.parametrize("ddqd", [1.5, -1.5])
def test_plain_law_picks_every_eq13_branch(e, de, dqd, ddqd):
    design = _two_axis_design()
    ctrl = SlidingModeController(design, variant="smc-plain", hierarchy=False)
    q = np.array([e, e])
    dq = np.array([de, de]) + dqd  # the controller sees dq = de/dt + dq_d
    u = ctrl(0.0, q, dq, np.zeros(2), np.array([dqd, dqd]), np.array([ddqd, ddqd]))
    expected = [_expected_plain(g, e, de, dqd, ddqd) for g in design.axes]
    assert u == pytest.approx(expected, rel=1e-12)


def test_batch_rows_equal_single_calls():
    design = _two_axis_design()
    rng = np.random.default_rng(1)
    q, dq, qd, dqd, ddqd = (rng.normal(scale=0.2, size=(6, 2)) for _ in range(5))
    for variant in ("smc", "smc-deadzone", "smc-plain"):
        batch = SlidingModeController(design, variant=variant)
        batch.reset(6)
        u = batch(0.0, q, dq, qd, dqd, ddqd)
        assert u.shape == (6, 2)
        for i in range(6):
            single = SlidingModeController(design, variant=variant)
            assert single(0.0, q[i], dq[i], qd[i], dqd[i], ddqd[i]) == pytest.approx(u[i])


def test_inputs_are_not_modified():
    design = _two_axis_design()
    q = np.array([0.1, -0.2])
    before = q.copy()
    SlidingModeController(design)(0.0, q, q, q * 0, q * 0, q * 0)
    assert np.array_equal(q, before)


def test_dead_zone_replaces_m1_by_m1d_inside_d():
    design = _two_axis_design()
    g = design.axes[0]
    ctrl = SlidingModeController(design, variant="smc-deadzone", hierarchy=False)
    norm = np.hypot(g.c, 1.0)
    for sign in (1.0, -1.0):
        de_in = sign * 0.5 * g.dead_zone_D * norm  # e = 0: s = de, D = |s|/sqrt(c²+1)
        u_in = ctrl(0.0, np.zeros(2), np.array([de_in, 0.0]), np.zeros(2), np.zeros(2),
                    np.zeros(2))[0]  # fmt: skip
        assert u_in == pytest.approx(g.M1d.pos if sign > 0 else g.M1d.neg)
        de_out = sign * 2.0 * g.dead_zone_D * norm
        u_out = ctrl(0.0, np.zeros(2), np.array([de_out, 0.0]), np.zeros(2), np.zeros(2),
                     np.zeros(2))[0]  # fmt: skip
        assert u_out == pytest.approx(g.M1S.pos if sign > 0 else g.M1S.neg)


def _fig18_design():
    """The two-axis design as a file written before the boundary layer: smc runs Fig. 18."""
    zone = ContinuousDeadZone(MH=2.0, ML=0.5, DH=0.01, DL=0.002, center=1.0)
    axes = tuple(
        replace(a, boundary_layer=None, load_estimate=None, continuous_dead_zone=zone)
        for a in _two_axis_design().axes
    )
    return GainDesign(axes=axes, margin=0.1)


def test_continuous_dead_zone_is_continuous_and_monotone_between_dl_and_dh():
    design = _fig18_design()
    assert design.law == "continuous-dead-zone" and design.law_notice
    g = design.axes[0]
    cdz = g.continuous_dead_zone
    ctrl = SlidingModeController(design, variant="smc", hierarchy=False)
    assert not ctrl.layered and ctrl.load_estimate is None
    norm = np.hypot(g.c, 1.0)
    s = np.linspace(1e-9, 3.0 * cdz.DH * norm, 3001)
    zeros = np.zeros_like(s)
    q = np.stack([zeros, zeros], axis=-1)
    dq = np.stack([s, zeros], axis=-1)
    u = ctrl(0.0, q, dq, q, q, q)[:, 0]
    du = np.diff(u)
    assert np.all(du <= 1e-15)  # monotone: larger s, larger push back
    slope = (cdz.MH - cdz.ML) / ((cdz.DH - cdz.DL) * norm)
    assert np.max(np.abs(du)) <= slope * (s[1] - s[0]) * (1 + 1e-6)  # no jumps for s > 0
    assert u[0] == pytest.approx(cdz.center - cdz.ML)
    assert u[-1] == pytest.approx(cdz.center - cdz.MH)


def test_hierarchy_waits_for_the_higher_axis_and_latches():
    design = _two_axis_design()
    g1, g2 = design.axes
    ctrl = SlidingModeController(design, variant="smc-plain")
    ctrl.reset()
    e = np.array([0.0, 0.05])
    far = np.array([3.0 * g1.eps, 0.0])  # axis 1 outside its band
    u = ctrl(0.0, e, far, np.zeros(2), np.zeros(2), np.zeros(2))
    assert u[1] == pytest.approx(-g2.kp_before_sliding * 0.05)
    assert ctrl.sliding.tolist() == [True, False]
    near = np.array([0.5 * g1.eps, 0.0])
    u = ctrl(0.0, e, near, np.zeros(2), np.zeros(2), np.zeros(2))
    assert ctrl.sliding.tolist() == [True, True]
    u = ctrl(0.0, e, far, np.zeros(2), np.zeros(2), np.zeros(2))
    assert u[1] == pytest.approx(_expected_plain(g2, 0.05, 0.0, 0.0, 0.0))
    ctrl.reset()
    assert ctrl.sliding.tolist() == [False, False]


def test_bad_variant_and_shape_raise():
    design = _two_axis_design()
    with pytest.raises(DataError, match=r"variant='smc-fast' must be one of smc, smc-deadzone"):
        SlidingModeController(design, variant="smc-fast")
    with pytest.raises(DataError, match=r"q has 3 axes on its last dimension; gains have 2"):
        SlidingModeController(design)(0.0, *(np.zeros(3) for _ in range(5)))


def test_factory_builds_every_named_controller():
    """The names of the validation.json contract, each built as the controller it names."""
    design = _two_axis_design()
    nominal = ScaraModel(load_scara_params())
    for name in ("smc", "smc-deadzone", "smc-plain"):
        ctrl = make_controller(name, design, nominal)
        assert isinstance(ctrl, SlidingModeController) and ctrl.variant == name
    assert isinstance(make_controller("pd", None, nominal), PDController)
    assert isinstance(make_controller("ct", None, nominal), ComputedTorqueController)
    with pytest.raises(DataError, match=r"controller='lqr' must be one of smc, smc-deadzone"):
        make_controller("lqr", design, nominal)
    with pytest.raises(DataError, match=r"controller='smc' needs switching gains"):
        make_controller("smc", None, nominal)


# ---- closed loop on the built-in SCARA (paper-sim move, Ts = 1 ms) ----


@pytest.fixture(scope="module")
def closed_loop(scara_params, scara_design):
    params = scara_params
    traj = paper_trajectory("paper-sim", params)
    design = scara_design.design  # the paper's slopes, the robot's 10 V limits
    assert tuple(a.c for a in design.axes) == SLOPES
    nominal = ScaraModel(params)
    runs = {}
    for payload in (0.0, 8.0):
        for name in ("smc", "smc-deadzone", "smc-plain", "ct"):
            controller = make_controller(name, design, nominal)
            runs[name, payload] = simulate(ScaraModel(params, payload_kg=payload), controller, traj)
    return params, traj, design, runs


def _ee_max_error_mm(params, run):
    actual, desired = forward_kinematics(params, run.q), forward_kinematics(params, run.qd)
    dist = np.sqrt(
        (actual.x_m - desired.x_m) ** 2
        + (actual.y_m - desired.y_m) ** 2
        + (actual.z_m - desired.z_m) ** 2
    )
    return 1e3 * float(np.max(dist))


def _s(design, run):
    c = [a.c for a in design.axes]
    return metrics.sliding_variable(run.q - run.qd, run.dq - run.dqd, c)


def test_payload_8kg_smc_error_is_small_and_ct_much_worse(closed_loop):
    params, _, _, runs = closed_loop
    smc0 = _ee_max_error_mm(params, runs["smc", 0.0])
    smc8 = _ee_max_error_mm(params, runs["smc", 8.0])
    ct8 = _ee_max_error_mm(params, runs["ct", 8.0])
    assert smc8 <= 1.0
    assert smc8 <= 1.5 * smc0
    assert ct8 >= 5.0 * smc8


def test_dead_zones_cut_chattering(closed_loop):
    _, _, _, runs = closed_loop
    for payload in (0.0, 8.0):
        window = metrics.steady_window(runs["smc-plain", payload].t_s)
        tv = {
            name: metrics.total_variation_rate(runs[name, payload].u[:, window], 1e-3)
            for name in ("smc", "smc-deadzone", "smc-plain")
        }
        assert np.all(tv["smc"] <= tv["smc-plain"] / 5.0)
        assert np.all(tv["smc"] <= tv["smc-deadzone"] + 1.0)  # V/s: at or below
        assert 5.0 * tv["smc-deadzone"].sum() <= tv["smc-plain"].sum(), (payload, tv)


def test_on_trajectory_runs_never_leave_the_sampled_band(closed_loop):
    """Started on the reference, every variant keeps |s| inside the band (quasi-sliding mode)."""
    _, _, design, runs = closed_loop
    band = np.array([a.sampled_band for a in design.axes])[:, None]
    for (name, payload), run in runs.items():
        if name == "ct":
            continue
        assert np.all(np.abs(_s(design, run)) <= band), (name, payload)


@pytest.mark.parametrize("variant", ["smc", "smc-plain"])
@pytest.mark.parametrize("payload", [0.0, 8.0])
def test_hierarchy_orders_reaching_and_existence_holds_from_20_random_starts(
    closed_loop, payload, variant
):
    params, traj, design, _ = closed_loop
    c = np.array([a.c for a in design.axes])
    eps = np.array([a.eps for a in design.axes])
    rng = np.random.default_rng(20261214)
    s0 = rng.choice([-1.0, 1.0], size=(20, 4)) * rng.uniform(5.0, 10.0, size=(20, 4)) * eps
    q0 = traj.sample(np.array([0.0])).q[:, 0] + s0 / c
    models = [ScaraModel(params, payload_kg=payload)] * 20
    ctrl = SlidingModeController(design, variant=variant)
    batch = simulate_batch(models, ctrl, traj, q0=q0, t_end_s=0.4)
    band = [a.sampled_band for a in design.axes]
    for i in range(20):
        run = batch.run(i)
        s = _s(design, run)
        times = metrics.reaching_time(s, run.t_s, eps)
        assert all(t is not None for t in times)
        assert times == sorted(times), times
        # axis i is surely sliding once axis i-1 has reached its band for good
        starts = [0, *(round(t / run.ts_s) for t in times[:-1])]
        for axis, start in enumerate(starts):
            tail = s[axis : axis + 1, start:]
            fraction = metrics.existence_violation_fraction(tail, band[axis])
            assert fraction[0] <= 1e-3, (i, axis, fraction)


def test_gains_json_round_trip_drives_the_same_law(closed_loop):
    _, _, design, _ = closed_loop
    reloaded = gains_from_dict(json.loads(json.dumps(design.to_dict())))
    rng = np.random.default_rng(7)
    states = [rng.normal(scale=0.01, size=(50, 4)) for _ in range(5)]
    for variant in ("smc", "smc-deadzone", "smc-plain"):
        ours = SlidingModeController(design, variant=variant, hierarchy=False)
        theirs = SlidingModeController(reloaded, variant=variant, hierarchy=False)
        assert np.array_equal(ours(0.0, *states), theirs(0.0, *states))


# --- the boundary-layer law ---------------------------------------------------------------------


def _random_layer_states(design, n, seed, *, scale=5.0):
    rng = np.random.default_rng(seed)
    phi = np.array([a.boundary_layer.phi for a in design.axes])
    c = np.array([a.c for a in design.axes])
    shape = (n, len(design.axes))
    e = rng.normal(0.0, 1.0, shape) * scale * phi / c
    de = rng.normal(0.0, 1.0, shape) * scale * phi
    dqd, ddqd = rng.normal(0.0, 1.0, shape), rng.normal(0.0, 5.0, shape)
    return e, de, dqd, ddqd


def test_layer_law_is_the_plain_law_outside_the_layer_whatever_the_estimate():
    design = _two_axis_design()
    e, de, dqd, ddqd = _random_layer_states(design, 20_000, seed=4)
    plain = SlidingModeController(design, variant="smc-plain", hierarchy=False)
    u_plain = plain(0.0, e, de + dqd, 0 * e, dqd, ddqd)
    s = np.array([a.c for a in design.axes]) * e + de
    outside = np.abs(s) >= np.array([a.boundary_layer.phi for a in design.axes])
    assert 0.3 < outside.mean() < 0.95
    for which in ("w_min", "w0", "w_max"):
        law = SlidingModeController(design, hierarchy=False)
        law.reset(e.shape[0])
        law._w[:] = [getattr(a.load_estimate, which) for a in design.axes]
        u = law(0.0, e, de + dqd, 0 * e, dqd, ddqd)
        assert np.max(np.abs(u - u_plain)[outside]) <= 1e-12, which
        assert np.max(np.abs(u - u_plain)[~outside]) > 1e-3  # and differs inside


def test_layer_law_is_continuous_through_s_0_and_centred_on_the_estimate():
    design = _two_axis_design()
    g = design.axes[0]
    law = SlidingModeController(design, hierarchy=False)
    s = np.linspace(-2.0, 2.0, 40_001) * g.boundary_layer.phi
    zeros = np.zeros_like(s)
    q = np.stack([zeros, zeros], axis=-1)
    dq = np.stack([s, zeros], axis=-1)
    law.reset(s.size)
    u = law(0.0, q, dq, q, q, q)[:, 0]
    du = np.diff(u)
    assert np.all(du <= 0)  # monotone: more s, more push back
    assert np.max(np.abs(du)) <= g.boundary_layer.slope * (s[1] - s[0]) * (1 + 1e-9)  # no jumps
    assert u[s.size // 2] == pytest.approx(g.load_estimate.w0)  # at s = 0: the estimate
    assert u[0] == pytest.approx(g.M1S.neg) and u[-1] == pytest.approx(g.M1S.pos)


def test_estimate_integrates_only_inside_the_layer_and_stays_in_its_clamp():
    design = _two_axis_design()
    g = design.axes[0]
    law = SlidingModeController(design, hierarchy=False)
    law.reset()
    w0 = np.array([a.load_estimate.w0 for a in design.axes])
    assert np.array_equal(law.load_estimate, w0)
    ki_ts = g.load_estimate.ki * g.ts_s
    inside = 0.5 * g.boundary_layer.phi
    zeros = np.zeros(2)
    law(0.0, zeros, np.array([inside, 0.0]), zeros, zeros, zeros)
    assert law.load_estimate[0] == pytest.approx(w0[0] - ki_ts * inside)
    assert law.load_estimate[1] == w0[1]  # s = 0 exactly: no change
    before = law.load_estimate
    law(0.0, zeros, np.array([2.0 * g.boundary_layer.phi, 0.0]), zeros, zeros, zeros)
    assert np.array_equal(law.load_estimate, before)  # outside the layer: frozen
    for _ in range(100_000):
        law(0.0, zeros, np.array([inside, -inside]), zeros, zeros, zeros)
    assert law.load_estimate[0] == g.load_estimate.w_min
    assert law.load_estimate[1] == design.axes[1].load_estimate.w_max
    law.reset()
    assert np.array_equal(law.load_estimate, w0)


def test_estimate_waits_for_the_hierarchy():
    design = _two_axis_design()
    g1 = design.axes[0]
    law = SlidingModeController(design)
    law.reset()
    zeros = np.zeros(2)
    far = np.array([3.0 * g1.eps, 0.5 * design.axes[1].boundary_layer.phi])
    law(0.0, zeros, far, zeros, zeros, zeros)
    assert law.sliding.tolist() == [True, False]
    assert law.load_estimate[1] == design.axes[1].load_estimate.w0  # P control: no integration


def test_term_in_s_is_added_to_every_variant():
    design = _two_axis_design()
    with_k = GainDesign(axes=tuple(replace(a, s_gain=3.0) for a in design.axes), margin=0.1)
    e, de, dqd, ddqd = _random_layer_states(design, 500, seed=9)
    s = np.array([a.c for a in design.axes]) * e + de
    for variant in ("smc", "smc-deadzone", "smc-plain"):
        base = SlidingModeController(design, variant=variant, hierarchy=False)
        shifted = SlidingModeController(with_k, variant=variant, hierarchy=False)
        for law in (base, shifted):
            law.reset(e.shape[0])
        u0 = base(0.0, e, de + dqd, 0 * e, dqd, ddqd)
        u1 = shifted(0.0, e, de + dqd, 0 * e, dqd, ddqd)
        assert u1 == pytest.approx(u0 - 3.0 * s, abs=1e-12), variant


def test_near_rest_a_one_count_velocity_error_is_count_flicker():
    """With an encoder step in the gains, |de| <= one count per sample near rest is read as 0."""
    design = _two_axis_design()
    step = 1e-3 * 0.05 * design.axes[0].boundary_layer.phi  # a count per sample well inside phi
    quantized = GainDesign(
        axes=tuple(
            replace(a, load_estimate=replace(a.load_estimate, resolution=step)) for a in design.axes
        ),
        margin=0.1,
    )
    count = step / 1e-3  # one count per sample, rad/s
    zeros = np.zeros(2)

    def first_u(gains, e, de):
        law = SlidingModeController(gains, hierarchy=False)
        return law(0.0, np.array([e, 0.0]), np.array([de, 0.0]), zeros, zeros, zeros)[0]

    near = 2 * step
    assert first_u(quantized, near, count) == first_u(quantized, near, 0.0)
    assert first_u(quantized, near, count) != first_u(design, near, count)
    # beyond one count per sample only the excess is taken
    assert first_u(quantized, near, 3 * count) == pytest.approx(first_u(design, near, 2 * count))
    assert first_u(quantized, near, -3 * count) == pytest.approx(first_u(design, near, -2 * count))
    # beyond 5 counts of error every velocity error is used
    far = 6 * step
    assert first_u(quantized, far, count) == pytest.approx(first_u(design, far, count))
    # at rest within one count the estimate is frozen; two counts off it integrates
    law = SlidingModeController(quantized, hierarchy=False)
    w0 = quantized.axes[0].load_estimate.w0
    law(0.0, np.array([step, 0.0]), zeros, zeros, zeros, zeros)
    assert law.load_estimate[0] == w0
    law(0.0, np.array([step, 0.0]), np.array([2 * count, 0.0]), zeros, zeros, zeros)
    assert law.load_estimate[0] != w0
