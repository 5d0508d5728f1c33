"""Hostile output paths on every command that writes: nothing the user has is ever destroyed.

Three classes, each through click's CliRunner on the real commands:

- an output that is an input of the command (same name, a symlink to it, a hard link) or
  another of its outputs (also a derived one: report.md beside --report, the PNGs in -o DIR):
  usage error (exit 2) and nothing written;
- an output that is not a regular file: ``-`` is standard output; a symlink is followed and its
  target replaced; an existing FIFO or character device is written through, or refused when
  no process reads the FIFO; folders, sockets, symlink loops, paths through a file and ``''``
  are refused with a line that says so;
- the outputs of one command are one unit: a failure after some were rendered (a plot, a full
  disk) or SIGTERM/SIGINT leaves the old files and no temporary.

Every failing case also checks, by snapshot, that no input changed, no node or link was
replaced and no stray (hidden temporary) file is left.
"""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from smcid.cli import main

COLS = ["--input-col", "u", "--output-col", "q"]
FAST_VALIDATE = ["--controllers", "pd", "--payload", "0", "--trajectory", "{in}/short.csv"]
DISTURBANCE_LOG = ["--disturbance-log", "{in}/log.csv", *COLS, "--axis", "axis1"]


def _run(args, folder):
    args = [a.format(**{"in": folder}) for a in args]
    return CliRunner().invoke(main, args)


# --- outputs that are inputs, or each other ------------------------------------------------------


def _link(src, dst, kind="hard"):
    def make(folder):
        (os.link if kind == "hard" else os.symlink)(folder / src, folder / dst)

    return make


def _copy(src, dst):
    return lambda folder: shutil.copyfile(folder / src, folder / dst)


def _move(src, dst):
    return lambda folder: os.replace(folder / src, folder / dst)


def _sidecar_link(folder):
    os.symlink(folder / "gains.json", folder / "out" / "validation.json")


def _mkdir_out(folder):
    (folder / "out").mkdir()


def _both(*steps):
    def make(folder):
        for step in steps:
            step(folder)

    return make


