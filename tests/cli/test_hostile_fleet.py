"""`smcid fleet identify` and `fleet drift` as a hostile user runs them: the database named as
a plain path, nothing destroyed by --retry-failed, changed and copied logs said, one verdict
with `smcid identify`, and one-line errors. Every fleet run is made serially and on Dask.

Each test names the defect it pins down; on the commit before the fix each fails.
"""

import dataclasses
import json
import os
import re
import shutil
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from smcid._common.jsonio import dumps_json
from smcid.cli import main
from smcid.identify.fleet import _synthetic as syn
from smcid.identify.fleet._store import FleetStore, table_rows

#: Every fleet run of these tests is made in this process and on a local Dask cluster.
EXECUTORS = [pytest.param(("--serial",), id="serial"), pytest.param(("--workers", "1"), id="dask")]
TIMESTAMPS = ("identified_at", "failed_at")


#: The synthetic SCARA's axes without Coulomb friction: logs that `smcid identify` passes (exit
#: 0), so that what these tests see is the fleet's own handling, not an axis' quality flags.
SMOOTH_AXES = tuple(dataclasses.replace(axis, Fc=0.0) for axis in syn.SCARA_AXES)


def smooth_fleet(robots: int, seed: int) -> syn.SyntheticFleet:
    return syn.SyntheticFleet(robots, seed=seed, axes=SMOOTH_AXES)


@pytest.fixture(scope="module")
def small_fleet(tmp_path_factory):
    """Two robots, two days each, 5-s logs: manifest.csv and fleet.json beside them."""
    folder = tmp_path_factory.mktemp("hostile_fleet")
    fleet = smooth_fleet(2, seed=4)
    rows = [
        syn.write_robot_day(folder, fleet, robot, day, seconds=5.0)
        for robot in fleet.robot_names()
        for day in range(2)
    ]
    (folder / "manifest.csv").write_text(syn.manifest_text(rows), encoding="utf-8")
    (folder / "fleet.json").write_text(dumps_json(syn.fleet_config(fleet).to_dict()))
    return folder


@pytest.fixture
def fleet(small_fleet, tmp_path):
    """A private copy of ``small_fleet``."""
    folder = tmp_path / "fleet"
    shutil.copytree(small_fleet, folder)
    return folder


def run(folder: Path, db: str | Path, *extra: str, manifest: str = "manifest.csv"):
    args = ["fleet", "identify", str(folder / manifest), "--config", str(folder / "fleet.json")]
    return CliRunner().invoke(main, [*args, "--db", str(db), *extra])


def summary(result) -> dict:
    return json.loads(result.stdout)


def one_line_error(result, code: int = 1) -> str:
    assert result.exit_code == code, result.output
    assert result.stderr.startswith("Error: ") and result.stderr.count("\n") == 1, result.stderr
    assert "Traceback" not in result.output and "a bug in smcid" not in result.stderr
    return result.stderr


def side_files(db: Path) -> list[str]:
    return sorted(p.name for p in db.parent.iterdir() if p.name.startswith(f"{db.name}-"))


def write_manifest(folder: Path, rows: list[tuple[str, str, str]], name: str) -> None:
    (folder / name).write_text(syn.manifest_text(rows), encoding="utf-8")


def manifest_rows(folder: Path) -> list[tuple[str, str, str]]:
    lines = (folder / "manifest.csv").read_text(encoding="utf-8").splitlines()[1:]
    return [tuple(line.split(",")) for line in lines]


# ---- the database is a plain path, created whole, tidied after -------------------------------


@pytest.mark.parametrize("executor", EXECUTORS)
@pytest.mark.parametrize(
    "name", [":memory:", "fleet.sqlite?mode=memory", "run#3.sqlite", "other%2Fx.sqlite"]
)
def test_the_database_name_is_a_file_name_never_a_uri(fleet, tmp_path, monkeypatch, name, executor):
    """Before: handed to SQLite as a URI (nothing on disk, a file `run`, `other/x.sqlite`)."""
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    result = run(fleet, name, *executor)
    assert result.exit_code == 0, result.output
    assert sorted(os.listdir(work)) == [name]
    with FleetStore(work / name, readonly=True) as store:
        assert store.counts() == {"logs": 4, "estimates": 16, "failures": 0}
    assert summary(result)["database"] == name


