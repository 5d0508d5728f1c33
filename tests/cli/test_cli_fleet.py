"""`smcid fleet identify` and `smcid fleet drift` through click, and a run killed with SIGKILL."""

import dataclasses
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from smcid._common.jsonio import dumps_json
from smcid.cli import main
from smcid.identify.fleet import _synthetic as syn
from smcid.identify.fleet._store import table_rows

TIMESTAMPS = ("identified_at", "failed_at")


#: The synthetic SCARA's axes without Coulomb friction: logs `smcid identify` passes (exit 0),
#: so these tests see the fleet's storage and execution, not an axis' quality flags.
SMOOTH_AXES = tuple(dataclasses.replace(axis, Fc=0.0) for axis in syn.SCARA_AXES)


def _tiny_fleet(folder: Path, robots: int = 2, days: int = 3, seconds: float = 5.0) -> Path:
    """Logs, manifest.csv and fleet.json of a small synthetic fleet in ``folder``."""
    fleet = syn.SyntheticFleet(robots, seed=3, axes=SMOOTH_AXES)
    rows = [
        syn.write_robot_day(folder, fleet, robot, day, seconds=seconds)
        for robot in fleet.robot_names()
        for day in range(days)
    ]
    (folder / "manifest.csv").write_text(syn.manifest_text(rows), encoding="utf-8")
    (folder / "fleet.json").write_text(dumps_json(syn.fleet_config(fleet).to_dict()))
    return folder


@pytest.fixture(scope="module")
def fleet_dir(tmp_path_factory):
    return _tiny_fleet(tmp_path_factory.mktemp("fleet"))


def _identify(folder: Path, db: Path, *extra: str):
    args = [
        "fleet",
        "identify",
        str(folder / "manifest.csv"),
        "--config",
        str(folder / "fleet.json"),
    ]
    return CliRunner().invoke(main, [*args, "--db", str(db), *extra])


def test_identify_stores_every_axis_and_a_rerun_skips_them(fleet_dir, tmp_path, monkeypatch):
    from smcid import _clikit as cli

    monkeypatch.setattr(cli, "_stderr_is_terminal", lambda: True)
    db = tmp_path / "fleet.sqlite"
    first = _identify(fleet_dir, db, "--serial")
    assert first.exit_code == 0, first.output
    summary = json.loads(first.stdout)
    assert (summary["identified"], summary["skipped"], summary["failed_logs"]) == (6, 0, 0)
    assert summary["tables"] == {"logs": 6, "estimates": 24, "failures": 0}
    assert "identify" in first.stderr.splitlines()  # the progress bar's label, on a terminal
    again = json.loads(_identify(fleet_dir, db, "--serial").stdout)
    assert (again["identified"], again["skipped"]) == (0, 6)
    with sqlite3.connect(db) as connection:
        assert connection.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        row = connection.execute(
            "SELECT method, J, J_stderr, smcid_version, length(content_hash) FROM estimates"
        ).fetchone()
    assert row[0] == "idim" and row[1] > 0 and row[2] > 0 and row[3] and row[4] == 64


def test_local_cluster_gives_the_serial_database(fleet_dir, tmp_path):
    serial, dask = tmp_path / "serial.sqlite", tmp_path / "dask.sqlite"
    assert _identify(fleet_dir, serial, "--serial").exit_code == 0
    result = _identify(fleet_dir, dask, "--workers", "2")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["workers"] == 2
    for table in ("logs", "estimates", "failures"):
        assert table_rows(serial, table, ignore=TIMESTAMPS) == table_rows(
            dask, table, ignore=TIMESTAMPS
        )


def test_an_existing_scheduler_runs_the_work(fleet_dir, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address=":0"
    ) as cluster:
        result = _identify(
            fleet_dir, tmp_path / "s.sqlite", "--scheduler", cluster.scheduler_address
        )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["executor"] == cluster.scheduler_address and summary["identified"] == 6


def test_a_failing_log_is_recorded_and_the_run_goes_on(fleet_dir, tmp_path):
    folder = tmp_path / "fleet"
    shutil.copytree(fleet_dir, folder)
    (folder / "r000" / "day001.csv").write_text("time_s,axis1_u\n0,1\n", encoding="utf-8")
    result = _identify(folder, tmp_path / "f.sqlite", "--serial")
    assert result.exit_code == 3
    summary = json.loads(result.stdout)
    assert (summary["identified"], summary["failed_logs"]) == (5, 1)
    assert "see the failures table" in result.stderr
    with sqlite3.connect(tmp_path / "f.sqlite") as connection:
        (path, axis, error), *rest = connection.execute("SELECT path, axis, error FROM failures")
    assert rest == [] and path.endswith("day001.csv") and axis == ""
    assert "not found" in error and "\n" not in error
    retried = _identify(folder, tmp_path / "f.sqlite", "--serial", "--retry-failed")
    assert retried.exit_code == 3
    assert json.loads(retried.stdout)["tables"] == {"logs": 5, "estimates": 20, "failures": 1}


