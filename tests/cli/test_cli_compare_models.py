"""smcid compare MODEL.json... LOG...: several models on one footing, ranked; --simulate."""

import json
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main

ROOT = Path(__file__).resolve().parents[2]


def _emps_dir() -> Path:
    """The positioning-axis benchmark files: $SMCID_EMPS_DIR, else shared/benchmarks/emps beside
    the repository (or beside the folder holding its worktrees). Never skipped: CI has them."""
    if os.environ.get("SMCID_EMPS_DIR"):
        return Path(os.environ["SMCID_EMPS_DIR"])
    for base in (*ROOT.parents, Path("/work")):  # /work: the other EMPS tests' default
        candidate = base / "shared" / "benchmarks" / "emps"
        if candidate.is_dir():
            return candidate
    return ROOT.parent / "shared" / "benchmarks" / "emps"


EMPS_COLS = ["--time-col", "t", "--input-col", "vir", "--output-col", "qm", "--output-unit", "m"]
EMPS_COLS += ["--axis", "emps"]
GTAU = 35.15065188248547  # N/V, the benchmark's drive gain


def _model_file(path, *, J, B, Fc, offset, k=1.0, timing="held", linear=False, name="axis1"):
    units = (
        {"J": "kg", "B": "N*s/m", "Fc": "N", "offset": "N"}
        if linear
        else {"J": "kg*m^2", "B": "N*m*s/rad", "Fc": "N*m", "offset": "N*m"}
    )
    axis = {
        "name": name, "method": "reference", "k": k, "J": J, "J_stderr": None, "B": B,
        "B_stderr": None, "Fc": Fc, "Fc_stderr": None, "offset": offset,
        "offset_stderr": None, "delay_s": 0.0, "fit_percent": None, "fs_hz": 1000.0,
        "n_samples": 0, "units": units, "warnings": [], "input_timing": timing,
        "input_unit": "V" if k != 1.0 else "N*m",
    }  # fmt: skip
    path.write_text(json.dumps({"schema": "smcid.model/1", "axes": [axis]}))
    return path


@pytest.fixture(scope="module")
def closed_loop_csv(tmp_path_factory):
    from tests.identify.test_compare_ranking import TRUTHS, closed_loop_log

    log = closed_loop_log(TRUTHS["coulomb"], seed=7)
    path = tmp_path_factory.mktemp("logs") / "fresh.csv"
    t = np.arange(log.n_samples) / log.fs_hz
    np.savetxt(path, np.column_stack([t, log.u, log.y]), delimiter=",", header="time_s,u,q",
               comments="", fmt="%.12g")  # fmt: skip
    return path


COLS = ["--input-col", "u", "--output-col", "q", "--input-unit", "N*m"]


def test_two_models_are_ranked_with_a_paired_test(tmp_path, closed_loop_csv):
    true = _model_file(tmp_path / "true.json", J=0.05, B=0.4, Fc=0.5, offset=0.1)
    heavy = _model_file(tmp_path / "heavy.json", J=0.06, B=0.4, Fc=0.5, offset=0.1)
    out = tmp_path / "compare.json"
    args = ["compare", str(heavy), str(true), str(closed_loop_csv), *COLS, "-o", str(out)]
    result = CliRunner().invoke(main, args)
    # The best-ranked model (the true one) passes: exit 0 though the other fails.
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    ranking = document["ranking"][0]
    assert [e["source"] for e in ranking["order"]] == [str(true), str(heavy)]
    assert ranking["metric"] == "force" and ranking["pairs"][0]["significant"] is True
    assert document["axes"] == document["models"][0]["axes"]  # the first model given
    assert document["models"][0]["axes"][0]["residual"]["test"]["failed_terms"] == ["J"]
    assert "force RMS error, best first: " + str(true) in result.stderr
    prefilters = {json.dumps(m["axes"][0]["prefilter"]) for m in document["models"]}
    assert len(prefilters) == 1  # one footing, fixed by the log


