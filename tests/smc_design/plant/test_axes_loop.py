"""Independent axes under one sampled controller: exact ZOH response, measurement, limits."""

import math

import numpy as np
import pytest

from smcid._common.errors import DataError, SimulationError
from smcid.smc_design.plant._axes_loop import simulate_axes
from smcid.smc_design.plant._axis import AxisPlant
from smcid.smc_design.plant._trajectory import Trajectory, TrajectorySample

TS = 1e-3


def _rest(n_axes, duration_s=0.2):
    """A reference at rest at 0 on every axis."""

    def sampler(t):
        zero = np.zeros((n_axes, t.size))
        return TrajectorySample(zero, zero, zero)

    return Trajectory("rest", duration_s, "at rest", sampler)


class Constant:
    """An open loop: the same input on every sample; records what it was shown."""

    def __init__(self, u):
        self.u, self.seen = np.asarray(u, float), []

    def reset(self, n_batch=None):
        self.seen = []

    def __call__(self, t_s, q, dq, qd, dqd, ddqd):
        self.seen.append((np.array(q), np.array(dq)))
        return np.broadcast_to(self.u, np.shape(q))


def _exact(plant, force, t):
    """J q'' + B q' = force from rest: the closed-form position and velocity."""
    tau = plant.J / plant.B
    v_ss = force / plant.B
    return v_ss * (t - tau * (1.0 - np.exp(-t / tau))), v_ss * (1.0 - np.exp(-t / tau))


def test_held_input_and_disturbance_give_the_exact_response():
    rotary, linear = AxisPlant(J=0.05, B=0.4, k=0.5), AxisPlant(J=5.0, B=20.0, k=20.0)
    load = np.array([0.1, -6.0])
    run = simulate_axes(
        [[rotary, linear]],
        Constant([1.0, 0.5]),
        _rest(2),
        names=("phi", "x"),
        disturbance=lambda t, q, dq, qd, dqd: np.broadcast_to(load, q.shape),
        t_end_s=0.2,
    )
    assert run.q.shape == (1, 2, 201) and run.names == ("phi", "x")
    for i, (plant, u) in enumerate(((rotary, 1.0), (linear, 0.5))):
        q, v = _exact(plant, plant.k * u - load[i], run.t_s)
        np.testing.assert_allclose(run.q[0, i], q, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(run.dq[0, i], v, rtol=1e-10, atol=1e-14)
    np.testing.assert_array_equal(run.F[0, 1], -6.0)
    single = run.run(0)
    assert single.q.shape == (2, 201) and single.error.shape == (2, 201)


def test_batches_carry_one_plant_per_run_and_the_limit_saturates():
    plants = [[AxisPlant(J=J, B=1.0, k=1.0)] for J in (0.1, 0.2, 0.4)]
    run = simulate_axes(plants, Constant([5.0]), _rest(1), names=("a",), u_limit=[2.0])
    assert run.n_batch == 3
    np.testing.assert_array_equal(run.u, 2.0)
    # a lighter axis accelerates faster under the same held input
    assert run.dq[0, 0, 10] > run.dq[1, 0, 10] > run.dq[2, 0, 10] > 0


def test_an_encoder_is_read_and_differenced_as_a_drive_would():
    step = 1e-4
    controller = Constant([1.0])
    run = simulate_axes(
        [[AxisPlant(J=0.05, B=0.4, k=0.5)]], controller, _rest(1), names=("a",),
        quantization=[step], t_end_s=0.05,
    )  # fmt: skip
    q_seen = np.array([q[0, 0] for q, _ in controller.seen])
    dq_seen = np.array([dq[0, 0] for _, dq in controller.seen])
    np.testing.assert_allclose(q_seen, np.round(run.q[0, 0] / step) * step)
    np.testing.assert_allclose(dq_seen[1:], np.diff(q_seen) / TS)
    assert dq_seen[0] == run.dq[0, 0, 0]


def test_stick_slip_friction_of_the_axis_plant_acts():
    """A held input below the breakaway level leaves the axis exactly at rest."""
    sticky = AxisPlant(J=0.05, B=0.4, k=1.0, Fc=0.3, Fs=0.5)
    run = simulate_axes([[sticky]], Constant([0.45]), _rest(1), names=("a",))
    np.testing.assert_array_equal(run.dq, 0.0)


def test_bad_options_and_diverging_runs():
    plant = AxisPlant(J=1.0, B=1.0)
    with pytest.raises(DataError, match=r"plants must be one row of 2 axes \(a, b\) per run"):
        simulate_axes([[plant]], Constant([0.0]), _rest(2), names=("a", "b"))
    with pytest.raises(DataError, match=r"the trajectory has 2 axes, the plant 1"):
        simulate_axes([[plant]], Constant([0.0]), _rest(2), names=("a",))
    with pytest.raises(DataError, match=r"u_limit=\[0.0\] must be > 0 per axis \(or None\)"):
        simulate_axes([[plant]], Constant([0.0]), _rest(1), names=("a",), u_limit=[0.0])
    with pytest.raises(DataError, match=r"quantization has 2 values; give one per axis \(1\)"):
        simulate_axes([[plant]], Constant([0.0]), _rest(1), names=("a",), quantization=[1, 1])
    with pytest.raises(DataError, match=r"ts_s=0.0 must be a finite number > 0"):
        simulate_axes([[plant]], Constant([0.0]), _rest(1), names=("a",), ts_s=0.0)
    with pytest.raises(SimulationError, match=r"the controller's input is not finite at t=0.0000"):
        simulate_axes([[plant]], Constant([math.nan]), _rest(1), names=("a",))

    class Unstable(Constant):
        def __call__(self, t_s, q, dq, qd, dqd, ddqd):
            return 1e3 * np.asarray(dq) + 1.0

    with pytest.raises(SimulationError, match=r"simulation diverged at t=.* run 0 axis 0"):
        simulate_axes([[plant]], Unstable([0.0]), _rest(1, 2.0), names=("a",))
