"""Disturbance envelope of Eq. 6: analytic plants, the J/B widening, and the SCARA payload range."""

from types import SimpleNamespace

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify._model import IdentifiedModel
from smcid.smc_design.design._envelope import (
    disturbance_envelope,
    payload_grid,
    with_friction_reversal,
)
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._trajectory import paper_trajectory
from smcid.smc_design.workflows._experiments import true_model


def _sine(amplitude=0.5, duration=1.0):
    def sample(t):
        w = 2.0 * np.pi * np.asarray(t, dtype=float) / duration
        a = 2.0 * np.pi / duration
        return SimpleNamespace(
            q=np.array([amplitude * np.sin(w)]),
            dq=np.array([amplitude * a * np.cos(w)]),
            ddq=np.array([-amplitude * a**2 * np.sin(w)]),
        )

    return SimpleNamespace(name="sine", duration_s=duration, sample=sample)


class LinearAxis:
    """One axis J q'' + B q' + G + K q = k u (a load G plus a spring K), optionally with payload."""

    def __init__(self, *, J, B, k, G, K=0.0):
        self.J, self.B, self.k, self.G, self.K = J, B, k, G, K

    def input_for(self, q, dq, ddq):
        return (self.J * ddq + self.B * dq + self.G + self.K * q) / self.k

    def forward_dynamics(self, q, dq, u):
        return (self.k * u - self.B * dq - self.G - self.K * q) / self.J


def test_exact_model_gives_the_load_alone(axis_model):
    model = IdentifiedModel(axes=(axis_model("a", 2.0, 5.0, k=4.0),))
    env = disturbance_envelope(
        lambda m: LinearAxis(J=2.0, B=5.0, k=4.0, G=-3.0 - m), model, _sine(),
        payload_range_kg=(0.0, 2.0), n_payloads=3, error_allowance=0.0,
    )  # fmt: skip
    axis = env.axis("a")
    assert axis.F_min == pytest.approx(-5.0, abs=1e-12)
    assert axis.F_max == pytest.approx(-3.0, abs=1e-12)
    assert axis.uncertainty_widening == (0.0, 0.0)
    assert axis.dF_de_max == pytest.approx(0.0, abs=1e-6)
    assert axis.input_response_max == pytest.approx(4.0 / 2.0)
    assert env.payloads_kg == (0.0, 1.0, 2.0)
    assert axis.F_series.shape == (3, env.t_s.size)
    assert (axis.F_rest_min, axis.F_rest_max) == pytest.approx((-5.0, -3.0), abs=1e-12)


def test_uncertainty_box_widens_by_sigma_times_motion(axis_model):
    sigma_j, sigma_b = 0.01, 0.2
    model = IdentifiedModel(axes=(axis_model("a", 2.0, 5.0, J_stderr=sigma_j, B_stderr=sigma_b),))
    traj = _sine(amplitude=0.5)
    env = disturbance_envelope(
        lambda m: LinearAxis(J=2.0, B=5.0, k=1.0, G=0.0), model, traj, error_allowance=0.0,
        n_payloads=2,
    )  # fmt: skip
    t = env.t_s
    s = traj.sample(t)
    spread = 3 * sigma_j * np.abs(s.ddq[0]) + 3 * sigma_b * np.abs(s.dq[0])
    axis = env.axis("a")
    assert axis.F_max == pytest.approx(spread.max(), rel=1e-12)
    assert axis.F_min == pytest.approx(-spread.max(), rel=1e-12)
    assert axis.uncertainty_widening[0] == pytest.approx(spread.max(), rel=1e-12)


def test_allowance_is_a_fraction_of_the_span_and_spring_sets_slope(axis_model):
    model = IdentifiedModel(axes=(axis_model("a", 2.0, 5.0, k=2.0),))
    env = disturbance_envelope(
        lambda m: LinearAxis(J=2.0, B=5.0, k=2.0, G=0.0, K=3.0), model, _sine(amplitude=0.5),
        error_allowance=0.1, n_payloads=2,
    )  # fmt: skip
    axis = env.axis("a")
    # F = K q in [-1.5, 1.5] (span 3), widened by 0.1 * 3 each side; dF/dq = K
    assert axis.F_min_nominal == pytest.approx(-1.5, rel=1e-9)
    assert axis.allowance == pytest.approx(0.3, rel=1e-9)
    assert axis.F_max == pytest.approx(1.8, rel=1e-9)
    assert axis.dF_de_max == pytest.approx(3.0, rel=1e-6)
    # at rest the spring still acts at every pose of the move, unwidened: [-1.5, 1.5]
    assert (axis.F_rest_min, axis.F_rest_max) == pytest.approx((-1.5, 1.5), rel=1e-9)


