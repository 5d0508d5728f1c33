"""Repeated runs pooled with a between-run scatter term (smcid.identify._pool)."""

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats

from smcid._common.errors import DataError
from smcid.identify._estimate import identify_axis
from smcid.identify._model import IdentifiedModel
from smcid.identify._pool import Z95, pool_models, pool_parameter

J, B, FC = 0.02, 0.2, 0.1


def test_equal_errors_give_the_textbook_prediction_interval():
    values = [1.0, 2.0, 3.0, 4.0, 5.0]
    pooled = pool_parameter("B", [(f"r{i}", v, 0.1) for i, v in enumerate(values)])
    # DerSimonian-Laird with equal s: tau² = sample variance - s².
    assert pooled.tau**2 == pytest.approx(np.var(values, ddof=1) - 0.01, rel=1e-12)
    assert pooled.mean == pytest.approx(3.0, rel=1e-12)
    t = stats.t.ppf(0.975, 4)
    half = t * np.std(values, ddof=1) * math.sqrt(1 + 1 / 5)
    low, high = pooled.prediction_interval
    assert (low, high) == pytest.approx((3.0 - half, 3.0 + half), rel=1e-12)
    assert pooled.prediction_stderr * Z95 == pytest.approx(half, rel=1e-12)


def test_runs_that_agree_within_their_errors_have_no_scatter():
    pooled = pool_parameter("J", [("a", 1.0, 0.5), ("b", 1.01, 0.5), ("c", 0.99, 0.5)])
    assert pooled.tau == 0.0
    assert pooled.mean_stderr == pytest.approx(0.5 / math.sqrt(3), rel=1e-12)


@pytest.mark.parametrize(
    ("runs", "message"),
    [
        ([("a", 1.0, 0.1)], r"pooling B needs at least two runs, got 1"),
        ([("a", 1.0, 0.1), ("b", 1.0, None)], r"b: B_stderr=None must be a finite number > 0"),
        ([("a", 1.0, 0.0), ("b", 1.0, 0.1)], r"a: B_stderr=0.0 must be a finite number > 0"),
    ],
)
def test_a_parameter_that_cannot_be_pooled_is_refused(runs, message):
    with pytest.raises(DataError, match=message):
        pool_parameter("B", runs)


def _run(sim, rng, seed, seconds=8.0, **options):
    """One repeat: B and Fc drawn with 3 % day-to-day scatter, open loop with reversals."""
    b = B * (1 + 0.03 * rng.standard_normal())
    fc = FC * (1 + 0.03 * rng.standard_normal())
    noise_rng = np.random.default_rng(seed)
    u = sim.band_noise(int(seconds * 1000), 5.0, rms=0.5, rng=noise_rng) + 0.05
    run = sim.simulate_axis(
        u, J=J, B=b, Fc=fc, quantum=1e-5, drive_noise=0.01, seed=seed, substeps=4
    )
    return identify_axis(sim.axis_log(run.u, run.q, "position"), method="idim", **options)


def _wrap(axis):
    return IdentifiedModel(axes=(axis,))


def test_pool_models_carries_each_run_and_the_predictive_errors(sim):
    rng = np.random.default_rng(5)
    runs = [_run(sim, rng, seed, asymmetric=True) for seed in range(3)]
    pooled = pool_models([(f"run{i}.json", _wrap(m)) for i, m in enumerate(runs)]).axes[0]
    block = pooled.diagnostics["pool"]
    assert block["runs"] == ["run0.json", "run1.json", "run2.json"]
    values = [r["value"] for r in block["parameters"]["B"]["runs"]]
    assert values == [m.B for m in runs]
    assert pooled.B == pytest.approx(block["parameters"]["B"]["mean"])
    assert pooled.B_stderr == pytest.approx(block["parameters"]["B"]["prediction_stderr"])
    assert pooled.n_samples == sum(m.n_samples for m in runs)
    assert pooled.method == "idim" and pooled.method_reason.startswith("pooled from 3 runs")
    # Runs that carry IDIM's asymmetric refit have its terms pooled alike.
    asymmetric = block["asymmetric_friction"]
    assert set(asymmetric) == {"Fv_pos", "Fv_neg", "C_pos", "C_neg"}
    c_pos = [m.diagnostics["asymmetric_friction"]["C_pos"] for m in runs]
    assert [r["value"] for r in asymmetric["C_pos"]["runs"]] == c_pos
    assert min(c_pos) <= asymmetric["C_pos"]["mean"] <= max(c_pos)
    # The file reads back.
    from smcid.identify._model import model_from_dict

    again = model_from_dict(IdentifiedModel(axes=(pooled,)).to_dict())
    assert again.axes[0].B == pooled.B


def test_runs_identified_differently_are_not_pooled(sim):
    rng = np.random.default_rng(6)
    first, second = _run(sim, rng, 0), _run(sim, rng, 1)
    other = dataclasses.replace(second, input_timing="sample")
    with pytest.raises(DataError, match=r"b.json has input_timing 'sample' but a.json has 'held'"):
        pool_models([("a.json", _wrap(first)), ("b.json", _wrap(other))])
    with pytest.raises(DataError, match=r"axis 'axis1' is in one run only \(a.json\)"):
        pool_models(
            [("a.json", _wrap(first)), ("b.json", _wrap(dataclasses.replace(second, name="x")))]
        )
    with pytest.raises(DataError, match=r"pooling needs at least two runs, got 1"):
        pool_models([("a.json", _wrap(first))])


TRIALS = 200


@pytest.mark.slow
def test_the_pooled_interval_covers_a_further_run_in_95_percent_of_trials(sim):
    """Five repeats with 3 % day-to-day scatter in B and Fc; a sixth run's estimate falls in
    the pooled 95 % interval in 93-97 % of the trials, and far less often in one run's own."""
    pooled_hits = {"J": 0, "B": 0, "Fc": 0}
    own_hits = dict.fromkeys(pooled_hits, 0)
    for trial in range(TRIALS):
        rng = np.random.default_rng(1000 + trial)
        runs = [_run(sim, rng, 10 * trial + i) for i in range(6)]
        pooled = pool_models([(f"r{i}", _wrap(m)) for i, m in enumerate(runs[:5])]).axes[0]
        further = runs[5]
        for name in pooled_hits:
            low, high = pooled.diagnostics["pool"]["parameters"][name]["prediction_interval_95"]
            pooled_hits[name] += low <= getattr(further, name) <= high
            own = abs(getattr(runs[0], name) - getattr(further, name))
            own_hits[name] += own <= Z95 * runs[0].total_stderr(name)
    coverage = {name: hits / TRIALS for name, hits in pooled_hits.items()}
    own_coverage = {name: hits / TRIALS for name, hits in own_hits.items()}
    print("pooled coverage", coverage, "one run's own interval", own_coverage)
    for name in ("B", "Fc"):
        assert 0.93 <= coverage[name] <= 0.97, (name, coverage, own_coverage)
        assert own_coverage[name] < 0.8, (name, own_coverage)
