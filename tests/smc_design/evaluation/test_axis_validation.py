"""Validation on a described plant: contract, existence checks, baselines, determinism, errors."""

import dataclasses
import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from smcid._common.errors import DataError
from smcid.smc_design.design._gains import Branches, GainDesign
from smcid.smc_design.evaluation._axis_validation import validate_plant
from smcid.smc_design.plant._description import PlantDescription
from smcid.smc_design.reporting._plant_plots import plant_validation_figures


@pytest.fixture(scope="module")
def report(two_axis):
    model, plant, design = two_axis
    return validate_plant(design, plant, monte_carlo=4, seed=3, model=model)


def test_runs_follow_the_validation_contract_then_name_their_disturbance(report, run_keys):
    out = report.to_dict()
    assert list(out) == [
        "schema", "runs", "plant", "trajectory", "monte_carlo", "existence_grid", "checks"
    ]  # fmt: skip
    assert out["schema"] == "smcid.validation/1"
    combos = [(r["controller"], r["disturbance"]) for r in out["runs"]]
    controllers = ("smc", "smc-deadzone", "smc-plain", "pd", "ct")
    kinds = ("worst-case", "random-walk", "steady-load")
    assert combos == [(c, d) for d in kinds for c in controllers for _ in range(3)]
    # every controller and disturbance at 0 %, 50 % and 100 % of the load range
    assert [r["load_share"] for r in out["runs"]] == [0.0, 0.5, 1.0] * 15
    for run in out["runs"]:
        assert list(run) == [*run_keys, "disturbance", "load_share"]
        assert run["payload_kg"] is None and run["ee_max_error_mm"] is None
        assert run["trajectory"] == "plant-moves"
        assert all(len(run[key]) == 2 for key in run_keys[5:])
    mc = out["monte_carlo"]
    assert mc["n_draws"] == 4 and mc["uncertainty_source"] == "model"
    assert mc["J_stderr"] == [5e-4, 0.04]
    assert len(mc["summaries"]) == 15
    json.dumps(out, allow_nan=False)


def test_no_existence_violation_outside_the_band_anywhere(report):
    checks = report.checks()
    assert [c.description for c in checks] == [
        "largest existence-violation share, sliding-mode runs",
        "largest existence-violation share, Monte Carlo",
        "existence violations over the state grid",
        "steady load: input TV at rest, smc / smc-plain, worst axis and load (<= 0.2)",
        "steady load: smc sign changes per s at rest, worst axis and load (<= 50)",
    ]
    assert all(c.passed and c.measured == 0 for c in checks[:3])
    assert all(c.passed for c in checks)
    assert {c.variant for c in report.grid} == {"smc-plain", "smc"}
    assert all(c.n_states > 0 and c.e_max > 0 for c in report.grid)


def test_sliding_mode_tracks_better_than_pd_under_every_disturbance(report):
    by = {(r.controller, r.disturbance): r.metrics for r in report.runs}
    for kind in ("worst-case", "random-walk"):
        smc, pd = by[("smc", kind)], by[("pd", kind)]
        for axis in range(2):
            assert smc.max_error[axis] < 0.5 * pd.max_error[axis]


def test_simulations_stay_inside_the_drive_limit_and_the_range(report):
    for sim in report.simulations:
        for i, axis in enumerate(report.plant.axes):
            assert np.max(np.abs(sim.u[i])) <= axis.u_max
            assert axis.range[0] < sim.q[i].min() and sim.q[i].max() < axis.range[1]
            assert sim.F[i].min() >= axis.F_min and sim.F[i].max() <= axis.F_max


def test_same_seed_gives_the_same_report(two_axis):
    _, plant, design = two_axis
    runs = [
        validate_plant(design, plant, controllers=["smc"], monte_carlo=2, seed=5).to_dict()
        for _ in range(2)
    ]
    assert json.dumps(runs[0]) == json.dumps(runs[1])
    other = validate_plant(design, plant, controllers=["smc"], monte_carlo=2, seed=6).to_dict()
    assert json.dumps(other) != json.dumps(runs[0])


