"""The moves and disturbances of a validation on a described plant."""

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.evaluation._plant_scenarios import (
    STROKE_SHARE,
    WorstCaseDisturbance,
    plant_moves,
    random_walk_disturbance,
    stroke_for,
)
from smcid.smc_design.plant._description import PlantAxis, PlantDescription


def _peaks(trajectory, index):
    t = np.arange(0.0, trajectory.duration_s, 1e-4)
    sample = trajectory.sample(t)
    return sample, np.max(np.abs(sample.dq[index])), np.max(np.abs(sample.ddq[index]))


def test_free_axes_reach_their_rates_both_ways_and_return(two_axis):
    _, plant, _ = two_axis
    free = PlantDescription(tuple(PlantAxis(a.name, a.linear, -1, 1, a.qd_max, a.qdd_max)
                                  for a in plant.axes))  # fmt: skip
    moves = plant_moves(free)
    assert moves.name == "plant-moves" and "arm" in moves.description
    for i, axis in enumerate(free.axes):
        sample, velocity, acceleration = _peaks(moves, i)
        assert velocity == pytest.approx(axis.qd_max, rel=1e-3)
        assert acceleration == pytest.approx(axis.qdd_max, rel=1e-3)
        assert sample.dq[i].min() < 0 < sample.dq[i].max()
        assert moves.sample(moves.duration_s).q[i] == pytest.approx(0.0, abs=1e-12)


def test_a_range_shortens_the_stroke_and_keeps_the_rates_below_their_limits(two_axis):
    _, plant, _ = two_axis
    moves = plant_moves(plant)
    for i, axis in enumerate(plant.axes):
        sample, velocity, acceleration = _peaks(moves, i)
        low, high = axis.range
        assert low < sample.q[i].min() and sample.q[i].max() < high
        assert sample.q[i].max() - sample.q[i].min() <= STROKE_SHARE * (high - low) + 1e-12
        assert velocity <= axis.qd_max * (1 + 1e-9) and acceleration <= axis.qdd_max * (1 + 1e-9)
        # one of the two limits is reached
        assert max(velocity / axis.qd_max, acceleration / axis.qdd_max) == pytest.approx(1, 1e-3)
    assert stroke_for(1.0, 1.0, 0.1).distance == pytest.approx(0.08)


def test_the_worst_case_pushes_against_s():
    worst = WorstCaseDisturbance([-1.0, 2.0], [3.0, 5.0], [10.0, 1.0])
    q = np.array([[0.1, -0.1], [-0.1, 0.0]])
    dq = np.array([[0.0, 0.0], [0.0, 0.5]])
    F = worst(0.0, q, dq, np.zeros(2), np.zeros(2))
    np.testing.assert_array_equal(F, [[-1.0, 5.0], [3.0, 2.0]])


def test_random_walks_stay_inside_and_cross_the_range():
    walk = random_walk_disturbance([-1.0, 4.0], [3.0, 4.0], n_samples=5000, ts_s=1e-3,
                                   seeds=[1, 2])  # fmt: skip
    values = walk.values
    assert values.shape == (2, 2, 5000)
    assert values[:, 0].min() >= -1.0 and values[:, 0].max() <= 3.0
    assert values[:, 0].min() < -0.8 and values[:, 0].max() > 2.8  # both ends are visited
    np.testing.assert_array_equal(values[:, 1], 4.0)  # a range of zero width
    assert not np.allclose(values[0, 0], values[1, 0])
    again = random_walk_disturbance([-1.0, 4.0], [3.0, 4.0], n_samples=5000, ts_s=1e-3,
                                    seeds=[1, 2])  # fmt: skip
    np.testing.assert_array_equal(again.values, values)
    np.testing.assert_array_equal(walk(0.002, None, None, None, None), values[:, :, 2])
    with pytest.raises(DataError, match=r"must pair up, min <= max"):
        random_walk_disturbance([1.0], [0.0], n_samples=10, ts_s=1e-3, seeds=[0])