#: (arguments, fragment of the error line, setup in the inputs folder or None).
SAME_FILE_CASES = {
    "identify -o the log": (
        ["identify", "{in}/log.csv", *COLS, "-o", "{in}/log.csv"],
        "-o/--output {in}/log.csv is the input {in}/log.csv",
        None,
    ),
    "identify -o a hard link to the log": (
        ["identify", "{in}/log.csv", *COLS, "-o", "{in}/hard.json"],
        "is the input",
        _link("log.csv", "hard.json"),
    ),
    "identify -o a symlink to the log": (
        ["identify", "{in}/log.csv", *COLS, "-o", "{in}/soft.json"],
        "is the input",
        _link("log.csv", "soft.json", "soft"),
    ),
    "identify -o the --excitation file": (
        [
            "identify",
            "{in}/log.csv",
            *COLS,
            "--excitation",
            "{in}/log.signal.json",
            "-o",
            "{in}/log.signal.json",
        ],
        "is the input",
        None,
    ),
    "identify -o the sidecar it reads": (
        ["identify", "{in}/log.csv", *COLS, "-o", "{in}/log.signal.json"],
        "log.signal.json is the input",
        None,
    ),
    "identify -o and --bode the same file": (
        ["identify", "{in}/log.csv", *COLS, "-o", "{in}/b.png", "--bode", "{in}/b.png"],
        "are the same file",
        None,
    ),
    "identify --bode onto a symlink to the log": (
        ["identify", "{in}/log.csv", *COLS, "--bode", "{in}/log.png"],
        "is the input",
        _link("log.csv", "log.png", "soft"),
    ),
    "bode -o a symlink to the model": (
        ["bode", "{in}/model.json", "{in}/log.csv", *COLS, "-o", "{in}/m.png"],
        "is the input",
        _link("model.json", "m.png", "soft"),
    ),
    "design -o the model": (
        ["design", "{in}/model.json", "-o", "{in}/model.json"],
        "-o/--output {in}/model.json is the input",
        None,
    ),
    "design --report the model": (
        ["design", "{in}/model.json", "--report", "{in}/model.json"],
        "--report {in}/model.json is the input",
        None,
    ),
    "design -o a hard link to the model": (
        ["design", "{in}/model.json", "-o", "{in}/g.json"],
        "is the input",
        _link("model.json", "g.json"),
    ),
    "design -o the trajectory": (
        ["design", "{in}/model.json", "--trajectory", "{in}/short.csv", "-o", "{in}/short.csv"],
        "is the input",
        None,
    ),
    "design -o and --report the same file": (
        ["design", "{in}/model.json", "-o", "{in}/r.html", "--report", "{in}/r.html"],
        "are the same file",
        None,
    ),
    "validate -o DIR holding the gains as validation.json": (
        ["validate", "{in}/out/validation.json", *FAST_VALIDATE, "-o", "{in}/out"],
        "validation.json is the input",
        lambda folder: (
            _mkdir_out(folder),
            os.replace(folder / "gains.json", folder / "out" / "validation.json"),
        ),
    ),
    "validate -o DIR whose validation.json links to the gains": (
        ["validate", "{in}/gains.json", *FAST_VALIDATE, "-o", "{in}/out"],
        "is the input {in}/gains.json",
        _both(_mkdir_out, _sidecar_link),
    ),
    "export-c -o DIR whose header is a hard link to the gains": (
        ["export-c", "{in}/gains.json", "-o", "{in}/out"],
        "is the input",
        _both(_mkdir_out, lambda f: os.link(f / "gains.json", f / "out" / "smcid_controller.h")),
    ),
    "excite -o a CSV whose sidecar links to it": (
        ["excite", "-o", "{in}/sig.csv", "--n-samples", "256"],
        "are the same file",
        lambda f: (
            f.joinpath("sig.csv").write_text("old"),
            os.symlink(f / "sig.csv", f / "sig.json"),
        ),
    ),
    "merge -o one of its inputs": (
        ["merge", "{in}/model.json", "{in}/other.json", "-o", "{in}/other.json"],
        "-o/--output {in}/other.json is the input {in}/other.json",
        _copy("model.json", "other.json"),
    ),
    "merge -o a hard link to an input": (
        ["merge", "{in}/model.json", "-o", "{in}/m2.json"],
        "is the input",
        _link("model.json", "m2.json"),
    ),
    "compare -o the log": (
        ["compare", "{in}/model.json", "{in}/log.csv", *COLS, "-o", "{in}/log.csv"],
        "is the input",
        None,
    ),
    "compare --plot a symlink to the model": (
        ["compare", "{in}/model.json", "{in}/log.csv", *COLS, "--plot", "{in}/m.png"],
        "is the input",
        _link("model.json", "m.png", "soft"),
    ),
    "compare -o and --plot the same file": (
        [
            "compare",
            "{in}/model.json",
            "{in}/log.csv",
            *COLS,
            "-o",
            "{in}/c.png",
            "--plot",
            "{in}/c.png",
        ],
        "are the same file",
        None,
    ),
    "design --write-plant the plant it reads": (
        [
            "design",
            "{in}/model.json",
            "--plant",
            "{in}/plant.json",
            "--write-plant",
            "{in}/plant.json",
        ],
        "--write-plant {in}/plant.json is the input {in}/plant.json",
        None,
    ),
    "design --write-plant onto -o": (
        [
            "design",
            "{in}/model.json",
            *DISTURBANCE_LOG,
            "-o",
            "{in}/p.json",
            "--write-plant",
            "{in}/p.json",
        ],
        "are the same file",
        None,
    ),
    "design -o the disturbance log": (
        ["design", "{in}/model.json", *DISTURBANCE_LOG, "-o", "{in}/log.csv"],
        "-o/--output {in}/log.csv is the input {in}/log.csv",
        None,
    ),
    "plant scara -o a symlink to its model": (
        ["plant", "scara", "--model", "{in}/model.json", "-o", "{in}/m.json"],
        "is the input",
        _link("model.json", "m.json", "soft"),
    ),
    "validate --plant -o DIR whose validation.json is the plant": (
        ["validate", "{in}/gains.json", "--plant", "{in}/out/validation.json", "-o", "{in}/out"],
        "validation.json is the input",
        lambda folder: (
            _mkdir_out(folder),
            os.replace(folder / "plant.json", folder / "out" / "validation.json"),
        ),
    ),
    "sweep -o DIR whose sweep.json links to the gains": (
        ["sweep", "{in}/gains.json", "--param", "D", "--values", "1", "-o", "{in}/out"],
        "is the input {in}/gains.json",
        _both(_mkdir_out, lambda f: os.symlink(f / "gains.json", f / "out" / "sweep.json")),
    ),
    "fleet drift --report the database": (
        ["fleet", "drift", "--db", "{in}/fleet.sqlite", "--report", "{in}/fleet.sqlite"],
        "--report {in}/fleet.sqlite is the input",
        _copy("model.json", "fleet.sqlite"),
    ),
    "fleet drift -o the database": (
        ["fleet", "drift", "--db", "{in}/fleet.sqlite", "-o", "{in}/fleet.sqlite"],
        "is the input",
        _copy("model.json", "fleet.sqlite"),
    ),
}


