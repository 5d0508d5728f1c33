"""The output-error refinement (multiple shooting) on closed-loop logs simulated independently
of smcid's kernels (tests/identify/friction/conftest.py): it recovers the axis where the IDIM
fit is biased, and its block cross-validation takes it only when it predicts better."""

import dataclasses
import json

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify import IdentifiedModel, identify_axis, load_model, quality_failures
from smcid.identify._output_error import MIN_GAIN, refine_output_error
from smcid.identify._refinement import refine

COULOMB = ("J", "Fv_pos", "Fc_pos", "offset")


def _errors(fit, truth):
    """Relative errors of the refined and the starting values against the truth."""
    true = np.array([truth[n] for n in COULOMB])
    return (np.array(fit.values) - true) / np.abs(true), (np.array(fit.start) - true) / true


@pytest.fixture(scope="module")
def disturbed(friction_sim):
    """10 dB of force disturbance fed back by the loop: IDIM-LS's J is biased low."""
    run = friction_sim.friction_log(
        friction_sim.truths["coulomb"], seconds=8.0, snr_db=10.0, seed=0
    )
    log = friction_sim.as_log(run)
    return log, identify_axis(log, gain=1.0, friction="coulomb"), run.truth


def test_recovers_the_inertia_where_the_inverse_model_is_biased(disturbed):
    log, model, truth = disturbed
    fit = refine_output_error(log, model)
    refined, start = _errors(fit, truth)
    assert abs(start[0]) > 0.05  # the IDIM bias this test is about
    assert abs(refined[0]) < 0.03 and abs(refined[0]) < abs(start[0]) / 3
    assert np.all(np.abs(refined[1:3]) < 0.05), refined
    # Its standard errors are cluster-robust: J's covers its error within 3 sigma.
    assert abs(fit.values[0] - truth["J"]) < 3 * fit.stderr[0]


@pytest.fixture(scope="module")
def clean(friction_sim):
    run = friction_sim.friction_log(friction_sim.truths["coulomb"], seconds=8.0, seed=1)
    log = friction_sim.as_log(run)
    return log, identify_axis(log, gain=1.0, friction="coulomb"), run.truth


def test_not_taken_when_the_start_already_predicts_as_well(clean):
    log, model, truth = clean
    fit = refine_output_error(log, model)
    _, start = _errors(fit, truth)
    assert np.all(np.abs(start[:3]) < 0.01)  # the IDIM start is right
    assert not fit.taken and "not taken" in fit.reason
    assert fit.apply(model).parameters == model.parameters
    assert fit.apply(model).diagnostics["output_error"]["taken"] is False


def test_taken_when_the_start_misses_the_friction_balance(clean):
    log, model, truth = clean
    off = dataclasses.replace(
        model,
        parameters=dataclasses.replace(model.parameters, B=0.9 * model.B, Fc=1.1 * model.Fc),
        friction=None,
    )
    fit = refine_output_error(log, off)
    refined, _ = _errors(fit, truth)
    assert fit.taken, fit.reason
    assert fit.cv_gain >= MIN_GAIN and fit.cv_t > fit.cv_critical_t
    assert np.all(np.abs(refined[:3]) < 0.02), refined
    applied = fit.apply(off)
    assert applied.B == pytest.approx(fit.values[1])
    assert applied.friction["parameters"]["Fc"] == pytest.approx(fit.values[2])
    assert applied.diagnostics["output_error"]["reason"].startswith("predicts")


def test_error_messages(clean):
    log, model, _ = clean
    with pytest.raises(DataError, match="simulates the position; this log's output is a"):
        refine_output_error(dataclasses.replace(log, output_kind="velocity"), model)
    stribeck = dataclasses.replace(model, friction={"family": "stribeck"})
    with pytest.raises(DataError, match="fits the families none, coulomb, asymmetric"):
        refine_output_error(log, stribeck)
    with pytest.raises(DataError, match=r"window_s=-1\.0 must be a finite number > 0"):
        refine_output_error(log, model, window_s=-1.0)
    with pytest.raises(DataError, match="the output-error refinement needs 12 of at least 10"):
        refine_output_error(log, model, window_s=2.0)


def _doubtful(model):
    """``model`` with the IDIM sensitivity check failed for the rows near zero velocity."""
    sensitivity = {"failed": True, "causes": ["zero_velocity"], "failures": []}
    return dataclasses.replace(
        model, diagnostics={**(model.diagnostics or {}), "sensitivity": sensitivity}
    )


def test_the_opt_in_refines_the_noisy_log_and_takes_only_what_predicts_better(disturbed):
    """On the 10 dB log the refinement recovers J (IDIM-LS's is biased by the loop), but the
    unmodelled disturbance leaves its held-out prediction no significantly better: the taking
    rule keeps the IDIM estimate and the record carries both."""
    log, start, truth = disturbed
    model = identify_axis(log, gain=1.0, friction="coulomb", estimator="output-error")
    record = model.diagnostics["output_error"]
    assert abs(record["parameters"]["J"] / truth["J"] - 1) < 0.03 < abs(start.J / truth["J"] - 1)
    significant = record["cv_gain"] > MIN_GAIN and record["cv_t"] > record["cv_critical_t"]
    assert record["taken"] is significant and (model.estimator == "output-error") is significant
    if not significant:
        assert model.parameters == start.parameters
        assert any(w.startswith("output-error refinement not taken") for w in model.warnings)


