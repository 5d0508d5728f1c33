"""The design's J/B box takes the identification's total standard error (statistical and
model error, smcid.identify._model.AxisModel.total_stderr), and says so."""

import dataclasses

import numpy as np
import pytest

from smcid.identify._model import IdentifiedModel
from smcid.smc_design.design._envelope import AxisEnvelope
from smcid.smc_design.design._synthesis import design_gains

MOTION = np.linspace(0.0, 1.0, 11)


class _Envelope:
    move_names = ("a test move",)

    def axis(self, name):
        return AxisEnvelope.from_bounds(name, -0.1, 0.1, dqd=MOTION, ddqd=MOTION)


def _model(axis_model, *, J_error=0.0, B_error=0.0):
    axis = axis_model("axis1", 0.2, 1.27, J_stderr=1e-4, B_stderr=1e-3)
    errors = {"J": J_error, "B": B_error, "Fc": 0.0, "offset": 0.0}
    axis = dataclasses.replace(axis, diagnostics={"sensitivity": {"model_error": errors}})
    return IdentifiedModel(axes=(axis,))


def test_a_large_model_error_widens_the_box(axis_model):
    plain = design_gains(_model(axis_model), _Envelope(), slopes=2.0).axes[0]
    wide_model = _model(axis_model, J_error=0.01, B_error=0.05)
    design = design_gains(wide_model, _Envelope(), slopes=2.0)
    wide = design.axes[0]
    total_j = wide_model.axes[0].total_stderr("J")
    assert total_j == pytest.approx(np.hypot(1e-4, 0.01))
    assert wide.J_range[1] - wide.J_range[0] > 50 * (plain.J_range[1] - plain.J_range[0])
    assert wide.B_range[1] - wide.B_range[0] > 20 * (plain.B_range[1] - plain.B_range[0])
    assert any("total standard errors" in w for w in design.warnings)
    assert not any("total standard errors" in w for w in design_gains(
        _model(axis_model), _Envelope(), slopes=2.0).warnings)  # fmt: skip


def test_the_plant_default_slope_takes_the_same_box(axis_model):
    """design --plant's default slope is half of B_min/J_max over the box the design uses."""
    from smcid.smc_design.design._plant_design import DEFAULT_SLOPE_SHARE, default_slope
    from smcid.smc_design.plant._description import PlantAxis

    plant_axis = PlantAxis("axis1", linear=False, F_min=-0.1, F_max=0.1, qd_max=1.0, qdd_max=1.0)
    wide = _model(axis_model, J_error=0.01, B_error=0.05).axes[0]
    sigma = 3.0
    j_max = wide.J + sigma * wide.total_stderr("J")
    b_min = wide.B - sigma * wide.total_stderr("B")
    expected = DEFAULT_SLOPE_SHARE * b_min / j_max
    assert default_slope(wide, plant_axis, sigma) == pytest.approx(expected, rel=1e-12)
    # the statistical errors alone would give a steeper slope than the box allows
    plain = _model(axis_model).axes[0]
    assert default_slope(plain, plant_axis, sigma) > 1.05 * expected


def test_a_refusal_names_the_statistical_and_the_model_error_parts(axis_model):
    from smcid._common.errors import DataError

    with pytest.raises(DataError) as info:
        design_gains(_model(axis_model, J_error=0.5), _Envelope(), slopes=2.0)
    text = str(info.value)
    assert "axis1: J=0.2 ± 3·total_stderr=1.5 reaches J <= 0" in text
    assert "the statistical standard error is 0.0001" in text
    assert "model error (diagnostics.sensitivity) 0.5" in text