@pytest.mark.parametrize("case", sorted(SAME_FILE_CASES))
def test_an_output_that_is_an_input_or_another_output_is_a_usage_error(
    case, inputs_copy, snapshot, assert_hostile_failure
):
    args, fragment, setup = SAME_FILE_CASES[case]
    if setup is not None:
        setup(inputs_copy)
    before = snapshot(inputs_copy)
    result = _run(args, inputs_copy)
    assert_hostile_failure(result, fragment.format(**{"in": inputs_copy}), code=2)
    assert snapshot(inputs_copy) == before


@pytest.mark.slow
def test_design_report_markdown_onto_the_gains_output_is_refused_after_the_work(
    inputs_copy, snapshot, assert_hostile_failure
):
    """report.md is derived from --report: the clash shows when it is staged, still before
    anything is replaced."""
    args = ["design", "{in}/model.json", "--trajectory", "{in}/short.csv", "-o", "{in}/r.md"]
    before = snapshot(inputs_copy)
    result = _run([*args, "--report", "{in}/r.html"], inputs_copy)
    assert_hostile_failure(result, "are the same file", code=2)
    assert snapshot(inputs_copy) == before


# --- outputs that are not regular files ----------------------------------------------------------


def _fifo(name):
    return lambda folder: os.mkfifo(folder / name)


def _loop(name):
    def make(folder):
        os.symlink(folder / f"{name}.b", folder / name)
        os.symlink(folder / name, folder / f"{name}.b")

    return make


def _socket(name):
    def make(folder):
        sock = socket.socket(socket.AF_UNIX)
        sock.bind(str(folder / name))
        sock.close()

    return make


