"""pooled_verdict: a pool of runs fails when one of its runs or the pool itself fails a check."""

import dataclasses

from smcid.identify import IdentifiedModel, pooled_verdict


def _model(axis_model, fit=95.0, name="axis2"):
    axis = axis_model(name, J=1.0, B=1.0, J_stderr=0.01, B_stderr=0.01)
    return IdentifiedModel(axes=(dataclasses.replace(axis, fit_percent=fit),))


def test_good_runs_and_a_good_pool_pass(axis_model):
    runs = [("a.csv", _model(axis_model)), ("b.csv", _model(axis_model))]
    verdict = pooled_verdict(runs, _model(axis_model))
    assert verdict.ok and verdict.exit_code == 0


def test_a_failing_run_is_named_by_its_source_before_the_pool(axis_model):
    runs = [("a.csv", _model(axis_model)), ("b.csv", _model(axis_model, fit=40.0))]
    verdict = pooled_verdict(runs, _model(axis_model, fit=45.0))
    assert verdict.exit_code == 3
    assert verdict.failures == (
        "b.csv: axis 'axis2': fit_percent=40.0 below 50.0 %",
        "axis 'axis2': fit_percent=45.0 below 50.0 %",
    )


def test_the_threshold_applies_to_the_runs_and_the_pool(axis_model):
    runs = [("a.csv", _model(axis_model, fit=80.0)), ("b.csv", _model(axis_model, fit=95.0))]
    assert pooled_verdict(runs, _model(axis_model, fit=90.0), min_fit_percent=70.0).ok
    strict = pooled_verdict(runs, _model(axis_model, fit=90.0), min_fit_percent=85.0)
    assert [f.split(":")[0] for f in strict.failures] == ["a.csv"]