def test_rest_part_has_no_motion_terms_and_no_uncertainty_widening(axis_model):
    """Damping, inertia and the J/B box multiply zero at rest: only the load G remains."""
    model = IdentifiedModel(axes=(axis_model("a", 2.0, 5.0, J_stderr=0.1, B_stderr=0.5),))
    env = disturbance_envelope(
        lambda m: LinearAxis(J=2.4, B=7.0, k=1.0, G=1.0 + m), model, _sine(),
        payload_range_kg=(0.0, 3.0), n_payloads=2,
    )  # fmt: skip
    axis = env.axis("a")
    assert (axis.F_rest_min, axis.F_rest_max) == pytest.approx((1.0, 4.0), abs=1e-12)
    assert axis.F_min < axis.F_rest_min and axis.F_max > axis.F_rest_max


@pytest.fixture(scope="module")
def scara_envelope(scara_params):
    params = scara_params
    traj = paper_trajectory("paper-sim", params)
    model = true_model(ScaraModel(params), traj.start)  # exactly known: no stderrs
    return params, model, disturbance_envelope(params, model, traj, error_allowance=0.0)


def test_scara_axis3_envelope_spans_the_payload_gravity(scara_envelope):
    params, _, env = scara_envelope
    g = params.gravity_m_s2
    m34 = params.link_mass_kg[2] + params.link_mass_kg[3]
    axis3 = env.axis("axis3")
    # at rest (both ends of the move) F3 is gravity only: G3 = -g (m3 + m4 + payload)
    assert axis3.F_max >= -g * m34 - 1e-9
    assert axis3.F_min <= -g * (m34 + 8.0) + 1e-9
    assert axis3.F_series[0, 0] == pytest.approx(-g * m34, rel=1e-9)
    assert axis3.F_series[-1, 0] == pytest.approx(-g * (m34 + 8.0), rel=1e-9)
    assert axis3.F_rest_max == pytest.approx(-g * m34, rel=1e-9)
    assert axis3.F_rest_min == pytest.approx(-g * (m34 + 8.0), rel=1e-9)
    for name in ("axis1", "axis2", "axis4"):  # horizontal joints carry no weight at rest
        assert env.axis(name).F_rest_min == env.axis(name).F_rest_max == 0.0


def test_scara_own_inertia_range_holds_the_payload(scara_envelope):
    _, model, env = scara_envelope
    # H33 = m3 + m4 + payload: the quill's inertia grows by exactly the payload
    j3 = model.axis("axis3").J
    assert env.axis("axis3").J_true_range == pytest.approx((j3, j3 + 8.0), rel=1e-12)
    j4 = model.axis("axis4").J
    assert env.axis("axis4").J_true_range == pytest.approx((j4, j4), rel=1e-12)
    low, high = env.axis("axis1").J_true_range
    # at the start (tool at x, y = 250, 100 mm) the payload alone adds m r² to H11
    j1 = model.axis("axis1").J
    assert low <= j1 < j1 + 8.0 * (0.25**2 + 0.1**2) - 1e-9 <= high


def test_per_unit_model_scales_the_inertia_range(scara_envelope, axis_model):
    params, model, env = scara_envelope
    per_volt = IdentifiedModel(
        axes=tuple(axis_model(a.name, a.J / a.k, a.B / a.k) for a in model.axes)
    )
    again = disturbance_envelope(params, per_volt, paper_trajectory("paper-sim", params),
                                 error_allowance=0.0, n_payloads=2)  # fmt: skip
    for ax in model.axes:
        expected = tuple(v / ax.k for v in env.axis(ax.name).J_true_range)
        assert again.axis(ax.name).J_true_range == pytest.approx(expected, rel=1e-12)
        assert again.axis(ax.name).F_min == pytest.approx(env.axis(ax.name).F_min / ax.k)


