"""The friction families on logs simulated independently of smcid (the conftest's fine-step
integrator): a PD loop with reversals, a 1e-5 rad encoder, position noise and a force
disturbance 30 dB below the drive force.

For each family (Coulomb, asymmetric, Stribeck) ``--friction auto`` picks the true one in at
least 95 % of 40 seeds and never a richer one on a Coulomb truth in more than 5 %; where it
picks the true family, J and the mean viscous slope are within 1 %, the Coulomb levels and
the viscous slopes per direction within 3 %, the breakaway levels within 5 % and vs within
15 %, and the quality check passes.
"""

import numpy as np
import pytest

from smcid.identify._estimate import identify_axis
from smcid.identify._quality import quality_failures

SEEDS = 40
#: The logs: 60 s, a reference of 0.5 rad RMS (speeds of the order of a few vs).
LOG = dict(seconds=60.0, reference_rad=0.5, snr_db=30.0)
RICHER = {"coulomb": ("asymmetric", "stribeck"), "asymmetric": ("stribeck",), "stribeck": ()}


def _errors(model, truth):
    """Relative errors of the family's parameters (as the truth names them)."""
    curve = model.friction_curve()
    levels = {"pos": curve.Fc_pos + curve.offset, "neg": curve.Fc_neg - curve.offset}
    truth_levels = {
        "pos": truth["Fc_pos"] + truth["offset"],
        "neg": truth["Fc_neg"] - truth["offset"],
    }
    out = {
        "J": model.J / truth["J"] - 1,
        "B": model.B / (0.5 * (truth["Fv_pos"] + truth["Fv_neg"])) - 1,
        "Fv_pos": curve.Fv_pos / truth["Fv_pos"] - 1,
        "Fv_neg": curve.Fv_neg / truth["Fv_neg"] - 1,
        "Fc_pos": levels["pos"] / truth_levels["pos"] - 1,
        "Fc_neg": levels["neg"] / truth_levels["neg"] - 1,
    }
    if "vs" in truth and curve.vs is not None:
        out["Fs_pos"] = (curve.static_pos + curve.offset) / (truth["Fs_pos"] + truth["offset"]) - 1
        out["Fs_neg"] = (curve.static_neg - curve.offset) / (truth["Fs_neg"] - truth["offset"]) - 1
        out["vs"] = curve.vs / truth["vs"] - 1
    return out


LIMITS = {"J": 0.01, "B": 0.01, "Fv_pos": 0.03, "Fv_neg": 0.03, "Fc_pos": 0.03, "Fc_neg": 0.03,
          "Fs_pos": 0.05, "Fs_neg": 0.05, "vs": 0.15}  # fmt: skip


def _outcomes(friction_sim, family, seeds):
    truth = friction_sim.truths[family]
    rows = []
    for seed in range(seeds):
        run = friction_sim.friction_log(truth, seed=seed, **LOG)
        model = identify_axis(friction_sim.as_log(run))
        rows.append(
            dict(
                family=model.friction_family,
                errors=_errors(model, truth),
                failures=quality_failures(model),
                selection=model.friction["selection"],
            )
        )
    return rows


def _check(rows, family):
    picked = [row["family"] for row in rows]
    assert picked.count(family) >= 0.95 * len(rows), picked
    richer = sum(p in RICHER[family] for p in picked)
    assert richer <= 0.05 * len(rows), picked
    for seed, row in enumerate(rows):
        if row["family"] != family:
            continue
        for name, error in row["errors"].items():
            assert abs(error) <= LIMITS[name], (family, seed, name, error)
        assert not row["failures"], (family, seed, row["failures"])


@pytest.mark.slow
@pytest.mark.parametrize("family", ["coulomb", "asymmetric", "stribeck"])
def test_auto_picks_the_true_family_and_its_parameters_in_40_seeds(friction_sim, family):
    _check(_outcomes(friction_sim, family, SEEDS), family)


@pytest.mark.parametrize("family", ["coulomb", "asymmetric", "stribeck"])
def test_auto_picks_the_true_family_on_three_seeds(friction_sim, family):
    rows = _outcomes(friction_sim, family, 3)
    _check(rows, family)
    selection = rows[0]["selection"]
    assert selection["chosen"] == family
    assert [c["family"] for c in selection["candidates"]] == ["coulomb", "asymmetric", "stribeck"]
    taken = [c for c in selection["candidates"] if c["taken"]]
    assert [c["family"] for c in taken] == [family]
    if family != "coulomb":
        assert taken[0]["gain"] >= 0.01 and taken[0]["t"] > 2.4


def test_a_stribeck_truth_fitted_as_stribeck_reports_its_search(friction_sim):
    truth = friction_sim.truths["stribeck"]
    run = friction_sim.friction_log(truth, seed=7, **LOG)
    model = identify_axis(friction_sim.as_log(run), friction="stribeck")
    block = model.friction
    assert block["family"] == "stribeck" and block["at_bound"] == []
    search = block["vs_search"]
    assert min(search["grid"]) <= truth["vs"] <= max(search["grid"])
    params = block["parameters"]
    # The Jacobian's standard errors are defined and the estimate sits within 4 of them.
    for name in ("Fs_pos", "Fs_neg", "vs"):
        assert params[f"{name}_stderr"] is not None and params[f"{name}_stderr"] > 0
    assert abs(params["vs"] - truth["vs"]) <= 4 * params["vs_stderr"]
    curve = model.friction_curve()
    assert curve.vs == pytest.approx(params["vs"])
    low, high = curve.holding_range()
    assert low == pytest.approx(-truth["Fs_neg"], rel=0.05)
    assert high == pytest.approx(truth["Fs_pos"], rel=0.05)


def test_a_coulomb_truth_fitted_as_stribeck_holds_the_rises_at_their_bound(friction_sim):
    truth = friction_sim.truths["coulomb"]
    run = friction_sim.friction_log(truth, seed=3, **LOG)
    model = identify_axis(friction_sim.as_log(run), friction="stribeck")
    block = model.friction
    # No breakaway above the Coulomb level in the data: either rise at its bound or small.
    params = block["parameters"]
    for side in ("pos", "neg"):
        rise = params[f"Fs_{side}"] - params[f"Fc_{side}"]
        assert rise >= 0.0
        assert rise <= 0.05 * params[f"Fc_{side}"] or f"Fs_{side}" in block["at_bound"]
    assert np.isfinite(model.J) and abs(model.J / truth["J"] - 1) <= 0.01