def test_a_new_database_appears_whole(tmp_path, monkeypatch):
    """Before: the tables were created in the file at its final name, so a reader (or a kill)
    could find an SQLite file without them. Now it is built beside and linked in whole."""
    import smcid.identify.fleet._store as store_module

    db = tmp_path / "new.sqlite"
    seen = []
    real_link = os.link

    def watching_link(source, target):
        seen.append((os.path.exists(target), sorted(os.listdir(tmp_path))))
        connection = sqlite3.connect(source)
        tables = {r[0] for r in connection.execute("SELECT name FROM sqlite_master")}
        connection.close()
        assert {"logs", "estimates", "failures", "history", "meta", "fleet"} <= tables
        real_link(source, target)

    monkeypatch.setattr(store_module.os, "link", watching_link)
    FleetStore(db).close()
    assert seen and seen[0][0] is False
    assert sorted(os.listdir(tmp_path)) == ["new.sqlite"]


@pytest.mark.parametrize("executor", EXECUTORS)
def test_a_failed_or_read_only_run_leaves_no_side_files(fleet, tmp_path, executor):
    """Before: -wal and -shm stayed beside the database after drift, or after a run that
    failed once the database was open."""
    db = tmp_path / "fleet.sqlite"
    assert run(fleet, db, *executor).exit_code == 0
    assert side_files(db) == []
    drift = CliRunner().invoke(main, ["fleet", "drift", "--db", str(db)])
    assert drift.exit_code == 0, drift.output
    assert side_files(db) == []
    # A scheduler that does not answer: the run fails after opening the database.
    failed = run(fleet, db, "--scheduler", "tcp://127.0.0.1:9")
    one_line_error(failed)
    assert side_files(db) == []
    with FleetStore(db, readonly=True) as store:
        store.series_rows()
    assert side_files(db) == []


def test_a_foreign_database_is_left_as_found(tmp_path):
    other = tmp_path / "other.sqlite"
    connection = sqlite3.connect(other)
    connection.execute("PRAGMA journal_mode=WAL")
    connection.execute("CREATE TABLE t (x)")
    connection.close()
    before = other.read_bytes()
    from smcid._common.errors import DataError

    with pytest.raises(DataError, match="not a fleet database"):
        FleetStore(other)
    assert other.read_bytes() == before and side_files(other) == []


# ---- --retry-failed destroys nothing ----------------------------------------------------------


def _break_axis(log: Path, column: str = "axis4_y") -> None:
    lines = log.read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    index = header.index(column)
    rows = [line.split(",") for line in lines[1:]]
    for row in rows:
        row[index] = "7"
    log.write_text("\n".join([lines[0], *(",".join(r) for r in rows)]) + "\n", encoding="utf-8")


@pytest.mark.parametrize("executor", EXECUTORS)
def test_retry_failed_keeps_failed_logs_the_manifest_no_longer_lists(fleet, tmp_path, executor):
    """Before: --retry-failed deleted every failed log (its good axes too) before knowing
    whether the manifest still listed it, and never redid it."""
    rows = manifest_rows(fleet)
    _break_axis(fleet / rows[0][0])
    db = tmp_path / "fleet.sqlite"
    write_manifest(fleet, rows[:2], "first.csv")
    first = run(fleet, db, *executor, manifest="first.csv")
    assert first.exit_code == 3, first.output
    assert summary(first)["tables"] == {"logs": 2, "estimates": 7, "failures": 1}
    write_manifest(fleet, rows[2:], "tonight.csv")
    tonight = run(fleet, db, *executor, "--retry-failed", manifest="tonight.csv")
    assert tonight.exit_code == 0, tonight.output
    assert summary(tonight)["tables"] == {"logs": 4, "estimates": 15, "failures": 1}
    # Listed again, the failed log is identified again; its rows are replaced, not added.
    again = run(fleet, db, *executor, "--retry-failed", manifest="first.csv")
    assert again.exit_code == 3
    assert summary(again)["tables"] == {"logs": 4, "estimates": 15, "failures": 1}
    with FleetStore(db, readonly=True) as store:
        assert [h["change"] for h in store.history()] == ["retried"]


# ---- one verdict with `smcid identify` --------------------------------------------------------


def _identify_exit(log: Path, *options: str) -> int:
    result = CliRunner().invoke(main, ["identify", str(log), *options])
    return result.exit_code