def test_simulate_ranks_by_the_open_loop_error_and_records_the_init_samples(
    tmp_path, closed_loop_csv
):
    true = _model_file(tmp_path / "true.json", J=0.05, B=0.4, Fc=0.5, offset=0.1)
    lossy = _model_file(tmp_path / "lossy.json", J=0.05, B=0.6, Fc=0.5, offset=0.1)
    args = ["compare", str(lossy), str(true), str(closed_loop_csv), *COLS, "--simulate"]
    result = CliRunner().invoke(main, [*args, "--init-samples", "40"])
    document = json.loads(result.stdout)
    assert document["metric"] == "simulation"
    assert document["ranking"][0]["order"][0]["source"] == str(true)
    entry = document["models"][1]["axes"][0]
    assert entry["init_samples"] == 40 and entry["simulation_unit"] == "rad"
    assert entry["simulation_rmse"] == pytest.approx(document["ranking"][0]["order"][0]["rmse"])


def test_a_compare_without_a_model_or_a_log_is_a_usage_error(tmp_path, closed_loop_csv):
    true = _model_file(tmp_path / "true.json", J=0.05, B=0.4, Fc=0.5, offset=0.1)
    for args in ([str(true)], [str(closed_loop_csv)]):
        result = CliRunner().invoke(main, ["compare", *args, *COLS])
        assert result.exit_code == 2
        assert "compare needs at least one MODEL.json and one LOG" in result.stderr


def test_a_bad_prefilter_cutoff_is_one_line(tmp_path, closed_loop_csv):
    true = _model_file(tmp_path / "true.json", J=0.05, B=0.4, Fc=0.5, offset=0.1)
    args = ["compare", str(true), str(closed_loop_csv), *COLS, "--cutoff-hz", "900"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert "cutoff_hz=900.0 must be inside (0, 500) Hz" in result.stderr


@pytest.fixture(scope="module")
def emps_models(tmp_path_factory):
    folder = tmp_path_factory.mktemp("emps")
    published = _model_file(
        folder / "published.json", J=95.1089, B=203.5034, Fc=20.3935, offset=-3.1648, k=GTAU,
        timing="sample", linear=True, name="emps",
    )  # fmt: skip
    default = folder / "default.json"
    identify = ["identify", str(_emps_dir() / "DATA_EMPS.mat"), *EMPS_COLS, "--gain", str(GTAU)]
    # The Coulomb model without the rows below 0.02 m/s: B 192 N s/m, what the defaults fitted
    # before the friction families (the defaults now choose the asymmetric family).
    coulomb = ["--friction", "coulomb", "--zero-velocity", "0.02"]
    result = CliRunner().invoke(main, [*identify, *coulomb, "-o", str(default)])
    assert default.is_file(), result.output
    return published, default


def test_benchmark_simulation_error_of_the_published_model_matches_the_benchmarks_figure(
    emps_models,
):
    """On the validation run, the published 4-parameter model scores about 8.3 mm open loop
    (the benchmark's figure, computed independently, with stiction); the default Coulomb model
    scores far worse, which the force fit does not show."""
    published, default = emps_models
    validation = str(_emps_dir() / "DATA_EMPS_PULSES.mat")
    args = ["compare", str(published), str(default), validation, *EMPS_COLS, "--simulate"]
    result = CliRunner().invoke(main, args)
    document = json.loads(result.stdout)
    ours = {m["source"]: m["axes"][0] for m in document["models"]}
    assert 1000 * ours[str(published)]["simulation_rmse"] == pytest.approx(8.3, abs=0.3)
    assert ours[str(default)]["simulation_rmse"] > 2.0 * ours[str(published)]["simulation_rmse"]
    gap = abs(ours[str(default)]["force_fit_percent"] - ours[str(published)]["force_fit_percent"])
    assert gap < 0.5  # the force fit hardly tells them apart
    pair = document["ranking"][0]["pairs"][0]
    assert pair["a"] == str(published) and pair["significant"] is True
    # A symmetric model on this axis misses its asymmetric friction, and the test says so.
    failed = set(ours[str(published)]["residual"]["test"]["failed_terms"])
    assert {"Fv_pos", "Fv_neg"} <= failed
    assert result.exit_code == 3