def test_scara_coupling_never_makes_an_axis_react_slower_than_its_own_inertia(scara_envelope):
    # (M^-1)_ii >= 1/M_ii for a positive definite M: coupling only speeds an axis up
    _, model, env = scara_envelope
    for name in ("axis1", "axis2", "axis4"):
        ax = model.axis(name)
        assert env.axis(name).input_response_max >= ax.k / ax.J * (1 - 1e-9)
    axis3 = model.axis("axis3")
    assert env.axis("axis3").input_response_max == pytest.approx(axis3.k / axis3.J, rel=1e-6)
    # the quill is decoupled (H3j = 0); the arm joints drive each other
    row3 = env.axis("axis3").input_coupling
    assert row3[2] == env.axis("axis3").input_response_max
    assert row3[0] == row3[1] == row3[3] == 0.0
    assert env.axis("axis1").input_coupling[1] > 0.0


def test_envelope_summary_is_json_safe(scara_envelope):
    _, _, env = scara_envelope
    data = env.to_dict()
    assert data["payloads_kg"] == list(payload_grid((0.0, 8.0), 5))
    assert [a["name"] for a in data["axes"]] == ["axis1", "axis2", "axis3", "axis4"]
    assert all(isinstance(v, float) for a in data["axes"] for v in (a["F_min"], a["F_max"]))


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"payload_range_kg": (3.0, 1.0)}, r"payload_range_kg=\(3.0, 1.0\) must satisfy"),
        ({"n_payloads": 1}, r"n_payloads=1 must be >= 2"),
        ({"ts_s": 0.0}, r"ts_s=0.0 must be > 0"),
        ({"error_allowance": -0.1}, r"error_allowance=-0.1 must be >= 0"),
    ],
)
def test_bad_options_raise(kwargs, pattern, axis_model):
    model = IdentifiedModel(axes=(axis_model("a", 2.0, 5.0),))
    with pytest.raises(DataError, match=pattern):
        disturbance_envelope(lambda m: LinearAxis(J=2.0, B=5.0, k=1.0, G=0.0), model, _sine(),
                             **kwargs)  # fmt: skip


def test_axis_count_must_match_the_trajectory(axis_model):
    model = IdentifiedModel(axes=(axis_model("a", 2.0, 5.0), axis_model("b", 1.0, 5.0)))
    with pytest.raises(DataError, match=r"the model has 2 axes but the trajectory has 1"):
        disturbance_envelope(lambda m: LinearAxis(J=2.0, B=5.0, k=1.0, G=0.0), model, _sine())


def test_several_moves_are_covered_together(axis_model):
    """Two sines: the union of their envelopes, their rates and their start conditions."""
    model = IdentifiedModel(axes=(axis_model("a", 2.0, 5.0, k=4.0),))

    def plant(m):
        return LinearAxis(J=2.0, B=5.0, k=4.0, G=-3.0 - m, K=10.0)

    slow, fast = _sine(0.5, 1.0), _sine(0.2, 0.25)
    fast.name = "fast"
    kw = {"payload_range_kg": (0.0, 2.0), "n_payloads": 3}
    parts = [disturbance_envelope(plant, model, move, **kw).axis("a") for move in (slow, fast)]
    both = disturbance_envelope(plant, model, [slow, fast], **kw)
    union = both.axis("a")
    assert both.moves == ("sine", "fast") and both.trajectory_name == "sine+fast"
    assert union.F_min_nominal == min(p.F_min_nominal for p in parts)
    assert union.F_max_nominal == max(p.F_max_nominal for p in parts)
    assert union.F_min <= min(p.F_min for p in parts) and union.F_max >= max(p.F_max for p in parts)
    assert np.max(np.abs(union.ddqd)) == max(np.max(np.abs(p.ddqd)) for p in parts)
    assert union.F_series.shape == (3, parts[0].dqd.size + parts[1].dqd.size)
    assert np.all(np.diff(both.t_s) > 0)
    # each move's start: the at-rest load at its first pose (sin 0 = 0) for every payload
    expected = [(-3.0 - m, 2.0) for m in (0, 1, 2)] * 2
    assert np.asarray(union.start_states) == pytest.approx(np.asarray(expected))
    with pytest.raises(DataError, match="trajectory is an empty sequence"):
        disturbance_envelope(plant, model, [], **kw)


