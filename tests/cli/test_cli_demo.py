"""`smcid demo`: the whole chain on the built-in SCARA, scored against the virtual robot's truth."""

import json
import shutil

import pytest
from click.testing import CliRunner

from smcid.cli import main

pytestmark = pytest.mark.slow  # the module's fixture runs the whole demo

STABLE_FILES = ("model.json", "gains.json", "validation/validation.json", "summary.json")


@pytest.fixture(scope="module")
def demo_runs(tmp_path_factory, demo_run):
    """The demo run twice into the same folder (the session's run, then again into a copy of
    its folder); the bytes of its JSON files after each run."""
    out = tmp_path_factory.mktemp("demo") / "out"
    shutil.copytree(demo_run.folder, out)
    runs = [(demo_run, {name: (out / name).read_bytes() for name in STABLE_FILES})]
    result = CliRunner().invoke(main, ["demo", "-o", str(out)])
    runs.append((result, {name: (out / name).read_bytes() for name in STABLE_FILES}))
    return out, runs


def test_demo_succeeds_with_table_on_stdout_and_progress_on_stderr(demo_runs):
    _, runs = demo_runs
    result, _ = runs[0]
    assert result.exit_code == 0, result.stderr
    assert "Identification" in result.stdout and "Validation" in result.stdout
    for axis in ("axis1", "axis2", "axis3", "axis4"):
        assert axis in result.stdout
        assert axis in result.stderr
    assert "Report" in result.stderr


def test_demo_identifies_the_virtual_robot(demo_runs):
    out, _ = demo_runs
    summary = json.loads((out / "summary.json").read_text())
    assert summary["schema"] == "smcid.demo/1"
    for score in summary["identification"]:
        assert score["method"] == "sigcomp"
        assert abs(score["J_error_percent"]) < 0.5, score
        assert abs(score["B_error_percent"]) < 0.5, score
        assert score["Fc"] == pytest.approx(score["Fc_true"], rel=0.05), score
        assert score["offset"] == pytest.approx(score["offset_true"], abs=0.05), score


def test_demo_runs_every_axis_inside_its_joint_range_and_says_so(demo_runs):
    out, runs = demo_runs
    summary = json.loads((out / "summary.json").read_text())
    for score in summary["identification"]:
        assert score["inside_joint_ranges"] is True, score
        travel = score["travel"]
        assert travel["inside"] and travel["name"] == score["name"]
        assert travel["range"][0] <= travel["min"] < travel["max"] <= travel["range"][1]
        sidecar = json.loads((out / f"logs/{score['name']}.truth.json").read_text())
        assert sidecar["joint_travel"]["inside"] is True
    table = runs[0][0].stdout
    assert "Travel of each excited axis against its joint range" in table
    assert table.count("all joints inside") == 4


def test_demo_gains_beat_computed_torque_with_payload(demo_runs):
    out, _ = demo_runs
    errors = json.loads((out / "summary.json").read_text())["validation"]["ee_max_error_mm"]
    assert json.loads((out / "summary.json").read_text())["validation"]["payloads_kg"] == [
        0.0, 2.0, 4.0, 6.0, 8.0
    ]  # fmt: skip
    smc_0kg, smc_8kg = errors["smc"][0], errors["smc"][-1]
    assert smc_8kg <= 1.0
    assert smc_8kg <= 1.5 * smc_0kg
    assert errors["ct"][-1] >= 5.0 * smc_8kg
    assert errors["pd"][-1] > smc_8kg


def test_demo_writes_every_listed_file_and_no_temporaries(demo_runs):
    out, _ = demo_runs
    listed = json.loads((out / "summary.json").read_text())["files"]
    for name in listed:
        assert (out / name).is_file(), name
    assert not [p for p in out.rglob(".*") if p.is_file()]
    html = (out / "report.html").read_text()
    assert "<img" in html and "data:image/png;base64," in html
    written = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}
    assert written == set(listed)  # and every file written is listed


def test_demo_checks_the_model_on_fresh_runs_and_the_report_shows_it(demo_runs):
    out, runs = demo_runs
    compare = json.loads((out / "compare.json").read_text())
    summary = json.loads((out / "summary.json").read_text())
    assert compare["schema"] == "smcid.compare/1"
    assert summary["comparison"] == compare["axes"]
    assert [a["name"] for a in compare["axes"]] == ["axis1", "axis2", "axis3", "axis4"]
    for axis in compare["axes"]:
        assert axis["residual"]["white"] is True, axis
        assert axis["force_fit_percent"] > 95.0, axis
        fresh = (out / f"logs/{axis['name']}.check.csv").read_bytes()
        assert fresh != (out / f"logs/{axis['name']}.csv").read_bytes()
    assert runs[0][0].stdout.count("residual white") == 4
    markdown = (out / "report.md").read_text()
    assert "Not run for this report" not in markdown
    assert markdown.count("Residual test (smcid compare)") == 4


def test_demo_rerun_into_same_folder_is_safe_and_byte_identical(demo_runs):
    out, runs = demo_runs
    (first, before), (second, after) = runs
    assert second.exit_code == 0, second.stderr
    # The same table; the list of files names the folder, the copy's for the rerun.
    assert second.stdout == first.stdout.replace(str(first.folder), str(out))
    assert before == after


def test_demo_into_a_file_is_a_usage_error(tmp_path):
    target = tmp_path / "not_a_dir"
    target.write_text("keep me")
    result = CliRunner().invoke(main, ["demo", "-o", str(target)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert target.read_text() == "keep me"


def test_demo_outputs_feed_the_other_commands(demo_runs, tmp_path):
    out, _ = demo_runs
    runner = CliRunner()
    plot = tmp_path / "bode.svg"
    bode = runner.invoke(
        main,
        [
            "bode",
            str(out / "model.json"),
            str(out / "logs/axis3.csv"),
            "--time-col", "time_s", "--input-col", "u3", "--output-col", "q3",
            "--axis", "axis3", "--output-kind", "position", "--output-unit", "m",
            "--reference", str(out / "truth_model.json"),
            "-o", str(plot),
        ],
    )  # fmt: skip
    assert bode.exit_code == 0, bode.stderr
    assert plot.read_text().lstrip().startswith("<?xml")
    exported = runner.invoke(main, ["export-c", str(out / "gains.json"), "-o", str(tmp_path)])
    assert exported.exit_code == 0, exported.stderr
    assert (tmp_path / "smcid_controller.c").is_file()
