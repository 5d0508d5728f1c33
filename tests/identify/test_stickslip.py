"""The exact stick-slip kernel against closed-form solutions, its thresholds and energy."""

import itertools
import math

import numpy as np
import pytest

from smcid.identify._friction import FrictionCurve
from smcid.identify._stickslip import (
    KERNEL_SIZE,
    advance,
    kernel_vector,
    simulate_held,
    simulate_held_batch,
)

TS = 1e-3


def _curve(**overrides):
    values = dict(Fc_pos=2.0, Fc_neg=3.0, Fv_pos=4.0, Fv_neg=6.0, offset=0.5)
    values.update(overrides)
    return FrictionCurve(**values)


def test_from_rest_the_motion_is_the_closed_form_exponential():
    J, curve = 0.2, _curve()
    f = 10.0
    q, v = simulate_held(np.full(400, f), kernel_vector(J, curve), ts_s=TS)
    t = np.arange(400) * TS
    vss = (f - curve.offset - curve.Fc_pos) / curve.Fv_pos
    tau = J / curve.Fv_pos
    np.testing.assert_allclose(v, vss * (1 - np.exp(-t / tau)), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(q, vss * (t - tau * (1 - np.exp(-t / tau))), rtol=1e-11, atol=1e-15)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_breakaway_thresholds_are_the_holding_range_of_each_direction(direction):
    curve = _curve(Fs_pos=2.5, Fs_neg=4.0)
    low, high = curve.holding_range()
    vec = kernel_vector(0.1, curve)
    edge = high if direction > 0 else low
    assert advance(0.0, 0.0, edge, vec, TS) == (0.0, 0.0)  # exactly at the limit: held
    beyond = edge + direction * 1e-9
    q, v = advance(0.0, 0.0, beyond, vec, TS)
    assert q * direction > 0 and v * direction > 0
    # Just inside, and anywhere in between, the axis stays exactly at rest.
    for force in np.linspace(low, high, 7):
        assert advance(0.0, 0.0, force, vec, TS) == (0.0, 0.0)


def test_a_coasting_axis_stops_where_the_closed_form_says_and_stays():
    J, curve = 0.05, _curve()
    v0 = 1.5
    q, v = simulate_held(np.full(300, curve.offset), kernel_vector(J, curve), ts_s=TS, v0=v0)
    tau = J / curve.Fv_pos
    vss = -curve.Fc_pos / curve.Fv_pos
    t_stop = tau * math.log1p(-v0 / vss)
    assert 0 < t_stop < 299 * TS and t_stop / TS % 1 > 1e-3  # inside a sample
    stopped = np.arange(300) * TS > t_stop
    assert np.all(v[stopped] == 0.0) and np.all(v[~stopped] > 0.0)
    np.testing.assert_allclose(q[stopped], vss * t_stop + tau * v0, rtol=1e-12)


@pytest.mark.parametrize("v0", [0.8, -0.8])
def test_pure_coulomb_braking_dissipates_the_kinetic_energy_exactly(v0):
    # Fv = 0: constant deceleration; the work of the Coulomb level equals 1/2 J v0^2.
    J, curve = 0.3, _curve(Fv_pos=0.0, Fv_neg=0.0, offset=0.0)
    q, v = simulate_held(np.zeros(1000), kernel_vector(J, curve), ts_s=TS, v0=v0)
    level = curve.Fc_pos if v0 > 0 else curve.Fc_neg
    assert v[-1] == 0.0
    np.testing.assert_allclose(level * abs(q[-1]), 0.5 * J * v0**2, rtol=1e-12)


def test_a_reversal_inside_one_sample_stops_then_breaks_away_the_other_way():
    J, curve = 0.01, _curve()
    v0, f = 0.02, -20.0  # stops within a fraction of the sample, then slips backwards
    q1, v1 = advance(0.0, v0, f, kernel_vector(J, curve), TS)
    # Phase 1: + direction until v = 0; phase 2: - direction from rest.
    tau1, vss1 = J / curve.Fv_pos, (f - curve.offset - curve.Fc_pos) / curve.Fv_pos
    t1 = tau1 * math.log1p(-v0 / vss1)
    q_stop = vss1 * t1 + tau1 * v0
    tau2, vss2 = J / curve.Fv_neg, (f - curve.offset + curve.Fc_neg) / curve.Fv_neg
    rest = TS - t1
    e = math.exp(-rest / tau2)
    np.testing.assert_allclose(v1, vss2 * (1 - e), rtol=1e-12)
    np.testing.assert_allclose(q1, q_stop + vss2 * rest - vss2 * tau2 * (1 - e), rtol=1e-10)


def _stribeck():
    return _curve(Fs_pos=3.0, Fs_neg=4.5, vs=0.02, delta=1.5)


def _refined(force, J, curve, factor, v0=0.0):
    """The same held force on a grid ``factor`` times finer (the same ODE, more RK4 steps)."""
    q, v = simulate_held(np.repeat(force, factor), kernel_vector(J, curve), ts_s=TS / factor, v0=v0)
    return q[::factor], v[::factor]


def test_stribeck_converges_under_step_halving():
    rng = np.random.default_rng(3)
    force = np.repeat(rng.normal(0.5, 6.0, 30), 20)  # held levels with stops and reversals
    J, curve = 0.02, _stribeck()
    q_ref, v_ref = _refined(force, J, curve, 128)
    errors = []
    for factor in (1, 2, 4, 8):
        q, _v = _refined(force, J, curve, factor)
        errors.append(np.max(np.abs(q - q_ref)) / np.max(np.abs(q_ref)))
    assert errors[0] < 2e-5  # of the excursion, at the simulators' own step
    # Each halving gains (more than second order overall: RK4, with events located exactly).
    assert all(a > 2.0 * b for a, b in itertools.pairwise(errors))
    assert errors[0] / errors[-1] > 2.0**7
    rest = v_ref == 0.0
    assert 0.05 < rest.mean() < 0.95  # the test really sticks and slips


def test_stribeck_sticks_exactly_and_breaks_away_above_fs():
    J, curve = 0.02, _stribeck()
    vec = kernel_vector(J, curve)
    low, high = curve.holding_range()
    assert advance(0.0, 0.0, high, vec, TS) == (0.0, 0.0)
    assert advance(0.0, 0.0, low, vec, TS) == (0.0, 0.0)
    _, v = advance(0.0, 0.0, high + 1e-6, vec, TS)
    assert v > 0
    # Above the Coulomb level but below breakaway: a resting axis does not move.
    assert advance(0.0, 0.0, curve.offset + 0.5 * (curve.Fc_pos + 3.0), vec, TS) == (0.0, 0.0)


def test_stribeck_velocity_settles_at_the_curves_balance_without_overshoot():
    J, curve = 0.02, _stribeck()
    f = 8.0
    _q, v = simulate_held(np.full(2000, f), kernel_vector(J, curve), ts_s=TS)
    # The balance f = F(v): the curve's force at the final velocity.
    np.testing.assert_allclose(curve.force(v[-1]), f, rtol=1e-9)
    assert np.all(np.diff(v) >= -1e-12) and np.all(v <= v[-1] + 1e-12)


def test_coulomb_curve_without_stribeck_matches_closed_form_under_any_grid():
    # The closed form is exact: refining the grid changes nothing beyond rounding.
    rng = np.random.default_rng(5)
    force = np.repeat(rng.normal(0.0, 8.0, 40), 15)
    J, curve = 0.05, _curve(Fs_pos=3.5, Fs_neg=3.5)
    q1, v1 = _refined(force, J, curve, 1)
    q8, v8 = _refined(force, J, curve, 8)
    np.testing.assert_allclose(q1, q8, atol=1e-12)
    np.testing.assert_allclose(v1, v8, atol=1e-10)


def test_batch_runs_are_the_single_runs():
    rng = np.random.default_rng(1)
    force = rng.normal(0.0, 6.0, (3, 500))
    curves = [_curve(), _stribeck(), FrictionCurve.coulomb(B=2.0, Fc=1.0)]
    vecs = np.stack([kernel_vector(0.04, c) for c in curves])
    q, v = simulate_held_batch(force, vecs, ts_s=TS, q0=[0.0, 1.0, -1.0], v0=0.1)
    assert q.shape == v.shape == (3, 500)
    for b in range(3):
        qs, vs = simulate_held(force[b], vecs[b], ts_s=TS, q0=[0.0, 1.0, -1.0][b], v0=0.1)
        np.testing.assert_array_equal(q[b], qs)
        np.testing.assert_array_equal(v[b], vs)


def test_kernel_vector_layout_and_bad_inertia():
    vec = kernel_vector(0.5, _stribeck())
    assert vec.shape == (KERNEL_SIZE,)
    np.testing.assert_array_equal(vec, [0.5, 2.0, 3.0, 4.0, 6.0, 0.5, 3.0, 4.5, 0.02, 1.5])
    with pytest.raises(ValueError, match=r"J=0\.0 must be a finite number > 0"):
        kernel_vector(0.0, _curve())