def test_the_opt_in_carries_the_refinement_it_takes(clean, tmp_path):
    """A start that misses the friction balance (B 10 % low, Fc 10 % high) is refined and
    taken; model.json carries it."""
    log, model, truth = clean
    off = dataclasses.replace(
        model,
        parameters=dataclasses.replace(model.parameters, B=0.9 * model.B, Fc=1.1 * model.Fc),
        friction=None,
    )
    refined = refine(log, off)
    assert refined.estimator == "output-error" and refined.diagnostics["output_error"]["taken"]
    assert refined.B == pytest.approx(truth["Fv_pos"], rel=0.02)
    assert not refined.diagnostics["sensitivity"].get("start_failed")
    path = tmp_path / "model.json"
    path.write_text(json.dumps(IdentifiedModel(axes=(refined,)).to_dict()))
    loaded = load_model(path).axes[0]
    assert loaded.estimator == "output-error" and loaded.diagnostics["output_error"]["taken"]


def test_the_opt_in_keeps_the_estimate_the_refinement_does_not_beat(clean):
    log, model, _ = clean
    kept = identify_axis(log, gain=1.0, friction="coulomb", estimator="output-error")
    assert kept.parameters == model.parameters and kept.estimator == model.estimator == "ls"
    assert kept.diagnostics["output_error"]["taken"] is False
    assert any(w.startswith("output-error refinement not taken") for w in kept.warnings)


def test_the_default_path_never_refines(clean):
    log, model, _ = clean
    assert "output_error" not in model.diagnostics
    assert "output_error" not in identify_axis(log, gain=1.0).diagnostics
    assert not any("output-error" in w for w in model.warnings)


def test_a_taken_refinement_supersedes_a_failed_sensitivity_check(clean):
    log, model, truth = clean
    off = dataclasses.replace(
        model,
        parameters=dataclasses.replace(model.parameters, B=0.9 * model.B, Fc=1.1 * model.Fc),
        friction=None,
    )
    refined = refine(log, _doubtful(off))
    assert refined.estimator == "output-error"
    assert refined.B == pytest.approx(truth["Fv_pos"], rel=0.02)
    sensitivity = refined.diagnostics["sensitivity"]
    assert sensitivity["failed"] is False and sensitivity["start_failed"] is True
    assert not [f for f in quality_failures(refined) if "sensitivity" in f]
    assert any(w.startswith("the IDIM estimate's sensitivity failure") for w in refined.warnings)


@pytest.mark.parametrize(
    ("change", "why"),
    [
        ("velocity", "simulates the position, and this is a velocity log"),
        ("rest", "the axis failed the rest check"),
        ("stribeck", "fits the friction families none, coulomb, asymmetric, not 'stribeck'"),
        ("sigcomp", "starts from an inverse-model (IDIM) estimate"),
    ],
)
def test_an_axis_it_cannot_refine_keeps_its_estimate_and_says_why(clean, change, why):
    log, model, _ = clean
    if change == "velocity":
        log = dataclasses.replace(log, output_kind="velocity")
    elif change == "rest":
        model = dataclasses.replace(
            model, diagnostics={**model.diagnostics, "rest_check": {"failed": True}}
        )
    elif change == "stribeck":
        model = dataclasses.replace(model, friction={**model.friction, "family": "stribeck"})
    else:
        model = dataclasses.replace(model, method="sigcomp")
    kept = refine(log, model)
    assert kept.parameters == model.parameters and "output_error" not in kept.diagnostics
    assert kept.warnings[-1].startswith("estimator='output-error' kept the ")
    assert why in kept.warnings[-1]


def test_a_log_too_short_to_refine_says_why(clean):
    log, model, _ = clean
    short = dataclasses.replace(log, u=log.u[:120], y=log.y[:120])
    kept = refine(short, model)
    record = kept.diagnostics["output_error"]
    assert record["taken"] is False and record["reason"].startswith("not tried: axis")
    assert kept.warnings[-1].startswith("estimator='output-error' kept the IDIM estimate: axis")


def test_the_refined_families_are_the_fitted_ones():
    from smcid.identify._output_error import PARAMETERS
    from smcid.identify._refinement import FAMILIES

    assert tuple(PARAMETERS) == FAMILIES


@pytest.mark.parametrize("position", [True, False])
def test_a_failure_near_zero_velocity_names_the_refinement_on_a_position_log(clean, position):
    from smcid.identify._sensitivity import OUTPUT_ERROR_REMEDY, Sensitivity

    check = Sensitivity(refits=(), moved_sigmas={}, model_error={}, causes=("zero_velocity",))
    (warning,) = check.warnings("axis1", position=position)
    assert ("--estimator output-error" in warning) is position
    record = check.to_dict({}, position=position)
    assert record.get("remedy") == (OUTPUT_ERROR_REMEDY if position else None)
    model = clean[1]
    failed = dataclasses.replace(model, diagnostics={**model.diagnostics, "sensitivity": record})
    (failure,) = [f for f in quality_failures(failed) if "sensitivity" in f]
    assert failure.endswith(f"): {OUTPUT_ERROR_REMEDY}") is position
    other = Sensitivity(refits=(), moved_sigmas={}, model_error={}, causes=("band",))
    assert "remedy" not in other.to_dict({}, position=True)
    assert "output-error" not in other.warnings("axis1", position=True)[0]
