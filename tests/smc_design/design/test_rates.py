"""A move against the rates a design's band was computed for: the replay check."""

from dataclasses import replace

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.design._rates import (
    rate_exceedances,
    trajectory_exceedances,
    trajectory_rates,
)
from smcid.smc_design.plant._kinematics import Pose
from smcid.smc_design.plant._trajectory import cartesian_line, paper_trajectory


def _paper_sim_times(params, speedup):
    start = Pose.from_mm_deg(250.0, 100.0, 20.0, 40.0)
    end = Pose.from_mm_deg(250.0, -100.0, 200.0, -40.0)
    return cartesian_line(params, start, end, 1.0 / speedup, name=f"paper-sim-{speedup:g}x")


def test_the_design_move_meets_its_own_record(scara, scara_params):
    _, _, design = scara
    move = paper_trajectory("paper-sim", scara_params)
    dqd, ddqd = trajectory_rates(move, 4)
    for axis, v, a in zip(design.axes, dqd, ddqd, strict=True):
        assert axis.band_rates.dqd_max == pytest.approx(v, rel=1e-12)
        assert axis.band_rates.ddqd_max == pytest.approx(a, rel=1e-12)
        assert axis.band_rates.trajectories == ("paper-sim",)
    assert rate_exceedances(design, move) == ()


def test_a_3x_faster_move_exceeds_speed_and_acceleration_on_every_axis(scara, scara_params):
    _, _, design = scara
    fast = _paper_sim_times(scara_params, 3.0)
    found = rate_exceedances(design, fast, position_units=("rad", "rad", "m", "rad"))
    assert [(f.axis, f.rate) for f in found] == [
        (a, r) for a in ("axis1", "axis2", "axis3", "axis4") for r in ("dqd_max", "ddqd_max")
    ]
    for f in found:
        factor = f.value / f.limit
        assert factor == pytest.approx(3.0 if f.rate == "dqd_max" else 9.0, rel=1e-3)  # grid
    first = found[0].message
    assert first.startswith("axis1: |dq_d| reaches 4.51") and "rad/s on paper-sim-3x" in first
    assert first.endswith("the sampled-data band was computed for (3.00x)")
    assert "m/s^2 on" in found[5].message  # axis 3's acceleration
    assert found[0].to_dict()["message"] == first


def test_paper_exp_exceeds_paper_sim_gains_on_axis_2(scara, scara_params):
    _, _, design = scara
    found = rate_exceedances(design, paper_trajectory("paper-exp", scara_params))
    assert {(f.axis, f.rate) for f in found} >= {("axis2", "dqd_max"), ("axis2", "ddqd_max")}
    speed = next(f for f in found if (f.axis, f.rate) == ("axis2", "dqd_max"))
    assert speed.value / speed.limit == pytest.approx(1.60, abs=0.01)


def test_errors_above_e_max_and_older_files_without_rates(scara):
    _, _, design = scara
    limits = np.array([a.band_rates.e_max for a in design.axes])
    found = rate_exceedances(design, None, max_error=limits * [0.5, 2.0, 1.0, 0.1], source="run")
    assert [(f.axis, f.rate) for f in found] == [("axis2", "e_max")]
    assert found[0].message.startswith("axis2: |e| reaches") and " on run, " in found[0].message
    older = replace(design, axes=tuple(replace(a, band_rates=None) for a in design.axes))
    assert rate_exceedances(older, None, max_error=limits * 10) == ()


def test_named_moves_of_the_robot_are_checked_with_its_units(scara, scara_params):
    _, _, design = scara
    found = trajectory_exceedances(design, ["paper-sim", "paper-exp"], params=scara_params)
    move = paper_trajectory("paper-exp", scara_params)
    units = ("rad", "rad", "m", "rad")  # the robot's axis 3 is linear
    assert found == rate_exceedances(design, move, position_units=units)
    assert found and all(f.source == "paper-exp" for f in found)
    assert trajectory_exceedances(design, []) == ()
    some = replace(design, axes=design.axes[:2])
    with pytest.raises(DataError, match=r"the trajectory has 4 axes; the gains have 2"):
        trajectory_exceedances(some, ["paper-exp"])