@pytest.mark.parametrize("executor", EXECUTORS)
def test_an_output_unrelated_to_the_input_is_stored_flagged(fleet, tmp_path, executor):
    """Before: a log whose output is another robot's (a fit of 1 %) was a success."""
    rows = manifest_rows(fleet)
    log, other = fleet / rows[0][0], fleet / rows[3][0]
    lines, donor = (p.read_text(encoding="utf-8").splitlines() for p in (log, other))
    y = lines[0].split(",").index("axis2_y")
    mixed = [lines[0]]
    for own, theirs in zip(lines[1:], donor[1:], strict=True):
        cells = own.split(",")
        cells[y] = str(-int(theirs.split(",")[y]))
        mixed.append(",".join(cells))
    log.write_text("\n".join(mixed) + "\n", encoding="utf-8")
    options = ["--input-col", "axis2_u", "--output-col", "axis2_y", "--output-unit", "counts"]
    options += ["--counts-per-unit", str(2**18 / (2 * 3.141592653589793)), "--gain", "5"]
    assert _identify_exit(log, *options) == 3
    db = tmp_path / "fleet.sqlite"
    result = run(fleet, db, *executor)
    assert result.exit_code == 3 and "quality flags" in result.stderr
    assert summary(result)["flagged_axes"] >= 1
    with sqlite3.connect(db) as connection:
        flags = dict(
            connection.execute(
                "SELECT axis, flags FROM fleet WHERE path = ? ORDER BY axis", (str(log),)
            )
        )
    assert "fit_percent" in flags["axis2"]


@pytest.mark.parametrize("executor", EXECUTORS)
def test_a_time_unit_of_ms_for_logs_in_s_is_flagged(fleet, tmp_path, executor):
    """Before: every J and B stored scaled by 1e-6 and 1e-3, as a success."""
    config = json.loads((fleet / "fleet.json").read_text(encoding="utf-8"))
    config["models"]["scara-s4"]["time_unit"] = "ms"
    (fleet / "fleet.json").write_text(json.dumps(config), encoding="utf-8")
    result = run(fleet, tmp_path / "fleet.sqlite", *executor)
    assert result.exit_code == 3, result.output
    assert summary(result)["flagged_axes"] == 16
    with sqlite3.connect(tmp_path / "fleet.sqlite") as connection:
        flags = [json.loads(f) for (f,) in connection.execute("SELECT flags FROM estimates")]
    assert all(any("fast for a servo log" in line for line in f) for f in flags)


def test_two_axes_of_one_output_column_are_refused(fleet, tmp_path):
    """Before: two axes given the same columns were both 'identified'."""
    config = json.loads((fleet / "fleet.json").read_text(encoding="utf-8"))
    axes = config["models"]["scara-s4"]["axes"]
    axes[1]["input_col"], axes[1]["output_col"] = axes[0]["input_col"], axes[0]["output_col"]
    (fleet / "fleet.json").write_text(json.dumps(config), encoding="utf-8")
    error = one_line_error(run(fleet, tmp_path / "f.sqlite", "--serial"))
    assert "axes 'axis1' and 'axis2' both read output and input column 'axis1_y'" in error
    assert not (tmp_path / "f.sqlite").exists()


# ---- changed, copied, retimed logs -------------------------------------------------------------


@pytest.mark.parametrize("executor", EXECUTORS)
def test_a_log_changed_at_its_path_replaces_its_rows(fleet, tmp_path, executor):
    """Before: a re-export (CRLF) at the same path and time was stored twice."""
    db = tmp_path / "fleet.sqlite"
    assert run(fleet, db, *executor).exit_code == 0
    log = fleet / manifest_rows(fleet)[0][0]
    with FleetStore(db, readonly=True) as store:
        old_hash = store.stored_hash(str(log))
    log.write_bytes(log.read_bytes().replace(b"\n", b"\r\n"))
    result = run(fleet, db, *executor)
    assert result.exit_code == 0, result.output
    assert summary(result)["replaced"] == 1 and summary(result)["identified"] == 1
    assert summary(result)["tables"] == {"logs": 4, "estimates": 16, "failures": 0}
    with FleetStore(db, readonly=True) as store:
        [change] = store.history()
        assert store.stored_hash(str(log)) != old_hash
    assert (change["content_hash"], change["change"], change["path"]) == (
        old_hash,
        "replaced",
        str(log),
    )


