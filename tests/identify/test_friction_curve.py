"""FrictionCurve: the general friction form every family is a case of."""

import numpy as np
import pytest

from smcid.identify import FrictionCurve


def test_the_coulomb_case_is_viscous_plus_sign_plus_offset():
    curve = FrictionCurve.coulomb(B=2.0, Fc=0.5, offset=-0.1)
    v = np.array([-3.0, -0.01, 0.0, 0.01, 3.0])
    expected = 2.0 * v + 0.5 * np.sign(v) - 0.1
    expected[2] = -0.1
    np.testing.assert_allclose(curve.force(v), expected, rtol=0, atol=1e-15)
    assert curve.holding_range() == pytest.approx((-0.6, 0.4))


def test_asymmetric_levels_and_slopes_act_by_direction():
    curve = FrictionCurve(Fc_pos=20.1, Fc_neg=20.6, Fv_pos=166.7, Fv_neg=240.4)
    assert curve.force(0.1) == pytest.approx(20.1 + 16.67)
    assert curve.force(-0.1) == pytest.approx(-20.6 - 24.04)


def test_the_stribeck_rise_reaches_the_breakaway_level_at_zero_speed_and_decays():
    curve = FrictionCurve(
        Fc_pos=1.0, Fc_neg=1.0, Fv_pos=0.0, Fv_neg=0.0, Fs_pos=1.5, Fs_neg=1.2, vs=0.01, delta=2.0
    )
    assert curve.force(1e-9) == pytest.approx(1.5)
    assert curve.force(-1e-9) == pytest.approx(-1.2)
    assert curve.force(0.01) == pytest.approx(1.0 + 0.5 * np.exp(-1.0))
    assert curve.force(1.0) == pytest.approx(1.0)
    assert curve.holding_range() == pytest.approx((-1.2, 1.5))


def test_bounds_hold_rest_only_where_the_velocity_range_reaches_zero():
    curve = FrictionCurve(
        Fc_pos=1.0, Fc_neg=1.0, Fv_pos=2.0, Fv_neg=2.0, Fs_pos=1.5, Fs_neg=1.5, vs=0.01
    )
    lo, hi = curve.bounds(-1.0, 1.0)
    assert (lo, hi) == pytest.approx((-3.0, 3.0))
    lo, hi = curve.bounds(0.5, 1.0)
    assert (lo, hi) == pytest.approx((2.0, 3.0))
    lo, hi = curve.bounds(0.0, 0.001)  # the dip's peak at rest is resolved
    assert hi == pytest.approx(1.5, abs=1e-3) and lo == pytest.approx(-1.5)


def test_the_dict_round_trip_keeps_every_term():
    curve = FrictionCurve(
        Fc_pos=1.0, Fc_neg=2.0, Fv_pos=3.0, Fv_neg=4.0, offset=-0.5, Fs_pos=1.5, vs=0.2, delta=1.0
    )
    assert FrictionCurve.from_dict(curve.to_dict()) == curve
    assert curve.to_dict()["Fs_neg"] is None


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"Fc_pos": -1.0}, "Fc_pos=-1.0 must be finite and >= 0"),
        ({"Fv_neg": float("nan")}, "Fv_neg=nan must be finite and >= 0"),
        ({"offset": float("inf")}, "offset=inf must be finite"),
        ({"Fs_pos": 0.5}, "Fs_pos=0.5 must be finite and >= its Coulomb level 1.0"),
        ({"vs": 0.0}, "vs=0.0 must be finite and > 0"),
        ({"delta": -2.0}, "delta=-2.0 must be finite and > 0"),
    ],
)
def test_impossible_terms_are_refused_by_name(kwargs, message):
    base = {"Fc_pos": 1.0, "Fc_neg": 1.0, "Fv_pos": 0.0, "Fv_neg": 0.0, **kwargs}
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        FrictionCurve(**base)


def test_bounds_and_dicts_refuse_bad_input():
    curve = FrictionCurve.coulomb(B=1.0, Fc=1.0)
    with pytest.raises(ValueError, match=r"v_min=1\.0 must be <= v_max=0\.0"):
        curve.bounds(1.0, 0.0)
    with pytest.raises(ValueError, match="unknown friction curve key"):
        FrictionCurve.from_dict({**curve.to_dict(), "Fx": 1.0})
    with pytest.raises(ValueError, match="missing key"):
        FrictionCurve.from_dict({"Fc_pos": 1.0})


def test_a_model_axis_gives_its_coulomb_curve_and_refuses_a_negative_level():
    from smcid._common.errors import DataError
    from smcid.identify import AxisModel, ParameterEstimate

    def axis(Fc):
        return AxisModel(
            name="x",
            method="idim",
            k=1.0,
            parameters=ParameterEstimate(J=1.0, B=2.0, Fc=Fc, offset=0.25),
            delay_s=0.0,
            fit_percent=None,
            fs_hz=1000.0,
            n_samples=10,
        )

    assert axis(0.5).friction_curve() == FrictionCurve.coulomb(B=2.0, Fc=0.5, offset=0.25)
    with pytest.raises(DataError, match=r"axis 'x': Fc=-0\.5 < 0 is not a friction curve"):
        axis(-0.5).friction_curve()