def test_an_axis_that_did_not_move_fails_alone(fleet_dir, tmp_path):
    import pandas as pd

    folder = tmp_path / "fleet"
    shutil.copytree(fleet_dir, folder)
    log = folder / "r001" / "day002.csv"
    frame = pd.read_csv(log)
    frame["axis4_y"] = 1234
    frame.to_csv(log, index=False)
    result = _identify(folder, tmp_path / "a.sqlite", "--serial")
    assert result.exit_code == 3
    assert json.loads(result.stdout)["tables"] == {"logs": 6, "estimates": 23, "failures": 1}
    with sqlite3.connect(tmp_path / "a.sqlite") as connection:
        [(axis, error)] = connection.execute("SELECT axis, error FROM failures")
    assert axis == "axis4" and "'axis4_y' is constant" in error


@pytest.mark.parametrize(
    ("name", "option"), [("manifest.csv", "'MANIFEST.csv'"), ("fleet.json", "'--config'")]
)
def test_a_missing_manifest_or_config_is_a_usage_error(fleet_dir, tmp_path, name, option):
    folder = tmp_path / "fleet"
    shutil.copytree(fleet_dir, folder)
    (folder / name).unlink()
    result = _identify(folder, tmp_path / "x.sqlite", "--serial")
    assert result.exit_code == 2, result.output
    assert f"Invalid value for {option}" in result.stderr and "does not exist" in result.stderr
    assert not (tmp_path / "x.sqlite").exists()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: (d / "r000" / "day000.csv").unlink(), "line 2, column 'path': log file"),
        (
            lambda d: _append(d / "manifest.csv", "r000/day000.csv,r000,2025-02-01\n"),
            "line 8: duplicate path .*already on line 2",
        ),
        (
            lambda d: _append(d / "manifest.csv", "r000/day001.csv,r000,yesterday\n"),
            "line 8, column 'recorded_at': 'yesterday' is not an ISO 8601",
        ),
        (
            lambda d: _rewrite(d / "manifest.csv", "path,robot,recorded_at", "path,robot,when"),
            "column\\(s\\) recorded_at missing",
        ),
        (
            lambda d: _rewrite(d / "fleet.json", '"default_model": "scara-s4"', '"robots": {}'),
            "line 2: .*robot 'r000' has no model",
        ),
        (
            lambda d: _rewrite(d / "fleet.json", '"robots": {}', '"robots": {"r000": "puma"}'),
            "robot 'r000' has unknown robot model 'puma'",
        ),
        (
            lambda d: _rewrite(d / "fleet.json", '"cutoff_hz"', '"cutof_hz"'),
            "unknown key\\(s\\) 'cutof_hz'",
        ),
        (
            lambda d: _rewrite(d / "fleet.json", '"method": "idim"', '"method": "sigcomp"'),
            "method='sigcomp' must be one of idim, auto",
        ),
    ],
)
def test_bad_manifest_or_config_is_one_line_exit_1(fleet_dir, tmp_path, edit, message):
    import re

    folder = tmp_path / "fleet"
    shutil.copytree(fleet_dir, folder)
    edit(folder)
    result = _identify(folder, tmp_path / "x.sqlite", "--serial")
    assert result.exit_code == 1, result.output
    assert result.stderr.count("\n") == 1 and result.stderr.startswith("Error: ")
    assert re.search(message, result.stderr), result.stderr


def _append(path: Path, text: str) -> None:
    path.write_text(path.read_text(encoding="utf-8") + text, encoding="utf-8")


def _rewrite(path: Path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert old in text
    path.write_text(text.replace(old, new), encoding="utf-8")


def test_workers_and_serial_together_are_a_usage_error(fleet_dir, tmp_path):
    result = _identify(fleet_dir, tmp_path / "x.sqlite", "--serial", "--workers", "2")
    assert result.exit_code == 2
    assert "at most one of --workers, --scheduler and --serial" in result.stderr


def _logs_in(db: Path) -> int:
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as connection:
            return connection.execute("SELECT COUNT(*) FROM logs").fetchone()[0]
    except sqlite3.Error:
        return 0


def test_a_run_killed_with_sigkill_resumes_to_the_uninterrupted_database(tmp_path):
    folder = _tiny_fleet(tmp_path / "fleet", robots=4, days=6)
    command = [sys.executable, "-c", "from smcid.cli import main; main()", "fleet", "identify"]
    args = [str(folder / "manifest.csv"), "--config", str(folder / "fleet.json"), "--serial"]
    killed_db, whole_db = tmp_path / "killed.sqlite", tmp_path / "whole.sqlite"
    run = [*command, *args, "--batch-size", "2", "--db", str(killed_db)]
    process = subprocess.Popen(run, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while _logs_in(killed_db) < 4 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert process.poll() is None, "the run ended before it could be killed"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    stored = _logs_in(killed_db)
    assert 4 <= stored < 24
    subprocess.run([*run], check=True, capture_output=True)
    subprocess.run([*command, *args, "--db", str(whole_db)], check=True, capture_output=True)
    for table in ("logs", "estimates", "failures"):
        assert table_rows(killed_db, table, ignore=TIMESTAMPS) == table_rows(
            whole_db, table, ignore=TIMESTAMPS
        )
    assert _logs_in(killed_db) == 24
