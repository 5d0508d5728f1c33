"""The velocity observer of the layer law on a quantized position (docs/method.md §9.15)."""

import json
import math

import numpy as np
import pytest

from smcid._common.errors import DataError, DesignInfeasibleError
from smcid.smc_design.design._gains_json import gains_from_dict
from smcid.smc_design.design._observer import (
    COUNT_FRICTION_SHARE,
    _count_force,
    design_observer,
    loop_radius,
    observer_matrices,
    s_error_bound,
)

#: A slide: 10 N per A, J 3.2 kg, B 18 N·s/m, 1 kHz.
K, J, B, TS = 10.0, 3.2, 18.0, 1e-3


def _simulate(omega, forces, step, c, seed=0):
    """The nominal plant under a random input and the force sequence ``forces`` (N), read
    through an encoder of ``step``; returns the observer's and the true s."""
    A, b, L = observer_matrices(K, J, B, TS, omega)
    rng = np.random.default_rng(seed)
    x = np.zeros(2)
    xh = np.zeros(3)
    s_true, s_hat = [], []
    for n, force in enumerate(forces):
        u = 0.3 * math.sin(2 * math.pi * 3 * n * TS) + 0.05 * rng.standard_normal()
        x = A[:2, :2] @ x + b[:2] * (u - force / K)
        y = np.round(x[0] / step) * step if step else x[0]
        prior = A @ xh + b * u
        xh = prior + L * (y - prior[0])
        s_true.append(c * x[0] + x[1])
        s_hat.append(c * xh[0] + xh[1])
    return np.array(s_true), np.array(s_hat), xh


def test_the_posterior_error_poles_are_where_the_bandwidth_puts_them():
    for omega in (50.0, 200.0, 800.0):
        A, _, L = observer_matrices(K, J, B, TS, omega)
        poles = np.linalg.eigvals((np.eye(3) - np.outer(L, [1.0, 0.0, 0.0])) @ A)
        assert np.allclose(poles, math.exp(-omega * TS), atol=2e-4)


def test_a_constant_force_is_estimated_and_the_state_followed_exactly():
    force = 3.0
    s_true, s_hat, xh = _simulate(200.0, np.full(4000, force), step=0.0, c=20.0)
    assert xh[2] == pytest.approx(force / K, rel=1e-9)
    assert np.max(np.abs(s_hat[-1000:] - s_true[-1000:])) < 1e-12


@pytest.mark.parametrize("omega", [60.0, 200.0, 600.0])
def test_the_error_bound_holds_and_is_not_loose(omega):
    """A force jumping anywhere in [-10, 10] N and a 1e-5 m encoder: the estimated s stays
    within the bound (after the start), and the worst case reaches a fair share of it."""
    rng = np.random.default_rng(3)
    forces = rng.choice([-10.0, 10.0], 20_000) * rng.uniform(0.5, 1.0, 20_000)
    step, c = 1e-5, 20.0
    s_true, s_hat, _ = _simulate(omega, forces, step, c)
    bound = s_error_bound(K, J, B, TS, omega, c=c, f_span=20.0, step=step)
    error = np.max(np.abs(s_hat - s_true)[2000:])
    assert error <= bound
    assert error >= 0.2 * bound


def test_the_bound_trades_the_force_against_the_rounding():
    """A faster observer follows the force better and passes more rounding: with a coarse
    encoder the bound has its minimum at a lower bandwidth than with a fine one."""
    omegas = np.geomspace(20.0, 2000.0, 40)

    def best(step):
        bounds = [s_error_bound(K, J, B, TS, w, c=20.0, f_span=20.0, step=step) for w in omegas]
        return omegas[int(np.argmin(bounds))]

    assert best(1e-4) < best(1e-6)


def _design(**overrides):
    args = dict(
        name="slide", k=K, j_range=(3.2, 6.4), b_range=(17.85, 18.15), B=B, ts_s=TS, c=20.0,
        gain=208.0, alpha=-1.6, ki=47_000.0, f_span=20.0, step=1e-5, friction=4.0, u_limit=5.0,
    )  # fmt: skip
    args.update(overrides)
    return design_observer(**args), args


def test_one_count_moves_the_force_by_at_most_half_the_friction():
    observer, _ = _design()
    omega = 2 * math.pi * observer.bandwidth_hz
    Jm = math.sqrt(3.2 * 6.4)
    assert observer.J == pytest.approx(Jm)
    count = _count_force(K, Jm, B, TS, omega, 20.0, 208.0, 1e-5)
    assert count <= COUNT_FRICTION_SHARE * 4.0
    # one grid point faster breaks the rule: the bandwidth is the largest that keeps it
    assert _count_force(K, Jm, B, TS, omega * 1.07, 20.0, 208.0, 1e-5) > COUNT_FRICTION_SHARE * 4.0
    # the loop at rest is stable at every corner of the box
    for j in (3.2, 4.5, 6.4):
        radius = loop_radius(K, (Jm, B), (j, B), TS, omega, c=20.0, gain=208.0, alpha=-1.6,
                             ki=47_000.0)  # fmt: skip
        assert radius < 1.0


def test_without_friction_the_bandwidth_minimises_the_band():
    observer, _ = _design(friction=0.0)
    with_friction, _ = _design()
    assert observer.bandwidth_hz > with_friction.bandwidth_hz
    assert observer.s_error < with_friction.s_error


def test_no_observer_that_keeps_the_loop_stable_is_infeasible():
    with pytest.raises(DesignInfeasibleError, match="no velocity observer keeps the layer's loop"):
        _design(ki=5e8)


@pytest.fixture(scope="module")
def observed_gains():
    from tests.smc_design.slide import slide_design

    return slide_design()[2]


def test_gains_json_round_trip_and_the_claimed_band(observed_gains):
    axis = observed_gains.axes[0]
    observer = axis.velocity_observer
    assert axis.existence_band == pytest.approx(axis.boundary_layer.phi + observer.s_error)
    data = json.loads(json.dumps(observed_gains.to_dict()))
    assert gains_from_dict(data).axes[0].velocity_observer == observer
    bad = json.loads(json.dumps(data))
    bad["axes"][0]["velocity_observer"]["s_error"] = 0.0
    with pytest.raises(DataError, match="s_error"):
        gains_from_dict(bad)
    bad["axes"][0]["velocity_observer"]["s_eror"] = 1.0
    with pytest.raises(DataError, match=r"unknown key.*'s_eror'"):
        gains_from_dict(bad)