#: (arguments, exit code, fragment, setup): refused, with the reason named.
NOT_A_FILE_CASES = {
    "empty -o (excite)": (["excite", "-o", ""], 2, "-o/--output '' is empty", None),
    "empty -o (identify)": (["identify", "{in}/log.csv", *COLS, "-o", ""], 2, "'' is empty", None),
    "empty -o (validate)": (
        ["validate", "{in}/gains.json", *FAST_VALIDATE, "-o", ""],
        2,
        "'' is empty: give a folder name",
        None,
    ),
    "empty --report": (["design", "{in}/model.json", "--report", ""], 2, "'' is empty", None),
    "-o through a file (excite)": (
        ["excite", "-o", "{in}/log.csv/signal.csv"],
        2,
        "{in}/log.csv is a file, not a folder",
        None,
    ),
    "-o through a file (design)": (
        ["design", "{in}/model.json", "-o", "{in}/short.csv/g.json"],
        2,
        "short.csv is a file, not a folder",
        None,
    ),
    "-o DIR through a file (export-c)": (
        ["export-c", "{in}/gains.json", "-o", "{in}/gains.json/c"],
        2,
        "gains.json is a file, not a folder",
        None,
    ),
    "-o a symlink loop (excite)": (
        ["excite", "-o", "{in}/loop.csv"],
        2,
        "a symlink loop",
        _loop("loop.csv"),
    ),
    "-o a symlink loop (identify)": (
        ["identify", "{in}/log.csv", *COLS, "-o", "{in}/loop.json"],
        2,
        "a symlink loop",
        _loop("loop.json"),
    ),
    "-o DIR a symlink loop (validate)": (
        ["validate", "{in}/gains.json", *FAST_VALIDATE, "-o", "{in}/loop"],
        2,
        "a symlink loop",
        _loop("loop"),
    ),
    "-o a socket": (
        ["design", "{in}/model.json", "-o", "{in}/sock"],
        2,
        "is a socket",
        _socket("sock"),
    ),
    "-o - for excite's file pair": (["excite", "-o", "-"], 2, "this output needs a file", None),
    "-o - for a Bode plot": (
        ["bode", "{in}/model.json", "{in}/log.csv", *COLS, "-o", "-"],
        2,
        "needs a file name",
        None,
    ),
    "--report -": (["design", "{in}/model.json", "--report", "-"], 2, "needs a file name", None),
    "--bode -": (["identify", "{in}/log.csv", *COLS, "--bode", "-"], 2, "needs a file", None),
    "-o - for validate's folder": (
        ["validate", "{in}/gains.json", *FAST_VALIDATE, "-o", "-"],
        2,
        "standard output cannot hold a folder",
        None,
    ),
    "-o - for export-c's folder": (
        ["export-c", "{in}/gains.json", "-o", "-"],
        2,
        "standard output cannot hold a folder",
        None,
    ),
    "compare --plot -": (
        ["compare", "{in}/model.json", "{in}/log.csv", *COLS, "--plot", "-"],
        2,
        "--plot -: this output needs a file name",
        None,
    ),
    "fleet drift --report -": (
        ["fleet", "drift", "--db", "{in}/model.json", "--report", "-"],
        2,
        "--report -: this output needs a file name",
        None,
    ),
    "--write-plant -": (
        ["design", "{in}/model.json", *DISTURBANCE_LOG, "--write-plant", "-"],
        2,
        "--write-plant -: this output needs a file name",
        None,
    ),
    "empty -o (plant scara)": (["plant", "scara", "-o", ""], 2, "'' is empty", None),
    "-o - for sweep's folder": (
        ["sweep", "{in}/gains.json", "--param", "D", "--values", "1", "-o", "-"],
        2,
        "standard output cannot hold a folder",
        None,
    ),
    "-o DIR through a file (sweep)": (
        ["sweep", "{in}/gains.json", "--param", "D", "--values", "1", "-o", "{in}/gains.json/s"],
        2,
        "gains.json is a file, not a folder",
        None,
    ),
    "empty -o (merge)": (["merge", "{in}/model.json", "-o", ""], 2, "'' is empty", None),
    "-o a FIFO nobody reads (identify)": (
        ["identify", "{in}/log.csv", *COLS, "-o", "{in}/fifo.json"],
        2,
        "is a FIFO that no process reads",
        _fifo("fifo.json"),
    ),
    "-o a FIFO nobody reads (design)": (
        ["design", "{in}/model.json", "-o", "{in}/fifo.json"],
        2,
        "is a FIFO that no process reads",
        _fifo("fifo.json"),
    ),
}


@pytest.mark.parametrize("case", sorted(NOT_A_FILE_CASES))
def test_an_output_that_cannot_be_a_file_is_refused_with_its_reason(
    case, inputs_copy, snapshot, assert_hostile_failure
):
    args, code, fragment, setup = NOT_A_FILE_CASES[case]
    if setup is not None:
        setup(inputs_copy)
    before = snapshot(inputs_copy)
    result = _run(args, inputs_copy)
    assert_hostile_failure(result, fragment.format(**{"in": inputs_copy}), code=code)
    assert snapshot(inputs_copy) == before


def _commands(group, prefix=()):
    for name, command in group.commands.items():
        if hasattr(command, "commands"):
            yield from _commands(command, (*prefix, name))
        else:
            yield " ".join((*prefix, name)), command


def test_every_file_option_of_every_command_is_typed_as_input_or_output():
    """A command added later gets the same safety: its paths are InputFile, OutputFile or
    OutputFolder (the fleet database, updated in place by SQLite, is the one exception)."""
    import click

    from smcid._clikit import InputFile, OutputFile, OutputFolder

    untyped = []
    for name, command in _commands(main):
        for param in command.params:
            if isinstance(param.type, click.Path) and not isinstance(
                param.type, InputFile | OutputFile | OutputFolder
            ):
                if param.name != "db_path":
                    untyped.append(f"{name} {param.name}")
    assert untyped == []


