"""Goodness of fit and the quality checks behind exit code 3 (smcid.identify._quality)."""

import dataclasses
import math

import numpy as np
import pytest

from smcid.identify._quality import fit_percent, quality_failures


def test_fit_percent_matches_its_definition():
    y = np.array([1.0, 2.0, 3.0, 4.0])
    assert fit_percent(y, y) == 100.0
    assert fit_percent(y, np.full(4, y.mean())) == 0.0
    y_hat = y + np.array([0.1, -0.1, 0.1, -0.1])
    expected = 100 * (1 - 0.2 / math.sqrt(5.0))
    assert fit_percent(y, y_hat) == pytest.approx(expected)


def test_quality_failures_name_the_axis_and_value(axis_model):
    axis = dataclasses.replace(
        axis_model("axis2", J=1.0, B=1.0, J_stderr=0.5, B_stderr=0.01), fit_percent=40.0
    )
    failures = quality_failures(axis)
    assert failures[0] == "axis 'axis2': fit_percent=40.0 below 50.0 %"
    assert "J_stderr=0.5 exceeds 20 % of J=1" in failures[1]
    assert len(failures) == 2


def test_a_good_axis_passes_and_unknown_figures_are_judged_apart(axis_model):
    good = axis_model("axis1", J=0.1, B=2.0, J_stderr=0.01, B_stderr=0.1)
    assert quality_failures(good) == []
    # An unknown standard error is not a failure; an unknown fit is.
    unknown = dataclasses.replace(
        good, parameters=dataclasses.replace(good.parameters, J_stderr=None), fit_percent=None
    )
    assert quality_failures(unknown) == ["axis 'axis1': fit_percent=None below 50.0 %"]
    # B_stderr/B = 5 % is at the limit, which passes; J_stderr/J = 10 % is not.
    assert quality_failures(good, min_fit_percent=99.5, max_relative_stderr=0.05) == [
        "axis 'axis1': fit_percent=99.0 below 99.5 %",
        "axis 'axis1': J_stderr=0.01 exceeds 5 % of J=0.1",
    ]


def test_a_log_sampled_too_slowly_for_a_servo_fails_and_names_the_time_unit(axis_model):
    # A time column in ms read as s makes a 1 kHz log 1 Hz: J comes out 1e6 times too large.
    slow = dataclasses.replace(axis_model("slide", J=6.0e6, B=5.0e4, J_stderr=3e3), fs_hz=1.0)
    (failure,) = quality_failures(slow)
    assert failure.startswith("axis 'slide': fs_hz=1 Hz is below 50 Hz")
    assert "--time-unit ms" in failure
    assert quality_failures(dataclasses.replace(slow, fs_hz=50.0)) == []