@pytest.mark.parametrize("executor", EXECUTORS)
def test_a_copy_listed_for_another_robot_is_a_warning_naming_both(fleet, tmp_path, executor):
    """Before: skipped without a word."""
    rows = manifest_rows(fleet)
    shutil.copyfile(fleet / rows[0][0], fleet / "copy.csv")
    write_manifest(fleet, [*rows, ("copy.csv", "r001", "2025-02-01T06:00:00+00:00")], "m.csv")
    result = run(fleet, tmp_path / "fleet.sqlite", *executor, manifest="m.csv")
    assert result.exit_code == 0, result.output
    [warning] = summary(result)["warnings"]
    assert "copy.csv (robot 'r001') has the same content as" in warning
    assert f"{rows[0][0]} (robot 'r000')" in warning and "line 6" in warning
    assert f"Warning: manifest line 6: {fleet / 'copy.csv'}" in result.stderr


@pytest.mark.parametrize("executor", EXECUTORS)
def test_a_corrected_recorded_at_is_applied(fleet, tmp_path, executor):
    """Before: a corrected recorded_at in the manifest was silently ignored."""
    db = tmp_path / "fleet.sqlite"
    assert run(fleet, db, *executor).exit_code == 0
    rows = manifest_rows(fleet)
    rows[1] = (rows[1][0], rows[1][1], "2025-01-08T07:30:00+01:00")
    write_manifest(fleet, rows, "manifest.csv")
    result = run(fleet, db, *executor)
    assert result.exit_code == 0, result.output
    assert summary(result)["retimed"] == 1 and summary(result)["identified"] == 0
    with FleetStore(db, readonly=True) as store:
        times = {r["path"]: r["recorded_at"] for r in _logs(store)}
        [change] = store.history()
    assert times[str(fleet / rows[1][0])] == "2025-01-08T06:30:00+00:00"
    assert change["change"] == "recorded_at" and change["recorded_at"].startswith("2025-01-07")


def _logs(store: FleetStore) -> list[dict]:
    cursor = store.connection.execute("SELECT path, recorded_at FROM logs")
    return [{"path": p, "recorded_at": t} for p, t in cursor]


def test_a_quoted_path_with_a_trailing_blank_is_not_another_file(fleet, tmp_path):
    """Before: ``"r000/day000.csv "`` read r000/day000.csv (a different file) silently."""
    rows = manifest_rows(fleet)
    shutil.copyfile(fleet / rows[1][0], fleet / (rows[0][0] + " "))
    text = (fleet / "manifest.csv").read_text(encoding="utf-8")
    text = text.replace(f"{rows[0][0]},", f'"{rows[0][0]} ",', 1)
    (fleet / "manifest.csv").write_text(text, encoding="utf-8")
    error = one_line_error(run(fleet, tmp_path / "f.sqlite", "--serial"))
    assert "line 2, column 'path'" in error and "both exist" in error


# ---- one-line errors where there were tracebacks ----------------------------------------------


@pytest.mark.parametrize(
    ("stamp", "message"),
    [
        ("9999-12-31T23:00:00-05:00", "not an instant of the years 1 to 9999 in UTC"),
        ("0001-01-01T01:00:00+05:00", "not an instant of the years 1 to 9999 in UTC"),
    ],
)
def test_a_recorded_at_beyond_the_calendar_is_one_line(fleet, tmp_path, stamp, message):
    rows = manifest_rows(fleet)
    rows[2] = (rows[2][0], rows[2][1], stamp)
    write_manifest(fleet, rows, "manifest.csv")
    error = one_line_error(run(fleet, tmp_path / "f.sqlite", "--serial"))
    assert "line 4, column 'recorded_at'" in error and message in error


def test_a_huge_notes_field_is_one_line(fleet, tmp_path):
    rows = manifest_rows(fleet)
    text = "path,robot,recorded_at,notes\n" + "".join(
        f"{p},{r},{t},{'x' * (200_000 if i == 1 else 3)}\n" for i, (p, r, t) in enumerate(rows)
    )
    (fleet / "manifest.csv").write_text(text, encoding="utf-8")
    error = one_line_error(run(fleet, tmp_path / "f.sqlite", "--serial"))
    assert "line 3" in error and "field larger than field limit" in error


