"""The disturbance envelope from a measured closed-loop log: recovery of the true F range."""

import dataclasses

import numpy as np
import pytest

from smcid._common.errors import DataError, InsufficientExcitationError
from smcid.identify._model import IdentifiedModel
from smcid.smc_design.design._disturbance_log import disturbance_plant, estimate_disturbance
from smcid.smc_design.plant._axis import AxisPlant


@pytest.fixture(scope="module")
def coulomb_log(arm_work_log):
    return arm_work_log.log, arm_work_log.true_range


@pytest.fixture(scope="module")
def model(arm_model_of):
    return arm_model_of


def test_recovers_the_true_range_within_5_percent_of_its_span(coulomb_log, model):
    log, (true_min, true_max) = coulomb_log
    estimate = estimate_disturbance(log, model())
    span = true_max - true_min
    assert abs(estimate.F_min_nominal - true_min) < 0.05 * span
    assert abs(estimate.F_max_nominal - true_max) < 0.05 * span
    # the bounds contain the truth: the J/B box, then the margin
    assert estimate.F_min < true_min and estimate.F_max > true_max
    low, high = estimate.widening
    box_span = span + low + high
    assert estimate.F_min == pytest.approx(estimate.F_min_nominal - low - 0.1 * box_span, rel=1e-3)
    # the rates the axis worked at: 1.875 x 0.8 / 0.6 rad/s and 5.7735 x 0.8 / 0.36 rad/s²
    assert estimate.qd_max == pytest.approx(2.5, rel=0.01)
    assert estimate.qdd_max == pytest.approx(12.83, rel=0.02)
    assert estimate.position_range[0] < 0.01 and estimate.position_range[1] > 0.79


def test_the_box_widening_grows_with_the_standard_errors(coulomb_log, model):
    log, _ = coulomb_log
    exact = estimate_disturbance(log, model(0.0, 0.0))
    assert exact.widening == (0.0, 0.0)
    wide = estimate_disturbance(log, model(5e-3, 5e-2))
    narrow = estimate_disturbance(log, model())
    assert wide.widening[0] > narrow.widening[0] > 0 and wide.widening[1] > narrow.widening[1] > 0
    # J and B enter F linearly: 10 x the standard errors, 10 x each row's spread
    np.testing.assert_allclose(wide.F_high - wide.F, 10 * (narrow.F_high - narrow.F), atol=1e-12)
    np.testing.assert_allclose(wide.F - wide.F_low, wide.F_high - wide.F, atol=1e-12)
    np.testing.assert_allclose(wide.F, narrow.F)  # the nominal F does not move


def test_a_breakaway_spike_is_covered_by_the_margin_not_by_the_range(work_log_of, model):
    """Stiction above the Coulomb level acts for a few samples at each breakaway: shorter than
    the filters resolve, so the measured range misses it, and the bounds' margin holds it."""
    log, (true_min, true_max) = work_log_of(
        AxisPlant(J=0.05, B=0.5, k=0.5, Fc=0.3, Fs=0.45, offset=0.1)
    )
    estimate = estimate_disturbance(log, model())
    assert estimate.F_max_nominal < true_max - 0.03 * (true_max - true_min)
    assert estimate.F_min < true_min and estimate.F_max > true_max


def test_a_plant_from_the_logs_and_errors(coulomb_log, model):
    log, _ = coulomb_log
    models = IdentifiedModel((model(),))
    plant, (estimate,) = disturbance_plant([log], models, source="work.csv")
    (axis,) = plant.axes
    assert (axis.name, axis.linear, axis.force_unit) == ("arm", False, "N*m")
    assert (axis.F_min, axis.F_max) == (estimate.F_min, estimate.F_max)
    assert (axis.qd_max, axis.qdd_max) == (estimate.qd_max, estimate.qdd_max)
    assert axis.range == estimate.position_range and axis.u_max is None
    assert estimate.to_dict()["n_rows"] == estimate.F.size
    other = dataclasses.replace(log, name="x")
    with pytest.raises(
        DataError, match=r"^work.csv: axis 'x' is not in the model \(model axes: arm"
    ):
        disturbance_plant([other], models, source="work.csv")
    with pytest.raises(DataError, match=r"the log is in m but the model's B is 'N\*m\*s/rad'"):
        estimate_disturbance(dataclasses.replace(log, linear=True), model())
    with pytest.raises(DataError, match=r"margin=-0.1 must be a finite number >= 0"):
        estimate_disturbance(log, model(), margin=-0.1)
    still = dataclasses.replace(log, y=np.zeros_like(log.y))
    with pytest.raises(DataError, match=r"the log's velocity is 0 throughout"):
        estimate_disturbance(still, model())
    short = dataclasses.replace(log, u=log.u[:50], y=log.y[:50])
    with pytest.raises(InsufficientExcitationError, match=r"50 samples are too short for IDIM"):
        estimate_disturbance(short, model())
