"""``smcid excite`` through click's CliRunner: files, stdout, stderr and exit codes."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.sigcomp._signals import load_signal, oatsp


def run(*args):
    return CliRunner().invoke(main, ["excite", *args])


def test_excite_writes_csv_and_sidecar_that_rebuild_the_signal(tmp_path):
    out = tmp_path / "signal.csv"
    result = run(
        "-o",
        str(out),
        "--n-samples",
        "512",
        "--stretch",
        "100",
        "--bias",
        "0.5",
        "--periods",
        "3",
        "--warmup",
        "2",
        "--amplitude",
        "2",
        "--fs",
        "2000",
        "--seed",
        "4",
    )
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
    summary = json.loads(result.stdout)
    assert summary["total_samples"] == 5 * 512 and summary["signal_json"].endswith("signal.json")
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert out.read_text().splitlines()[0] == "time_s,u"
    expected = oatsp(512, 100, fs_hz=2000.0, amplitude=2.0, bias=0.5, periods=3, warmup=2, seed=4)
    assert np.array_equal(table[:, 1], expected.waveform())
    assert np.array_equal(table[:, 0], expected.time_s())
    sidecar = load_signal(tmp_path / "signal.json")
    assert sidecar == expected
    assert json.loads((tmp_path / "signal.json").read_text())["schema"] == "smcid.signal/1"


def test_excite_is_deterministic(tmp_path):
    texts = []
    for name in ("a.csv", "b.csv"):
        assert run("-o", str(tmp_path / name), "--n-samples", "256").exit_code == 0
        texts.append((tmp_path / name).read_text())
    assert texts[0] == texts[1]


def test_excite_log_sweep(tmp_path):
    out = tmp_path / "sweep.csv"
    result = run(
        "-o", str(out), "--kind", "log", "--n-samples", "4096", "--f-start", "2", "--f-stop", "200"
    )
    assert result.exit_code == 0, result.output
    sig = load_signal(tmp_path / "sweep.json")
    assert sig.kind == "log" and sig.f_stop_hz == 200.0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--n-samples", "1023"], "n_samples=1023 must be an even integer"),
        (["--stretch", "2048"], "stretch=2048 must be < n_samples/2 = 2048"),
        (["--stretch", "0"], "stretch=0 must be >= 1"),
        (["--fs", "0"], "fs_hz=0.0 must be > 0"),
        (["--periods", "0"], "periods=0 must be >= 1"),
        (["--warmup", "-1"], "warmup=-1 must be >= 0"),
        (["--amplitude", "-1"], "amplitude=-1.0 must be > 0"),
        (["--n-samples", "10000000000"], "n_samples=10000000000 with warmup=1 and periods=4"),
        (["--kind", "log", "--f-start", "1", "--f-stop", "600"], "f_stop_hz=600.0 must be in"),
    ],
)
def test_bad_parameters_give_one_line_exit_1_and_no_files(tmp_path, args, message):
    result = run("-o", str(tmp_path / "signal.csv"), *args)
    assert result.exit_code == 1
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"Error: {message}")
    assert "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--kind", "pink"], "'pink' is not one of 'oatsp', 'log'"),
        (["--stretch", "2.5"], "'2.5' is not a valid integer"),
        (["--kind", "log", "--f-stop", "100"], "--f-start is required with --kind log"),
        (["--f-start", "3"], "--f-start applies to --kind log only"),
        (
            ["--kind", "log", "--stretch", "3", "--f-start", "1", "--f-stop", "9"],
            "--stretch applies to --kind oatsp only",
        ),
    ],
)
def test_usage_errors_exit_2_and_write_nothing(tmp_path, args, message):
    result = run("-o", str(tmp_path / "signal.csv"), *args)
    assert result.exit_code == 2
    assert message in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_output_named_json_is_refused(tmp_path):
    result = run("-o", str(tmp_path / "signal.json"))
    assert result.exit_code == 2 and "sidecar would overwrite it" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_output_is_required():
    result = run()
    assert result.exit_code == 2 and "Missing option '-o'" in result.stderr


def test_existing_files_survive_a_failed_run(tmp_path):
    out = tmp_path / "signal.csv"
    assert run("-o", str(out), "--n-samples", "64").exit_code == 0
    before = out.read_text(), (tmp_path / "signal.json").read_text()
    result = run("-o", str(out), "--n-samples", "63")
    assert result.exit_code == 1
    assert (out.read_text(), (tmp_path / "signal.json").read_text()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["signal.csv", "signal.json"]


def test_unwritable_output_is_one_line_naming_the_path(tmp_path):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("keep")
    result = run("-o", str(blocker / "signal.csv"))
    assert result.exit_code == 2
    assert result.stderr.splitlines()[-1] == (
        f"Error: -o/--output {blocker / 'signal.csv'}: {blocker} is a file, not a folder"
    )
    assert blocker.read_text() == "keep"
