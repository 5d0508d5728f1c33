"""ParameterEstimate: the one type for J, B, Fc, offset and their standard errors."""

import dataclasses

import pytest

from smcid._common.errors import DataError
from smcid._common.jsonio import Fields
from smcid.identify._parameters import ParameterEstimate


def test_round_trip_through_json_fields():
    estimate = ParameterEstimate(J=0.2, B=1.3, Fc=0.3, offset=-0.05, J_stderr=1e-3, B_stderr=None)
    back = ParameterEstimate.from_fields(Fields(estimate.to_dict(), "m"))
    assert back == estimate
    assert estimate.tau_s == pytest.approx(0.2 / 1.3)
    assert estimate.relative_stderr("J") == pytest.approx(5e-3)
    assert estimate.relative_stderr("B") is None


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"J": 0.0, "B": 1.0}, "J=0.0 must be > 0"),
        ({"J": 1.0, "B": -1.0}, "B=-1.0 must be > 0"),
        ({"J": 1.0, "B": 1.0, "J_stderr": -1.0}, "J_stderr=-1.0 must be >= 0"),
    ],
)
def test_impossible_values_are_refused(entry, message):
    with pytest.raises(DataError, match=message):
        ParameterEstimate.from_fields(Fields(entry, "m"), names=("J", "B"))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"J": float("nan")}, "axis 'a1': the estimate J=nan is not finite"),
        ({"offset": float("inf")}, "axis 'a1': the estimate offset=inf is not finite"),
        ({"B_stderr": float("inf")}, "axis 'a1': the standard error B_stderr=inf is not finite"),
    ],
)
def test_a_non_finite_estimate_is_refused(changes, message):
    estimate = ParameterEstimate(J=0.2, B=1.3, J_stderr=1e-3, B_stderr=None)
    estimate.check_finite("a1")  # finite values and a null stderr pass
    with pytest.raises(DataError, match=f"^{message}$"):
        dataclasses.replace(estimate, **changes).check_finite("a1")


def test_the_view_reads_the_estimate():
    from smcid.identify._parameters import ParameterView

    class Holder(ParameterView):
        def __init__(self, parameters):
            self.parameters = parameters

    estimate = ParameterEstimate(J=0.2, B=0.8, Fc=0.1, offset=-0.3, Fc_stderr=0.01)
    holder = Holder(estimate)
    assert (holder.J, holder.B, holder.Fc, holder.offset) == (0.2, 0.8, 0.1, -0.3)
    assert (holder.Fc_stderr, holder.J_stderr, holder.tau_s) == (0.01, None, 0.25)
    with pytest.raises(AttributeError):
        holder.J = 1.0
