"""Model against a fresh log: fits and residual whiteness (smcid.identify._compare)."""

import dataclasses

import numpy as np
import pytest
from matplotlib.figure import Figure

from smcid._common.errors import DataError
from smcid.identify._compare import MAX_LAG, compare_axis, plot_compare, simulate
from smcid.identify._estimate import identify_axis
from smcid.identify._model import AxisModel
from smcid.identify._parameters import ParameterEstimate

SEEDS = 20
SECONDS = 60
J, B, FC = 0.02, 0.2, 0.05


def _log(sim, seed, **defect):
    """A velocity-biased axis (it never reverses) driven by 10 Hz noise, with a white drive
    disturbance (the equation error a correct model leaves) and a fine encoder."""
    rng = np.random.default_rng(seed + 100)
    u = sim.band_noise(SECONDS * 1000, 10.0, rms=0.06, rng=rng) + 0.2
    run = sim.simulate_axis(u, J=J, B=B, Fc=FC, quantum=1e-6, drive_noise=0.01, seed=seed, **defect)
    return sim.axis_log(run.u, run.q, "position")


@pytest.fixture(scope="module")
def models(sim):
    """One model per seed, identified on a log of the plant without any defect."""
    return [identify_axis(_log(sim, 2 * seed), method="idim") for seed in range(SEEDS)]


def _flags(sim, models, **defect):
    return [not compare_axis(m, _log(sim, 2 * s + 1, **defect)).white for s, m in enumerate(models)]


def test_a_correct_model_leaves_a_white_residual_on_a_fresh_log(sim, models):
    flags = _flags(sim, models)
    # Under whiteness a test fails 0.4 % of the time; allow one seed in twenty.
    assert sum(flags) <= 1, flags
    result = compare_axis(models[0], _log(sim, 1))
    assert result.force_fit_percent > 95
    assert result.simulation_fit_percent > 99


@pytest.mark.parametrize(
    "defect",
    [
        pytest.param({"lag_hz": 40.0}, id="unmodelled-pole"),
        pytest.param({"delay_samples": 2}, id="two-sample-delay"),
        pytest.param({"Fs": 0.15, "vs": 0.4}, id="stribeck-friction"),
    ],
)
def test_an_unmodelled_effect_is_flagged_in_95_percent_of_seeds(sim, models, defect):
    flags = _flags(sim, models, **defect)
    assert sum(flags) >= 0.95 * SEEDS, flags


def test_compare_json_entry_has_the_contract_keys(sim, models):
    entry = compare_axis(models[0], _log(sim, 3)).to_dict()
    # The first round's keys first (old readers), then the added ones.
    assert list(entry)[:5] == [
        "name",
        "force_fit_percent",
        "simulation_fit_percent",
        "simulation_note",
        "residual",
    ]
    assert set(entry) - set(list(entry)[:5]) == {
        "force_rmse", "force_unit", "simulation_rmse", "simulation_unit", "init_samples",
        "prefilter",
    }  # fmt: skip
    assert {"autocorrelation_outside_99", "input_crosscorrelation_outside_99", "white"} <= set(
        entry["residual"]
    )
    assert entry["residual"]["white"] is entry["residual"]["test"]["passed"]
    assert entry["prefilter"]["source"] == "log" and entry["init_samples"] == 20
    assert "no drift removed" in entry["simulation_note"]


def test_the_model_input_timing_is_used(sim, models):
    """The same parameters under the other convention predict the force half a sample late."""
    log = _log(sim, 5, delay_samples=0)
    held = compare_axis(models[0], log)
    sample = compare_axis(dataclasses.replace(models[0], input_timing="sample"), log)
    assert held.white and sample.force_fit_percent < held.force_fit_percent


def _model(*, k, **parameters):
    return AxisModel(
        name="a", method="idim", k=k, parameters=ParameterEstimate(**parameters), delay_s=0.0,
        fit_percent=None, fs_hz=1000.0, n_samples=0,
    )  # fmt: skip


def test_simulate_matches_the_exact_zoh_position(sim):
    model = _model(k=2.0, J=0.03, B=0.4)
    u = np.sin(np.arange(3000) / 40.0)
    q, v = simulate(model, u, fs_hz=1000.0)
    np.testing.assert_allclose(q, sim.zoh_position(u, J=0.03, B=0.4, k=2.0), atol=1e-12)
    np.testing.assert_allclose(v, sim.zoh_velocity(u, J=0.03, B=0.4, k=2.0), atol=1e-12)
    with_friction = _model(k=2.0, J=0.03, B=0.4, Fc=1e-300)
    q_f, _ = simulate(with_friction, u, fs_hz=1000.0)
    np.testing.assert_allclose(q_f, q, atol=1e-9)


def test_a_short_log_is_refused(sim, models):
    log = _log(sim, 7)
    short = dataclasses.replace(log, u=log.u[:300], y=log.y[:300])
    with pytest.raises(DataError, match=r"leave \d+ rows after the filters .* use a longer log"):
        compare_axis(models[0], short)


def test_plot_compare_draws_on_given_axes(sim, models):
    result = compare_axis(models[0], _log(sim, 9))
    figure = Figure()
    axes = figure.subplots(3, 1)
    handle = plot_compare(result, ax=axes)
    assert handle.figure is figure and handle.force_axes is axes[0]
    assert len(axes[1].patches) >= MAX_LAG
    unit = models[0].units["Fc"]
    assert unit and axes[0].get_ylabel() == f"force k·u [{unit}]"


def test_simulate_with_coulomb_friction_matches_a_fine_step_integration(sim):
    model = _model(k=1.0, J=0.02, B=0.2, Fc=0.3, offset=-0.05)
    u = 0.8 * np.sin(np.arange(4000) / 100.0)  # reverses, and sticks near each reversal
    fine = sim.FrictionAxis(J=0.02, B=0.2, Fc=0.3, offset=-0.05, substeps=400)
    q_ref, v_ref = fine.run(u)
    q, v = simulate(model, u, fs_hz=1000.0)
    assert np.count_nonzero(v == 0.0) > 100
    np.testing.assert_allclose(q, q_ref, atol=2e-4 * np.ptp(q_ref))
    np.testing.assert_allclose(v, v_ref, atol=2e-3 * np.ptp(v_ref))