def test_friction_reversal_takes_either_sign_where_the_move_is_slow(axis_model):
    """A move that stops: where |dq_d| < the speed, Coulomb friction may have either sign."""
    model = IdentifiedModel(axes=(axis_model("a", 2.0, 5.0, k=4.0),))
    fc, veps = 0.4, 1e-3

    class Coulomb(LinearAxis):
        def input_for(self, q, dq, ddq):
            return super().input_for(q, dq, ddq) + fc * np.tanh(dq / veps) / self.k

    env = disturbance_envelope(
        lambda m: Coulomb(J=2.0, B=5.0, k=4.0, G=-3.0), model, _sine(), error_allowance=0.1
    )
    axis = env.axis("a")
    # along the reference: -3 -+ Fc, the sign following dq_d
    assert (axis.F_min_nominal, axis.F_max_nominal) == pytest.approx((-3.4, -2.6), abs=1e-3)
    wide = with_friction_reversal(
        env, coulomb=[fc], smoothing_velocity=[veps], reversal_speed=[0.5]
    )
    widened = wide.axis("a")
    assert (widened.F_min_nominal, widened.F_max_nominal) == pytest.approx((-3.4, -2.6), abs=1e-3)
    # where dq_d ~ 0 the reference friction is ~0 and either sign is now taken: still ±Fc; the
    # pads (J/B box, allowance) carry over unchanged and the at-rest part is untouched
    assert axis.F_min_nominal - axis.F_min == pytest.approx(widened.F_min_nominal - widened.F_min)
    assert widened.reversal_speed == 0.5 and axis.reversal_speed is None
    assert (widened.F_rest_min, widened.F_rest_max) == (axis.F_rest_min, axis.F_rest_max)

    # a move that creeps at +0.01 rad/s (above v_eps): friction +Fc along it, either sign now
    def creep(t):
        t = np.asarray(t, dtype=float)
        return SimpleNamespace(q=np.array([0.01 * t]), dq=np.full((1, t.size), 0.01),
                               ddq=np.zeros((1, t.size)))  # fmt: skip

    move = SimpleNamespace(name="creep", duration_s=1.0, sample=creep)
    env = disturbance_envelope(lambda m: Coulomb(J=2.0, B=5.0, k=4.0, G=-3.0), model, move)
    before = env.axis("a")
    assert before.F_min_nominal == pytest.approx(-3.0 + fc, abs=1e-6)
    after = with_friction_reversal(
        env, coulomb=[fc], smoothing_velocity=[veps], reversal_speed=[0.02]
    ).axis("a")
    assert after.F_min_nominal == pytest.approx(-3.0 - fc, abs=1e-6)
    assert after.F_max_nominal == pytest.approx(before.F_max_nominal)
    slower = with_friction_reversal(
        env, coulomb=[fc], smoothing_velocity=[veps], reversal_speed=[0.005]
    ).axis("a")
    assert slower.F_min_nominal == before.F_min_nominal  # 0.01 rad/s is above that speed


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"coulomb": [1.0, 2.0]}, r"coulomb=\[1.0, 2.0\] must be 1 finite values >= 0"),
        ({"reversal_speed": [-1.0]}, r"reversal_speed=\[-1.0\] must be 1 finite"),
        ({"smoothing_velocity": [0.0]}, r"smoothing_velocity=\[0.0\] must be > 0"),
    ],
)
def test_friction_reversal_rejects_bad_arguments(kwargs, pattern, axis_model):
    model = IdentifiedModel(axes=(axis_model("a", 2.0, 5.0, k=4.0),))
    env = disturbance_envelope(lambda m: LinearAxis(J=2.0, B=5.0, k=4.0, G=0.0), model, _sine())
    args = {"coulomb": [0.1], "smoothing_velocity": [1e-3], "reversal_speed": [0.1]} | kwargs
    with pytest.raises(DataError, match=pattern):
        with_friction_reversal(env, **args)