def test_a_design_that_does_not_dominate_the_load_fails_the_checks(two_axis):
    _, plant, design = two_axis
    weak = []
    for axis in design.axes:
        center = 0.5 * (axis.F_max + axis.F_min) / axis.k
        half = 0.3 * (axis.F_max - axis.F_min) / axis.k
        pair = Branches(center - half, center + half)
        weak.append(dataclasses.replace(axis, M1L=pair, M1S=pair))
    weak_design = GainDesign(tuple(weak), design.margin)
    report = validate_plant(weak_design, plant, controllers=["smc-plain"])
    failed = [c.description for c in report.checks() if not c.passed]
    assert failed == [
        "largest existence-violation share, sliding-mode runs",
        "existence violations over the state grid",
    ]


def test_figures_show_every_disturbance_and_the_quiet_law_on_top(report, two_axis):
    figures = plant_validation_figures(report, two_axis[2])
    stems = ("tracking_errors", "control_input", "disturbance", "chattering", "phase_plane")
    assert list(figures) == list(stems)
    for handle in figures.values():
        assert isinstance(handle.figure, Figure) and handle.lines
    # a column per disturbance, a row per axis (panels column by column)
    errors = figures["tracking_errors"].axes
    assert len(errors) == 2 * 3
    assert [panel.get_ylabel() for panel in errors[:2]] == ["e arm (mrad)", "e slide (mm)"]
    texts = [t.get_text() for t in figures["control_input"].figure.texts]
    texts = [t for t in texts if t.startswith("disturbance ")]  # the column heads
    assert texts == [f"disturbance {k}" for k in ("worst-case", "random-walk", "steady-load")]
    # the switching laws are drawn first, so the recommended one is not hidden under them; the
    # plain law, which chatters, is its min-max band beneath the others (not a solid band of
    # lines painted over them)
    panel = figures["control_input"].axes[0]
    labels = [line.get_label() for line in panel.get_lines()]
    assert labels[-1] == "smc"
    bands = [c for c in panel.collections if c.get_label() == "smc-plain (min–max band)"]
    assert bands and max(b.get_zorder() for b in bands) < panel.get_lines()[-1].get_zorder()
    assert "smc-plain (min–max band)" in [t.get_text() for t in panel.get_legend().get_texts()]
    # chattering is judged under the steady load: that column alone
    assert len(figures["chattering"].axes) == 2


def test_a_trajectory_file_replaces_the_moves(two_axis, tmp_path):
    _, plant, design = two_axis
    t = np.linspace(0.0, 1.0, 51)
    path = tmp_path / "move.csv"
    rows = [f"{ti},{0.2 * np.sin(np.pi * ti)},{0.2 + 0.05 * ti}" for ti in t]
    path.write_text("time_s,arm,slide\n" + "\n".join(rows) + "\n")
    report = validate_plant(design, plant, controllers=["smc"], trajectory=path)
    assert report.trajectory.name == str(path)
    assert report.runs[0].trajectory == str(path)
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,arm\n0,0\n1,0\n2,0\n3,0\n")
    with pytest.raises(DataError, match=r"column\(s\) \['slide'\] missing"):
        validate_plant(design, plant, controllers=["smc"], trajectory=bad)


def test_bad_options(two_axis):
    _, plant, design = two_axis
    with pytest.raises(DataError, match=r"^p.json: axis 'slide' of the gains is missing"):
        validate_plant(design, PlantDescription(plant.axes[:1]), source="p.json")
    with pytest.raises(DataError, match=r"controller='lqr' must be one of smc, smc-deadzone"):
        validate_plant(design, plant, controllers=["lqr"])
    with pytest.raises(DataError, match=r"monte_carlo=-1 must be an integer >= 0"):
        validate_plant(design, plant, controllers=["pd"], monte_carlo=-1)
    with pytest.raises(DataError, match=r"hold_s=0.0 must be a finite number > 0"):
        validate_plant(design, plant, hold_s=0.0)


def test_a_model_that_failed_its_identification_fails_the_sign_off(report, two_axis):
    from smcid.identify import IdentifiedModel, quality_verdict

    model, _, _ = two_axis
    own = report.verdict()
    assert report.verdict(model) == own + quality_verdict(model)
    poor = IdentifiedModel(tuple(dataclasses.replace(a, fit_percent=10.0) for a in model.axes))
    verdict = report.verdict(poor)
    assert verdict.exit_code == 3 and verdict.failures[: len(own.failures)] == own.failures
    added = verdict.failures[len(own.failures) :]
    assert len(added) == len(model.axes) and all(
        "fit_percent=10.0 below 50.0 %" in f for f in added
    )
