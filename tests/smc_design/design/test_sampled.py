"""Sampled-data facts of a held input: against the exact recurrences they summarise."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from smcid.smc_design.design import _sampled as sampled

K, J, B, TS = 2.0, 0.5, 10.0, 1e-3


def test_held_response_is_the_exact_zoh_step_of_the_velocity():
    a, g = sampled.held_response(K, J, B, TS)
    step = expm(np.array([[-B / J, K / J], [0.0, 0.0]]) * TS)
    assert a == pytest.approx(step[0, 0], rel=1e-12) and g == pytest.approx(step[0, 1], rel=1e-12)


def test_relay_cycle_amplitude_matches_the_recurrence():
    a, g = sampled.held_response(K, J, B, TS)
    s, magnitude = 0.3, 0.7
    for _ in range(2000):
        s = a * s - g * magnitude * np.sign(s)
    amplitude = sampled.relay_amplitude(K, J, (B,), TS) * magnitude
    assert abs(s) == pytest.approx(amplitude, rel=1e-9)


def test_stable_and_deadbeat_gains_put_the_pole_at_minus_one_and_zero():
    a, g = sampled.held_response(K, J, B, TS)
    assert a - g * sampled.stable_gain_limit(K, J, (B,), TS) == pytest.approx(-1.0)
    assert a - g * sampled.deadbeat_gain(K, J, (B,), TS) == pytest.approx(0.0, abs=1e-12)
    # the worst case over a B range is its smallest gain
    both = sampled.deadbeat_gain(K, J, (B, 3 * B), TS)
    assert both == min(sampled.deadbeat_gain(K, J, (b,), TS) for b in (B, 3 * B))


def test_integrator_poles_are_the_eigenvalues_of_the_s_w_loop():
    a, g = sampled.held_response(K, J, B, TS)
    gain, ki = 100.0, 5000.0
    loop = np.array([[a - g * gain, g], [-ki * TS, 1.0]])
    poles = sampled.integrator_poles(K, J, B, TS, gain=gain, ki=ki)
    assert sorted(poles, key=lambda z: (z.real, z.imag)) == pytest.approx(
        sorted(np.linalg.eigvals(loop), key=lambda z: (z.real, z.imag))
    )


def test_damping_ratio_of_a_continuous_pole_mapped_to_z():
    zeta, omega = 0.3, 200.0
    lam = complex(-zeta * omega, omega * math.sqrt(1 - zeta**2))
    assert sampled.damping_ratio(np.exp(lam * TS), TS) == pytest.approx(zeta)
    assert sampled.damping_ratio(0.9, TS) == 1.0 and sampled.damping_ratio(-0.5, TS) < 0.3


def test_integrator_gain_is_the_largest_with_the_damping_at_every_corner():
    j_range, b_range, gains = (0.4, 0.8), (8.0, 12.0), (50.0, 150.0)
    ki = sampled.integrator_gain(K, j_range, b_range, TS, gains=gains, damping=0.5)

    def worst(value):
        zetas = [
            sampled.damping_ratio(z, TS)
            for j in np.geomspace(*j_range, 9)
            for b in b_range
            for g in gains
            for z in sampled.integrator_poles(K, j, b, TS, gain=g, ki=value)
        ]
        return min(zetas)

    assert ki > 0 and worst(ki) >= 0.5 and worst(1.01 * ki) < 0.5


def test_start_transient_matches_the_exact_discretised_loop():
    c, alpha, gain, ki = 10.0, -2.0, 40.0, 800.0
    step = expm(np.array([[0, 1, 0], [0, -B / J, K / J], [0, 0, 0]]) * TS)
    x, w, peak = np.zeros(2), 1.0, 0.0
    for _ in range(3000):
        s = c * x[0] + x[1]
        x = step[:2, :2] @ x + step[:2, 2] * (alpha * x[0] + w - gain * s)
        w -= ki * TS * s
        peak = max(peak, abs(x[0]))
    got = sampled.start_transient_peak(K, J, B, TS, c=c, alpha=alpha, gain=gain, ki=ki)
    assert got == pytest.approx(peak, rel=1e-9)


def test_minimax_start_is_the_weighted_centre():
    assert sampled.minimax_start([(1.0, 2.0)]) == 1.0
    assert sampled.minimax_start([(0.0, 1.0), (4.0, 1.0)]) == pytest.approx(2.0)
    # a load twice as sensitive pulls the start twice as close: 2·|0 - w| = 1·|3 - w| at w = 1
    assert sampled.minimax_start([(0.0, 2.0), (3.0, 1.0), (1.5, 1.0)]) == pytest.approx(1.0)
    points = [(-1.0, 3.0), (0.2, 1.0), (2.0, 0.5), (0.5, 2.0)]
    best = sampled.minimax_start(points)

    def cost(w0):
        return max(s * abs(w - w0) for w, s in points)

    grid = np.linspace(-1, 2, 30001)
    assert cost(best) == pytest.approx(min(cost(w) for w in grid), abs=1e-4)