def test_a_latin1_manifest_is_named_as_such(fleet, tmp_path):
    """Before: reported as 'log file not found' (the name decoded with replacement marks)."""
    rows = manifest_rows(fleet)
    target = fleet / "Zürich.csv"
    shutil.copyfile(fleet / rows[0][0], target)
    text = syn.manifest_text([*rows[1:], ("Zürich.csv", "r000", "2025-02-01")])
    (fleet / "manifest.csv").write_bytes(text.encode("latin-1"))
    error = one_line_error(run(fleet, tmp_path / "f.sqlite", "--serial"))
    assert "line 5: byte 0xfc is not UTF-8" in error


def test_a_fifo_row_is_named_as_such(fleet, tmp_path):
    """Before: a FIFO listed in the manifest was reported as 'not found'."""
    rows = manifest_rows(fleet)
    os.mkfifo(fleet / "pipe.csv")
    write_manifest(fleet, [*rows, ("pipe.csv", "r000", "2025-02-01")], "manifest.csv")
    error = one_line_error(run(fleet, tmp_path / "f.sqlite", "--serial"))
    assert "line 6, column 'path'" in error and "is not a regular file (a FIFO" in error


@pytest.mark.parametrize("executor", EXECUTORS)
def test_a_lock_held_for_a_while_is_waited_for(fleet, tmp_path, executor):
    """Before: 'database is locked' as a traceback once a lock outlasted sqlite3's default
    5 s; now a write waits up to 60 s (held here for 7 s)."""
    db = tmp_path / "fleet.sqlite"
    FleetStore(db).close()
    holder = sqlite3.connect(db, isolation_level=None, check_same_thread=False)
    holder.execute("BEGIN IMMEDIATE")
    release = threading.Timer(7.0, lambda: holder.execute("ROLLBACK"))
    release.start()
    try:
        result = run(fleet, db, *executor)
    finally:
        release.join()
        holder.close()
    assert result.exit_code == 0, result.output
    assert summary(result)["tables"]["logs"] == 4


def test_a_lock_never_released_is_one_line(tmp_path):
    from smcid._common.errors import DataError
    from smcid.identify.fleet._store import LogRecord

    db = tmp_path / "fleet.sqlite"
    FleetStore(db).close()
    holder = sqlite3.connect(db, isolation_level=None)
    record = LogRecord("/a", "r", "m", "2025-01-01T00:00:00+00:00", 0.0, "", "h")
    store = FleetStore(db, timeout_s=0.2)  # opened before the lock is taken
    holder.execute("BEGIN IMMEDIATE")
    try:
        with pytest.raises(DataError, match=r"locked by another process for more than 0\.2 s"):
            store.write_batch([record], version="t")
    finally:
        holder.close()
        store.close()
    assert side_files(db) == []


@pytest.mark.parametrize("executor", EXECUTORS)
def test_a_column_added_to_logs_and_a_dropped_view_are_no_traceback(fleet, tmp_path, executor):
    db = tmp_path / "fleet.sqlite"
    rows = manifest_rows(fleet)
    write_manifest(fleet, rows[:2], "first.csv")
    assert run(fleet, db, *executor, manifest="first.csv").exit_code == 0
    with sqlite3.connect(db) as connection:
        connection.execute("ALTER TABLE logs ADD COLUMN site TEXT DEFAULT 'hall 2'")
        connection.execute("DROP VIEW fleet")
    drift = CliRunner().invoke(main, ["fleet", "drift", "--db", str(db)])
    assert drift.exit_code == 0, drift.output
    result = run(fleet, db, *executor)
    assert result.exit_code == 0, result.output
    with sqlite3.connect(db) as connection:
        assert connection.execute("SELECT COUNT(*) FROM fleet").fetchone()[0] == 16
        assert connection.execute("SELECT DISTINCT site FROM logs").fetchall() == [("hall 2",)]


def test_nan_or_text_estimates_are_left_out_and_counted(fleet, tmp_path):
    db = tmp_path / "fleet.sqlite"
    assert run(fleet, db, "--serial").exit_code == 0
    with sqlite3.connect(db) as connection:
        connection.execute("UPDATE estimates SET J = 'n/a' WHERE axis = 'axis1'")
        connection.execute("UPDATE estimates SET B_stderr = 'nan?' WHERE axis = 'axis2'")
    drift = CliRunner().invoke(main, ["fleet", "drift", "--db", str(db)])
    assert drift.exit_code == 0, drift.output
    assert json.loads(drift.stdout)["left_out"] == {"flagged": 0, "unreadable": 8}
    assert "Warning: 8 estimate(s) left out: a stored value is not a finite number" in (
        drift.stderr
    )


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("not an address", "'not an address' is not a scheduler address (tcp://HOST:PORT"),
        ("tcp://127.0.0.1:9", "no Dask scheduler answers there"),
        ("tcp://127.0.0.1:99999", "is not a scheduler address"),
    ],
)
def test_a_bad_scheduler_address_is_one_line(fleet, tmp_path, address, message):
    error = one_line_error(run(fleet, tmp_path / "f.sqlite", "--scheduler", address))
    assert message in error


