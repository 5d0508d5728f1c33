"""``smcid validate`` through click's CliRunner: files, stdout, stderr and exit codes."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main


@pytest.fixture(scope="module")
def gains_json(scara_files):
    """D1's design on the built-in robot's true Eq. 6 values (1 % stderrs), shared: read only."""
    return scara_files.gains


def run(*args):
    return CliRunner().invoke(main, ["validate", *map(str, args)])


def test_validate_writes_json_and_plots(gains_json, tmp_path, run_keys):
    out = tmp_path / "val"
    result = run(gains_json, "--controllers", "smc,ct", "--payload", "8", "-o", out)
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
    summary = json.loads(result.stdout)
    assert [r["controller"] for r in summary["runs"]] == ["smc", "ct"]
    assert summary["output_dir"] == str(out)
    data = json.loads((out / "validation.json").read_text())
    assert list(data) == ["schema", "runs", "joint_travel"]
    assert data["schema"] == "smcid.validation/1"
    assert [t["inside"] for t in data["joint_travel"]] == [True, True]
    assert [list(r) for r in data["runs"]] == [run_keys, run_keys]
    assert {r["payload_kg"] for r in data["runs"]} == {8.0}
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted(summary["files"][1:])
    assert "phase_plane_paper-sim_8kg.png" in pngs
    for name in pngs:
        assert (out / name).read_bytes().startswith(b"\x89PNG")


def test_monte_carlo_is_byte_identical_with_the_same_seed(gains_json, tmp_path):
    texts = []
    for name in ("a", "b"):
        result = run(
            gains_json,
            "--controllers",
            "pd",
            "--payload",
            "8",
            "--monte-carlo",
            "2",
            "-o",
            tmp_path / name,
        )
        assert result.exit_code == 0, result.output
        assert result.stderr == ""  # the progress bars stay quiet off a terminal
        texts.append((tmp_path / name / "validation.json").read_bytes())
    assert texts[0] == texts[1]
    data = json.loads(texts[0])
    assert data["monte_carlo"]["n_draws"] == 2
    assert json.loads(result.stdout)["monte_carlo"][0]["controller"] == "pd"


def _bad_gains(tmp_path, text):
    path = tmp_path / "gains.json"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--controllers", "smc,lqr"], "controller='lqr' must be one of smc, smc-deadzone,"),
        (["--controllers", ""], "controller='' must be one of"),
        (["--payload", "-1"], "payload_kg=-1.0 must be a finite number >= 0"),
        (["--payload", "nan"], "payload_kg=nan must be a finite number >= 0"),
        (["--payload", "8", "--payload", "8"], "payloads_kg=[8.0, 8.0] lists a payload twice"),
        (["--monte-carlo", "-3"], "monte_carlo=-3 must be an integer >= 0"),
        (["--trajectory", "nowhere.csv"], "trajectory='nowhere.csv' is neither"),
    ],
)
def test_bad_options_fail_with_one_line_and_no_output(
    gains_json, tmp_path, extra, message, assert_clean_failure
):
    before = gains_json.read_bytes()
    out = tmp_path / "val"
    assert_clean_failure(run(gains_json, *extra, "-o", out), message)
    assert not out.exists()
    assert gains_json.read_bytes() == before


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", "not valid JSON"),
        ('{"schema": "smcid.model/1", "axes": []}', "schema='smcid.model/1' must be"),
        (
            '{"schema": "smcid.gains/1", "convention": "e = q - q_d, s = c*e + de/dt", '
            '"axes": [{"name": "axis1"}]}',
            "missing key(s) k",
        ),
    ],
)
def test_malformed_gains_fail_with_one_line_and_no_output(
    tmp_path, text, message, assert_clean_failure
):
    path = _bad_gains(tmp_path, text)
    out = tmp_path / "val"
    assert_clean_failure(run(path, "-o", out), message)
    assert not out.exists()
    assert path.read_text(encoding="utf-8") == text


def test_gains_with_wrong_axis_count_fail(gains_json, tmp_path):
    """Gains of some robot axes run with the others held; two unknown axes cannot."""
    data = json.loads(gains_json.read_text())
    data["axes"] = [dict(a, name=f"x{i}") for i, a in enumerate(data["axes"][:2])]
    path = _bad_gains(tmp_path, json.dumps(data))
    result = run(path, "-o", tmp_path / "val")
    assert result.exit_code == 1
    assert result.stderr.splitlines() == [
        "Error: gains have 2 axes (x0, x1), the robot has 4; gains of some axes must name them "
        "axis1, axis2, axis3, axis4"
    ]


def test_missing_gains_file_is_a_usage_error(tmp_path):
    result = run(tmp_path / "absent.json", "-o", tmp_path / "val")
    assert result.exit_code == 2
    assert "does not exist" in result.stderr
    assert not (tmp_path / "val").exists()


# --- smcid design --report (the option is D2's; the rest of the command is D1's) ---------------


def test_design_report_writes_html_markdown_and_gains(tmp_path, scara_files):
    model_path = scara_files.model
    report = tmp_path / "out" / "report.html"
    gains = tmp_path / "gains.json"
    result = CliRunner().invoke(
        main, ["design", str(model_path), "-o", str(gains), "--report", str(report)]
    )
    assert result.exit_code == 0, result.output
    assert f"Report: {report} and report.md" in result.stderr.splitlines()
    text = report.read_text(encoding="utf-8")
    assert "<h2>Validation in simulation</h2>" in text and "data:image/png;base64," in text
    assert (tmp_path / "out" / "report.md").read_text(encoding="utf-8").startswith("# smcid")
    assert json.loads(gains.read_text())["schema"] == "smcid.gains/1"


def test_design_report_is_not_written_when_the_design_fails(tmp_path, scara_files):
    model_path = scara_files.model
    report = tmp_path / "report.html"
    result = CliRunner().invoke(
        main,
        ["design", str(model_path), "--trajectory", "nowhere.csv", "--report", str(report)],
    )
    assert result.exit_code == 1
    assert len(result.stderr.splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def fast_move_csv(tmp_path_factory, scara_params):
    """The paper-sim line run 3x faster (1/3 s), as a trajectory CSV at 1 kHz."""
    from smcid.smc_design.plant._kinematics import Pose
    from smcid.smc_design.plant._trajectory import cartesian_line

    start = Pose.from_mm_deg(250.0, 100.0, 20.0, 40.0)
    end = Pose.from_mm_deg(250.0, -100.0, 200.0, -40.0)
    move = cartesian_line(scara_params, start, end, 1.0 / 3.0, name="paper-sim-3x")
    t = np.arange(0, 334) * 1e-3
    q = move.sample(t).q
    rows = [f"{ti:.3f}," + ",".join(f"{v:.17g}" for v in q[:, i]) for i, ti in enumerate(t)]
    path = tmp_path_factory.mktemp("fast") / "fast.csv"
    path.write_text("time_s,q1,q2,q3,q4\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return path


def test_gains_replayed_on_a_3x_faster_move_warn_and_exit_3(gains_json, fast_move_csv, tmp_path):
    out = tmp_path / "val"
    result = run(
        gains_json, "--trajectory", fast_move_csv, "--controllers", "smc", "--payload", "0",
        "-o", out,
    )  # fmt: skip
    assert result.exit_code == 3, result.output
    assert (out / "validation.json").is_file(), "the result is written before the check fails"
    warnings = [line for line in result.stderr.splitlines() if line.startswith("Warning: ")]
    # every axis moves 3x faster (9x the acceleration): speed and acceleration warned per axis
    for axis in ("axis1", "axis2", "axis3", "axis4"):
        speed = [w for w in warnings if w.startswith(f"Warning: {axis}: |dq_d| reaches")]
        accel = [w for w in warnings if w.startswith(f"Warning: {axis}: |ddq_d| reaches")]
        assert len(speed) == 1 and len(accel) == 1, result.stderr
        assert "(3.00x)" in speed[0] and "(9.0" in accel[0]
    assert "m/s on" in next(w for w in warnings if "axis3: |dq_d|" in w)
    assert "the sampled-data band was computed for" in warnings[0]
    errors = [line for line in result.stderr.splitlines() if line.startswith("Error: ")]
    assert len(errors) == 1 and "Validation check(s) failed" in errors[0] and "rate(s)" in errors[0]
    data = json.loads((out / "validation.json").read_text())
    assert len(data["warnings"]) == len(warnings)
    assert json.loads(result.stdout)["warnings"] == data["warnings"]


def test_gains_without_a_layer_warn_what_smc_runs(gains_json, tmp_path):
    data = json.loads(gains_json.read_text())
    del data["smc_law"]
    old = tmp_path / "old_gains.json"
    old.write_text(json.dumps(data))
    result = run(old, "--controllers", "pd", "--payload", "0", "-o", tmp_path / "val")
    assert result.exit_code == 0, result.output
    assert result.stderr.startswith("Warning: these gains carry no boundary layer")
    assert "continuous dead zone of Fig. 18" in result.stderr
