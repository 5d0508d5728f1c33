"""The report's conclusions follow the data: checks, verdict inputs and explanatory sentences.

Each sentence is tested on the built-in SCARA's validation and on the same runs with their
figures changed, so a sentence that was written in advance, or that keeps its claim when the
premise is gone, fails.
"""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from smcid.smc_design.evaluation._validation import validate
from smcid.smc_design.reporting._findings import (
    axis_contributions_mm,
    computed_torque_comparison,
    dead_zone_tradeoff,
    payload_effect,
    sign_off_checks,
)
from smcid.smc_design.reporting._formatting import times

NAMES = ("axis1", "axis2", "axis3", "axis4")
G = 9.80665


@pytest.fixture(scope="module")
def validation(scara_design, scara_params):
    return validate(scara_design.design, payloads_kg=(0.0, 8.0), params=scara_params)


def _with(validation, controller, payload, **metrics):
    """The validation with one run's metrics changed."""
    runs = tuple(
        dataclasses.replace(r, metrics=dataclasses.replace(r.metrics, **metrics))
        if (r.controller, r.payload_kg) == (controller, payload)
        else r
        for r in validation.runs
    )
    return dataclasses.replace(validation, runs=runs)


def _metric(validation, controller, payload, key):
    run = next(r for r in validation.runs if (r.controller, r.payload_kg) == (controller, payload))
    return getattr(run.metrics, key)


def test_axis_contribution_is_the_tool_displacement_of_that_axis_alone(scara_params, validation):
    sim = validation.simulation("smc", 8.0)
    q = np.array(sim.qd, dtype=float)
    q[2] += 1e-3  # axis 3 (prismatic, z) 1 mm off, the others exact
    q[3] += 0.5  # the tool angle moves no point of the tool
    moved = SimpleNamespace(q=q, qd=sim.qd)
    np.testing.assert_allclose(
        axis_contributions_mm(moved, scara_params), [0.0, 0.0, 1.0, 0.0], atol=1e-9
    )


def test_payload_effect_names_the_axis_and_the_moved_mass(validation, scara_params):
    e0 = _metric(validation, "smc", 0.0, "ee_max_error_mm")
    e1 = 0.5 * e0  # an error that falls with the payload, whatever the built-in robot's does
    falling = _with(validation, "smc", 8.0, ee_max_error_mm=e1)
    (text,) = payload_effect(falling, scara_params, NAMES)
    assert f"falls from {e0:.3g} mm at 0 kg to {e1:.3g} mm at 8 kg" in text
    assert "axis3 sets it" in text
    # axis 3 carries the payload's whole mass: 8 kg more to move
    masses = text.split("mass (")[1].split(" kg)")[0].split(" → ")
    assert float(masses[1]) - float(masses[0]) == pytest.approx(8.0, abs=0.1)
    assert "each 1 ms switching step" in text


def test_payload_effect_drops_the_mechanism_when_the_error_rises(validation, scara_params):
    e0 = _metric(validation, "smc", 0.0, "ee_max_error_mm")
    rising = _with(validation, "smc", 8.0, ee_max_error_mm=3.0 * e0)
    (text,) = payload_effect(rising, scara_params, NAMES)
    assert f"rises from {e0:.3g} mm" in text
    assert "switching step" not in text


def test_computed_torque_sentences_follow_the_ratio_and_the_missing_load(
    validation, scara_params, scara_design
):
    light, heavy = computed_torque_comparison(
        validation, scara_params, scara_design.envelope, NAMES
    )
    ct0, smc0 = (_metric(validation, n, 0.0, "ee_max_error_mm") for n in ("ct", "smc"))
    assert ct0 < smc0
    assert f"ct is {times(smc0 / ct0)} better" in light and "exact here" in light
    ct8, smc8 = (_metric(validation, n, 8.0, "ee_max_error_mm") for n in ("ct", "smc"))
    assert f"smc is {times(ct8 / smc8)} better" in heavy
    # the load computed torque does not know about is the payload's weight on axis 3
    extra = float(heavy.split("it meets ")[1].split(" N ")[0])
    assert extra == pytest.approx(8.0 * G, rel=0.02)
    swapped = _with(validation, "ct", 8.0, ee_max_error_mm=0.5 * smc8)
    heavy = computed_torque_comparison(swapped, scara_params, scara_design.envelope, NAMES)[1]
    assert "ct is 2.0× better" in heavy


def test_dead_zone_tradeoff_says_cost_or_gain_per_payload(validation):
    sentences = dead_zone_tradeoff(validation)
    assert [s.split(":")[0] for s in sentences] == ["paper-sim, 0 kg", "paper-sim, 8 kg"]
    for sentence, payload in zip(sentences, (0.0, 8.0), strict=True):
        plain = sum(_metric(validation, "smc-plain", payload, "tv_rate"))
        dead = sum(_metric(validation, "smc-deadzone", payload, "tv_rate"))
        assert f"from {plain:.0f} to {dead:.3g} V/s" in sentence
        delta = _metric(validation, "smc-deadzone", payload, "ee_max_error_mm") - _metric(
            validation, "smc-plain", payload, "ee_max_error_mm"
        )
        word = "costs" if delta > 0 else "also lowers"
        assert sentence.split("; ")[0].count(word) == 1
    worse = _with(validation, "smc-deadzone", 0.0, ee_max_error_mm=5.0)
    cost = 5.0 - _metric(validation, "smc-plain", 0.0, "ee_max_error_mm")
    assert f"costs {cost:.2g} mm of end-effector error" in dead_zone_tradeoff(worse)[0]


def test_sign_off_checks_fail_on_what_is_wrong(validation, scara_design, scara_params):
    design = scara_design.design
    checks = sign_off_checks(design, validation, scara_params)
    assert [c.passed for c in checks] == [True, True, True, True]
    bad = _with(validation, "smc-plain", 8.0, existence_violation_fraction=(0.0, 0.0, 0.02, 0.0))
    check = sign_off_checks(design, bad, scara_params)[1]
    assert not check.passed and "smc-plain, axis3, 8 kg" in check.measured
    assert "2 % of samples" in check.measured
    unreached = _with(validation, "smc", 0.0, reaching_time_s=(0.0, None, 0.0, 0.0))
    check = sign_off_checks(design, unreached, scara_params)[2]
    assert not check.passed and check.measured == "not reached: axis2 at 0 kg"
    # pd and ct do not switch on s: their violations are not checked
    pd_violates = _with(validation, "pd", 8.0, existence_violation_fraction=(0.5,) * 4)
    assert sign_off_checks(design, pd_violates, scara_params)[1].passed
    short = dataclasses.replace(design, margin=0.5)
    check = sign_off_checks(short, validation, scara_params)[0]
    assert not check.passed and check.target == "≥ 50 %"
