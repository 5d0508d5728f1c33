"""Per-axis options and output scales (smcid.identify.per_axis, output_scales)."""

import pytest

from smcid._common.errors import DataError
from smcid.identify import AxisColumns, OutputScale, output_scales, per_axis

SPECS = (AxisColumns("a", "u1", "q1"), AxisColumns("b", "u2", "q2"), AxisColumns("c", "u3", "q3"))


def test_an_option_is_given_once_once_per_axis_or_not_at_all():
    assert per_axis("--gain", (), 3) == [None, None, None]
    assert per_axis("--gain", (2.0,), 3) == [2.0, 2.0, 2.0]
    assert per_axis("--gain", (1.0, 2.0, 3.0), 3) == [1.0, 2.0, 3.0]


def test_another_count_names_the_option_and_the_axes():
    with pytest.raises(DataError, match=r"--gain given 2 times for 3 axes in counts: give it once"):
        per_axis("--gain", (1.0, 2.0), 3, " in counts")


def test_one_unit_for_every_axis_is_one_scale():
    output, specs = output_scales(SPECS, ("counts",), (4096.0,), ("deg",))
    assert output == OutputScale("counts", 4096.0, "deg")
    assert specs == SPECS


def test_counts_options_apply_to_the_axes_in_counts_in_their_order():
    output, specs = output_scales(SPECS, ("counts", "m", "counts"), (1000.0, 2000.0))
    assert output is None
    assert [s.output for s in specs] == [
        OutputScale("counts", 1000.0, "rad"),
        OutputScale("m", None, "rad"),
        OutputScale("counts", 2000.0, "rad"),
    ]


def test_counts_per_unit_for_every_axis_when_only_some_are_in_counts_is_an_error():
    with pytest.raises(DataError, match=r"--counts-per-unit given 3 times for 2 axes in counts"):
        output_scales(SPECS, ("counts", "m", "counts"), (1.0, 2.0, 3.0))


@pytest.mark.parametrize(
    ("kind", "unit"), [(None, "rad"), ("position", "rad"), ("velocity", "rad/s")]
)
def test_no_output_unit_is_rad_or_rad_per_s_for_a_velocity_output(kind, unit):
    output, specs = output_scales(SPECS, (), output_kind=kind)
    assert output == OutputScale(unit, None, "rad")
    assert specs == SPECS