def test_a_full_disk_is_one_line(fleet, tmp_path, monkeypatch):
    """Before: six lines (SQLite's error with its traceback context)."""
    import smcid.identify.fleet._store as store_module

    real = store_module._insert

    def full(db, table, *args, **kwargs):
        if table == "estimates":
            raise sqlite3.OperationalError("database or disk is full")
        return real(db, table, *args, **kwargs)

    monkeypatch.setattr(store_module, "_insert", full)
    error = one_line_error(run(fleet, tmp_path / "f.sqlite", "--serial"))
    assert "database or disk is full; the batch under way was not stored" in error


def test_sigint_is_one_line_and_the_run_resumes(tmp_path):
    """Before: a long message (the interrupted frames) after Ctrl-C."""
    import signal

    folder = tmp_path / "fleet"
    folder.mkdir()
    big = smooth_fleet(3, seed=5)
    rows = [
        syn.write_robot_day(folder, big, robot, day, seconds=5.0)
        for robot in big.robot_names()
        for day in range(3)
    ]
    write_manifest(folder, rows, "manifest.csv")
    (folder / "fleet.json").write_text(dumps_json(syn.fleet_config(big).to_dict()))
    db = tmp_path / "fleet.sqlite"
    command = [sys.executable, "-c", "from smcid.cli import main; main()", "fleet", "identify"]
    args = [str(folder / "manifest.csv"), "--config", str(folder / "fleet.json"), "--serial"]
    # SIGINT back to its default in the child: a test run started in the background by a
    # non-interactive shell inherits it ignored (POSIX), which Python then keeps.
    process = subprocess.Popen(
        [*command, *args, "--batch-size", "1", "--db", str(db)],
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not _stored_logs(db) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert process.poll() is None, "the run ended before it could be interrupted"
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 1
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and re.match(r"Error: interrupted: \d+ log\(s\)", lines[0]), stderr
    assert "run the same command again" in lines[0]
    subprocess.run([*command, *args, "--db", str(db)], check=True, capture_output=True)
    assert _stored_logs(db) == 9


def _stored_logs(db: Path) -> int:
    try:
        with FleetStore(db, readonly=True) as store:
            return store.counts()["logs"]
    except Exception:
        return 0


@pytest.mark.parametrize("executor", EXECUTORS)
def test_a_retried_run_gives_the_database_of_one_run(fleet, tmp_path, executor):
    """The repairs keep the resume contract: two runs over halves give the one-run rows."""
    rows = manifest_rows(fleet)
    write_manifest(fleet, rows[:2], "half.csv")
    halves, whole = tmp_path / "halves.sqlite", tmp_path / "whole.sqlite"
    assert run(fleet, halves, *executor, manifest="half.csv").exit_code == 0
    assert run(fleet, halves, *executor).exit_code == 0
    assert run(fleet, whole, *executor).exit_code == 0
    for table in ("logs", "estimates", "failures", "history"):
        assert table_rows(halves, table, ignore=TIMESTAMPS) == table_rows(
            whole, table, ignore=TIMESTAMPS
        )


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (
            lambda d: (os.symlink("b.csv", d / "a.csv"), os.symlink("a.csv", d / "b.csv")),
            "is a symlink loop",
        ),
        (lambda d: os.symlink("gone.csv", d / "a.csv"), "is a symlink to 'gone.csv', which does"),
        (lambda d: (d / "a.csv").mkdir(), "is a folder, not a log file"),
    ],
)
def test_a_path_that_is_no_log_file_is_named_as_such(fleet, tmp_path, make, message):
    """Before: a symlink loop was a traceback (RuntimeError), a dangling link 'not found'."""
    make(fleet)
    rows = manifest_rows(fleet)
    write_manifest(fleet, [*rows, ("a.csv", "r000", "2025-02-01")], "manifest.csv")
    error = one_line_error(run(fleet, tmp_path / "f.sqlite", "--serial"))
    assert "line 6, column 'path'" in error and message in error
