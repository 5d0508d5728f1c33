"""A disturbance log that does not fit the model is refused, not designed for: the force range
is checked against the drive's logged force (``MAX_FORCE_RATIO``), measured for misses (input
and output swapped, another axis' log, a velocity read as a position) and false alarms (clean
work logs of several plants). Each refusal test fails on the commit before the check."""

import dataclasses

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify._idim import filtered_columns
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.design._disturbance_log import MAX_FORCE_RATIO, estimate_disturbance
from smcid.smc_design.plant._axis import AxisPlant

#: The arm (its servo's model: J 0.05, B 0.5, k 0.5) with several frictions and offsets.
PLANTS = [
    AxisPlant(J=0.05, B=0.5, k=0.5, Fc=0.3, offset=0.1),
    AxisPlant(J=0.05, B=0.5, k=0.5, Fc=0.3, Fs=0.45, offset=0.1),
    AxisPlant(J=0.05, B=0.5, k=0.5, Fc=0.8, offset=-0.4),
    AxisPlant(J=0.05, B=0.5, k=0.5, Fc=0.02, offset=0.0),
]


def _model(base, *, J=None, B=None, k=None):
    """The arm's model, or another axis' (J, B, k given)."""
    if J is None:
        return base
    parameters = ParameterEstimate(J=J, B=B, J_stderr=0.01 * J, B_stderr=0.01 * B)
    return dataclasses.replace(base, k=k, parameters=parameters)


def _ratio(log, axis):
    columns = filtered_columns(log, k=axis.k, input_timing=axis.input_timing)
    F = columns.force - axis.J * columns.acceleration - axis.B * columns.velocity
    return float(np.max(np.abs(F)) / np.max(np.abs(columns.force)))


@pytest.mark.parametrize("plant", PLANTS)
def test_clean_work_logs_stay_well_inside_the_bound(work_log_of, arm_model_of, plant):
    """No false alarm: the disturbance of a log that fits its model stays below half the bound."""
    log, _ = work_log_of(plant)
    axis = arm_model_of()
    assert _ratio(log, axis) < MAX_FORCE_RATIO / 2
    estimate_disturbance(log, axis)


def _refused(log, axis):
    with pytest.raises(DataError, match=r"times the largest drive force the log shows") as info:
        estimate_disturbance(log, axis)
    assert "does not fit the model" in str(info.value) and "\n" not in str(info.value)


def test_input_and_output_swapped_are_refused(work_log_of, arm_model_of):
    """Before: exit 0 with a force range up to 10^4 times the drive's logged range."""
    log, _ = work_log_of(PLANTS[0])
    _refused(dataclasses.replace(log, u=log.y.copy(), y=log.u.copy()), arm_model_of())


def test_another_axis_log_is_refused(work_log_of, arm_model_of):
    """The arm's log with the model of a 20 times heavier axis on a 10 times weaker drive."""
    log, _ = work_log_of(PLANTS[0])
    _refused(log, _model(arm_model_of(), J=1.0, B=10.0, k=0.05))


def test_a_velocity_read_as_a_position_is_refused(work_log_of, arm_model_of):
    log, _ = work_log_of(PLANTS[0])
    velocity = np.gradient(log.y) * log.fs_hz
    _refused(dataclasses.replace(log, y=velocity), arm_model_of())