def test_dash_is_standard_output_once(inputs_copy, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for args in (
        ["identify", "{in}/log.csv", *COLS, "-o", "-"],
        ["design", "{in}/model.json", "-o", "-"],
        ["merge", "{in}/model.json", "-o", "-"],
        ["compare", "{in}/model.json", "{in}/log.csv", *COLS, "-o", "-"],
    ):
        result = _run(args, inputs_copy)
        assert result.exit_code in (0, 3), result.stderr  # compare's check may fail: 3
        json.loads(result.stdout)  # one document, not two
        assert not (tmp_path / "-").exists()


def test_a_symlinked_output_replaces_its_target_and_stays_a_link(inputs_copy, tmp_path):
    target = tmp_path / "real" / "model.json"
    target.parent.mkdir()
    target.write_text("old")
    link = inputs_copy / "model_link.json"
    link.symlink_to(target)
    result = _run(["identify", "{in}/log.csv", *COLS, "-o", str(link)], inputs_copy)
    assert result.exit_code == 0, result.stderr
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert json.loads(target.read_text())["schema"] == "smcid.model/1"
    assert sorted(p.name for p in target.parent.iterdir()) == ["model.json"]


def test_a_dangling_symlink_output_creates_its_target(inputs_copy, tmp_path):
    target = tmp_path / "gains.json"
    link = inputs_copy / "g.json"
    link.symlink_to(target)
    result = _run(["design", "{in}/model.json", "-o", str(link)], inputs_copy)
    assert result.exit_code == 0, result.stderr
    assert link.is_symlink() and json.loads(target.read_text())["schema"] == "smcid.gains/1"


def test_a_fifo_output_is_written_through_not_replaced(inputs_copy):
    fifo = inputs_copy / "model.fifo"
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
    try:
        result = _run(["design", "{in}/model.json", "-o", str(fifo)], inputs_copy)
        assert result.exit_code == 0, result.stderr
        data = os.read(reader, 1 << 20)
    finally:
        os.close(reader)
    assert json.loads(data)["schema"] == "smcid.gains/1"
    assert fifo.is_fifo()


@pytest.mark.parametrize("device", ["null", "full"])
def test_a_character_device_output_is_written_through(
    device, inputs_copy, snapshot, assert_hostile_failure, try_mknod
):
    node = inputs_copy / f"{device}.dev"
    if not try_mknod(node, 1, 3 if device == "null" else 7):
        pytest.skip("making a device node is not permitted here")
    before = snapshot(inputs_copy)
    result = _run(["design", "{in}/model.json", "-o", str(node)], inputs_copy)
    if device == "null":
        assert result.exit_code == 0, result.stderr
    else:
        assert_hostile_failure(result, "No space left on device", code=1)
    assert snapshot(inputs_copy) == before  # still the same node, nothing beside it


# --- several outputs are one unit ----------------------------------------------------------------


def _fail_on_call(monkeypatch, module, name, call, exc):
    real = getattr(module, name)
    calls = []

    def failing(*args, **kwargs):
        calls.append(args)
        if len(calls) == call:
            raise exc
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, failing)
    return calls


def test_identify_failing_on_the_plot_keeps_the_old_model(
    inputs_copy, snapshot, monkeypatch, assert_hostile_failure
):
    from smcid._cli import _options

    (inputs_copy / "model_old.json").write_text("old model")
    before = snapshot(inputs_copy)
    _fail_on_call(monkeypatch, _options, "figure_bytes", 1, OSError(28, "No space left on device"))
    args = ["identify", "{in}/log.csv", *COLS, "--excitation", "{in}/log.signal.json"]
    result = _run([*args, "-o", "{in}/model_old.json", "--bode", "{in}/b.png"], inputs_copy)
    assert_hostile_failure(result, "No space left on device", code=1)
    assert snapshot(inputs_copy) == before


def test_validate_with_a_full_disk_midway_keeps_the_old_folder(
    inputs_copy, snapshot, monkeypatch, assert_hostile_failure
):
    out = inputs_copy / "out"
    first = _run(["validate", "{in}/gains.json", *FAST_VALIDATE, "-o", str(out)], inputs_copy)
    assert first.exit_code == 0, first.stderr
    before = snapshot(inputs_copy)
    import pathlib

    # The third file's content does not fit: the two staged before it must not appear either.
    _fail_on_call(
        monkeypatch, pathlib.Path, "write_bytes", 3, OSError(28, "No space left on device")
    )
    result = _run(["validate", "{in}/gains.json", *FAST_VALIDATE, "-o", str(out)], inputs_copy)
    assert_hostile_failure(result, "No space left on device", code=1)
    assert snapshot(inputs_copy) == before


