"""Joint ranges: a run's extremes against each joint's limits."""

import numpy as np
import pytest

from smcid._common.errors import DataError, SimulationError
from smcid.smc_design.plant._ranges import (
    AxisTravel,
    check_ranges,
    require_inside,
    travel_report,
)


def test_travel_reports_extremes_margins_and_the_verdict():
    q = np.array([[-0.5, 0.2, 1.0], [0.1, 0.35, 0.2]])
    report = travel_report(q, [[-2.5, 2.5], [0.0, 0.3]], ["shoulder", "quill"])
    shoulder, quill = report.axes
    assert (shoulder.low, shoulder.high) == (-0.5, 1.0)
    assert shoulder.inside and shoulder.margin == pytest.approx(1.5)
    assert shoulder.travel == pytest.approx(1.5) and shoulder.range_span == 5.0
    assert not quill.inside and quill.margin == pytest.approx(-0.05)
    assert not report.inside and report.outside() == (quill,)
    assert report.to_dict()["axes"][1] == {
        "name": "quill", "min": 0.1, "max": 0.35, "range": [0.0, 0.3],
        "margin": pytest.approx(-0.05), "inside": False,
    }  # fmt: skip


def test_a_run_on_the_limits_is_inside():
    assert AxisTravel("a", 0.0, 0.4, 0.0, 0.4).inside


def test_require_inside_names_every_joint_that_left():
    report = travel_report(np.array([[3.0, 0.0], [0.0, 0.5]]), [[-2.5, 2.5], [0, 0.4]], ["a", "b"])
    with pytest.raises(SimulationError, match=r"the move leaves the joint range: a \[0, 3\] of "
                       r"\[-2.5, 2.5\]; b \[0, 0.5\] of \[0, 0.4\]"):  # fmt: skip
        require_inside(report, "the move")
    require_inside(travel_report(np.zeros((1, 3)), [[-1, 1]], ["a"]))


@pytest.mark.parametrize(
    ("ranges", "message"),
    [
        ([[0.0, 1.0]], r"joint_range=\[\[0.0, 1.0\]\] must be 2 pairs"),
        ([[0.0, 1.0], [2.0, 1.0]], r"joint_range\[1\]=\[2.0, 1.0\] must have low < high"),
        ([[0.0, np.inf], [0.0, 1.0]], r"must be 2 pairs \[low, high\] of finite numbers"),
        ("far", r"joint_range='far' must be 2 pairs"),
    ],
)
def test_bad_ranges_are_named(ranges, message):
    with pytest.raises(DataError, match=message):
        check_ranges(ranges, 2)


def test_positions_that_do_not_match_the_axes_are_refused():
    with pytest.raises(DataError, match=r"positions of shape \(3, 4\) do not match 2 axes"):
        travel_report(np.zeros((3, 4)), [[0, 1], [0, 1]], ["a", "b"])
    report = travel_report(np.zeros((1, 2)), [[0, 1]], ["a"])
    with pytest.raises(DataError, match=r"axis 'b' not in the travel report \(\['a'\]\)"):
        report.axis("b")
