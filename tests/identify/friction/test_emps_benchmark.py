"""The EMPS positioning-axis benchmark (a real closed-loop axis, 1 kHz): the published IDIM-LS
values reproduced with the published conventions, and what the defaults choose.

The benchmark's files are read from ``SMCID_EMPS_DIR`` (default: the project's CI copy). They
must be there: these tests fail, not skip, without them.
"""

import json
import os
from pathlib import Path

import pytest
from click.testing import CliRunner

from smcid.cli import main

DATA = Path(os.environ.get("SMCID_EMPS_DIR", "/work/shared/benchmarks/emps"))
GTAU = 35.15065188248547  # N/V, the file's drive gain
#: Published IDIM-LS values and their standard errors (the benchmark's reference models).
SYMMETRIC = {"J": (95.1089, 0.1085), "B": (203.5034, 1.146), "Fc": (20.3935, 0.101),
             "offset": (-3.1648, 0.044)}  # fmt: skip
ASYMMETRIC = {"J": (95.1540, 0.0827), "Fv_pos": (166.7061, 1.2326), "Fv_neg": (240.4236, 1.2346),
              "Fc_pos": (20.1440, 0.1088), "Fc_neg": (20.6277, 0.1091)}  # fmt: skip


def _identify(*options):
    path = DATA / "DATA_EMPS.mat"
    assert path.is_file(), f"the EMPS benchmark file {path} is missing (set SMCID_EMPS_DIR)"
    args = [
        "identify", str(path), "--time-col", "t", "--input-col", "vir", "--output-col", "qm",
        "--gain", str(GTAU), "--output-unit", "m", "--input-unit", "V", *options,
    ]  # fmt: skip
    res = CliRunner().invoke(main, args, catch_exceptions=False)
    assert res.exit_code in (0, 3), res.stderr
    return res, json.loads(res.stdout)["axes"][0]


def _sigmas(values, published):
    return {name: (values[name] - mean) / sigma for name, (mean, sigma) in published.items()}


def test_the_published_symmetric_values_with_the_published_conventions():
    _, axis = _identify("--friction", "coulomb", "--input-timing", "sample", "--zero-velocity", "0")
    moves = _sigmas(axis, SYMMETRIC)
    assert all(abs(m) <= 1.0 for m in moves.values()), moves


def test_the_published_asymmetric_values_with_the_published_recipe():
    _, axis = _identify(
        "--friction", "asymmetric", "--input-timing", "sample", "--zero-velocity", "0",
        "--cutoff-hz", "100",
    )  # fmt: skip
    block = axis["friction"]
    assert block["family"] == "asymmetric"
    values = {"J": axis["J"], **block["parameters"]}
    moves = _sigmas(values, ASYMMETRIC)
    assert all(abs(m) <= 1.0 for m in moves.values()), moves
    # The identifiable levels carry the offset: the curve has none of its own.
    assert block["curve"]["offset"] == 0.0
    assert block["curve"]["Fc_pos"] == pytest.approx(block["parameters"]["Fc_pos"])


def test_the_textbook_conventions_land_near_the_published_values_or_name_the_friction():
    res, axis = _identify("--input-timing", "sample", "--friction", "coulomb")
    moves = _sigmas(axis, SYMMETRIC)
    sensitivity = axis["diagnostics"]["sensitivity"]
    if any(abs(m) > 2.0 for m in moves.values()):
        # Only for the friction model's inadequacy (the axis' friction is asymmetric).
        assert res.exit_code == 3 and sensitivity["causes"] == ["zero_velocity"], moves
        assert not axis["diagnostics"]["delay_check"]["failed"]
    assert sensitivity["total_stderr"]["J"] <= 0.02 * axis["J"]
    # The exclusion drops rows where the velocity is near zero, not the rows beside them.
    diagnostics = axis["diagnostics"]
    assert diagnostics["zero_velocity_rows_share"] <= 0.1
    assert diagnostics["zero_velocity_samples_share"] == pytest.approx(0.02, abs=0.01)


@pytest.fixture(scope="module")
def defaults():
    """``smcid identify`` on the identification run with the defaults (columns, gain, units)."""
    return _identify()


def test_the_defaults_choose_the_asymmetric_family_by_cross_validation(defaults):
    _, axis = defaults
    block = axis["friction"]
    assert block["family"] == "asymmetric"
    taken = [c for c in block["selection"]["candidates"] if c["taken"]]
    assert [c["family"] for c in taken] == ["asymmetric"]
    assert taken[0]["gain"] > 0.4 and taken[0]["t"] > 5
    parameters = [k for k in block["parameters"] if not k.endswith("_stderr")]
    assert 1 + len(parameters) <= 8
    assert all(block["parameters"][f"{k}_stderr"] is not None for k in parameters)


#: The issue's target on the benchmark's metric (validation run, open loop), m.
TARGET_RMSE_M = 4.0e-3


def _simulation_rmse(model_json, tmp_path):
    """``smcid compare MODEL --simulate`` on the validation run: the benchmark's metric (open
    loop from the logged force, state from the first 20 samples, RMSE of qm after them)."""
    path = tmp_path / "model.json"
    path.write_text(model_json)
    args = [
        "compare", str(path), str(DATA / "DATA_EMPS_PULSES.mat"), "--time-col", "t",
        "--input-col", "vir", "--output-col", "qm", "--output-unit", "m", "--input-unit", "V",
        "--simulate", "--init-samples", "20",
    ]  # fmt: skip
    res = CliRunner().invoke(main, args, catch_exceptions=False)
    assert res.exit_code in (0, 3), res.stderr
    return json.loads(res.stdout)["axes"][0]["simulation_rmse"]


def test_the_defaults_meet_the_target_or_exit_3_for_material_reasons(defaults, tmp_path):
    """Identification run -> validation run with the defaults: exit 0 only with the target met;
    an exit 3 only for moves that are material by the check's own rule."""
    res, axis = defaults
    rmse = _simulation_rmse(res.stdout, tmp_path)
    if res.exit_code == 0:
        assert rmse <= TARGET_RMSE_M, rmse
    sensitivity = axis["diagnostics"]["sensitivity"]
    if res.exit_code == 3:
        assert sensitivity["failed"], res.stderr
        for failure in sensitivity["failures"]:
            assert abs(failure["move"]) > failure["limit"], failure
            assert failure["sigmas"] > sensitivity["max_move_sigmas"], failure
    # The defaults run no output-error refinement; a failure near zero velocity names it.
    assert "output_error" not in axis["diagnostics"] and axis["estimator"] == "ls"
    if "zero_velocity" in sensitivity["causes"]:
        assert "--estimator output-error" in res.stderr
    parameters = [k for k in axis["friction"]["parameters"] if not k.endswith("_stderr")]
    assert 1 + len(parameters) <= 8


@pytest.mark.slow  # the refinement simulates the log many times (about 6 s of CPU)
def test_the_output_error_opt_in_is_taken_only_where_it_predicts_better(tmp_path):
    res, axis = _identify("--estimator", "output-error")
    record = axis["diagnostics"]["output_error"]
    assert record["rmse"] > 0 and record["start_rmse"] > 0 and record["cv_t"] is not None
    assert (axis["estimator"] == "output-error") == record["taken"]
    if res.exit_code == 0:
        assert _simulation_rmse(res.stdout, tmp_path) <= TARGET_RMSE_M
    else:
        assert "remedy" not in axis["diagnostics"]["sensitivity"]  # it was tried