def test_a_failed_run_into_a_new_folder_leaves_no_folder(
    inputs_copy, snapshot, monkeypatch, assert_hostile_failure
):
    import pathlib

    before = snapshot(inputs_copy)
    _fail_on_call(
        monkeypatch, pathlib.Path, "write_text", 2, OSError(28, "No space left on device")
    )
    out = inputs_copy / "new" / "deeper"
    result = _run(["export-c", "{in}/gains.json", "-o", str(out)], inputs_copy)
    assert_hostile_failure(result, "No space left on device", code=1)
    assert snapshot(inputs_copy) == before


REPO = Path(__file__).resolve().parents[2]


def _stray(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob(".*"))


def _default_signals():
    """In the child: SIGINT back to its default. A test run started in the background by a
    non-interactive shell inherits SIGINT ignored (POSIX), which Python then keeps."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_while_writing_leaves_old_files_or_new_ones_and_no_temporary(signum, inputs_copy):
    """The signal lands at seeded times across the run; each time the folder is whole."""
    out = inputs_copy / "out"
    args = ["validate", str(inputs_copy / "gains.json"), "--controllers", "pd", "--payload", "0"]
    args += ["--trajectory", str(inputs_copy / "short.csv"), "-o", str(out)]
    command = [sys.executable, "-c", "from smcid.cli import main; main()", *args]
    start = time.monotonic()
    subprocess.run(command, cwd=REPO, check=True, capture_output=True)
    duration_s = time.monotonic() - start
    reference = {p.name: p.read_bytes() for p in out.iterdir() if p.suffix == ".json"}
    names = sorted(p.name for p in out.iterdir())
    # Killed by the signal itself (before the command ran: Python still importing), stopped
    # by it inside the command (the transaction discarded), or too late to matter.
    inside = 128 + signum if signum == signal.SIGTERM else 1
    codes = []
    for fraction in (0.5, 0.7, 0.8, 0.9, 0.95, 1.2):
        proc = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                preexec_fn=_default_signals)  # fmt: skip
        time.sleep(fraction * duration_s)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
        codes.append(proc.returncode)
        assert proc.returncode in (0, -signum, inside), (proc.returncode, err.decode())
        if proc.returncode == inside:
            assert b"Traceback" not in err, err.decode()
        assert _stray(inputs_copy) == []
        assert sorted(p.name for p in out.iterdir()) == names
        assert {n: (out / n).read_bytes() for n in reference} == reference
    # The seeded times may all miss the transaction on a loaded machine: one more run gets the
    # signal once a staged file exists, i.e. certainly inside it.
    proc = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_default_signals)  # fmt: skip
    while not _stray(inputs_copy) and proc.poll() is None:
        time.sleep(0.001)
    assert proc.poll() is None, "the command ended before a staged file was seen"
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == inside, (proc.returncode, err.decode(), codes)
    assert b"Traceback" not in err and _stray(inputs_copy) == []
    assert sorted(p.name for p in out.iterdir()) == names
    assert {n: (out / n).read_bytes() for n in reference} == reference


def test_sigterm_inside_a_transaction_discards_it_with_one_line(inputs_copy, monkeypatch):
    """In process: SIGTERM once the files are staged (on the second staged write)."""
    import pathlib

    real = pathlib.Path.write_text

    def write_then_signal(self, *args, **kwargs):
        out = real(self, *args, **kwargs)
        if self.name.startswith(".smcid_controller.c"):
            os.kill(os.getpid(), signal.SIGTERM)
        return out

    monkeypatch.setattr(pathlib.Path, "write_text", write_then_signal)
    out = inputs_copy / "c"
    result = _run(["export-c", "{in}/gains.json", "-o", str(out)], inputs_copy)
    assert result.exit_code == 128 + signal.SIGTERM
    assert result.stderr.splitlines() == ["Error: stopped by SIGTERM; no output was written"]
    assert not out.exists() and _stray(inputs_copy) == []
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
