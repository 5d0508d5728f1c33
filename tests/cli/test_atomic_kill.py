"""SIGKILL while ``smcid`` writes: a target file is either absent or complete, never partial.

Each trial starts the real command in a subprocess, watches its output folder for the first
file in it (for ``excite`` the temp files of :func:`smcid._common.atomic.atomic_path`,
``.<name>.<random><suffix>``, come first; for ``validate`` the folder itself is created by the
first write), then kills it with SIGKILL after a short seeded random delay; other trials kill at
a seeded random time of the whole run. At least one kill must hit a live process whose write
phase had begun. Afterwards every target present must equal the
output of an uninterrupted run byte for byte (JSON, CSV) or be a whole PNG.

A SIGKILL cannot run cleanup, so a temporary file may stay behind. What is asserted about it:
its name starts with ``.<target name>.``, so it is hidden and never equals, nor is found as,
any target (e.g. the ``signal.json`` sidecar that ``identify`` looks for); and a later run in
the same folder still writes exactly the reference outputs.

Each file is atomic on its own, and the ``signal.csv`` + ``signal.json`` pair is replaced as
a pair (the last test: a failure between the two renames restores the old pair).
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
PNG_END = b"IEND\xaeB`\x82"


def _command(*args):
    return [sys.executable, "-c", "from smcid.cli import main; main()", *map(str, args)]


def _run(args):
    """Run to the end; exit 3 (validate's own checks failed on the short move) still wrote."""
    done = subprocess.run(
        _command(*args), cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    assert done.returncode in (0, 3), done.stderr


def _writing(folder):
    """The write phase has begun: the output folder holds a file (temp or final)."""
    return folder.is_dir() and any(folder.iterdir())


def _kill_during_write(args, folder, *, delay_s, at_s):
    """Start ``args``; SIGKILL ``delay_s`` after a file shows up in ``folder``, or at
    ``at_s`` after the start if ``at_s`` is given. Returns whether the kill hit a live process
    that had begun writing."""
    proc = subprocess.Popen(
        _command(*args), cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    start = time.monotonic()
    writing = False
    try:
        while proc.poll() is None and time.monotonic() - start < 120.0:
            if at_s is not None and time.monotonic() - start >= at_s:
                break
            if at_s is None and _writing(folder):
                time.sleep(delay_s)
                break
            time.sleep(0.0005)
        writing = _writing(folder)
        alive = proc.poll() is None
        if alive:
            proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    return alive and writing


def _check_targets(folder, reference, *, png_names=()):
    """Every visible file is a known target, complete; every hidden one is a named temp."""
    targets = set(reference) | set(png_names)
    for path in folder.iterdir() if folder.is_dir() else ():
        name = path.name
        if name.startswith("."):
            owner = next((t for t in targets if name.startswith(f".{t}.")), None)
            assert owner is not None, f"unexpected hidden file {name}"
            # not what identify's sidecar lookup (LOG.signal.json, signal.json) would pick up
            assert not name.endswith(".signal.json")
            continue
        assert name in targets, f"unexpected file {name}"
        data = path.read_bytes()
        if name in reference:
            assert data == reference[name], f"{name} is partial or differs ({len(data)} bytes)"
        else:
            assert data.startswith(b"\x89PNG") and data.endswith(PNG_END), f"{name} is partial"


def _reference(folder, names):
    return {name: (folder / name).read_bytes() for name in names}


@pytest.fixture(scope="module")
def excite_reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("excite_ref")
    args = ["excite", "-o", folder / "signal.csv", "--n-samples", 32768, "--periods", 24]
    start = time.monotonic()
    _run(args)
    return _reference(folder, ["signal.csv", "signal.json"]), time.monotonic() - start


@pytest.mark.slow
def test_kill_during_excite_leaves_no_partial_file(tmp_path, excite_reference):
    reference, duration_s = excite_reference
    rng = np.random.default_rng(20261214)
    hits = 0
    for trial in range(5):
        folder = tmp_path / f"t{trial}"
        folder.mkdir()
        args = ["excite", "-o", folder / "signal.csv", "--n-samples", 32768, "--periods", 24]
        at_s = None if trial < 4 else float(rng.uniform(0.2, 1.0) * duration_s)
        hits += _kill_during_write(args, folder, delay_s=float(rng.uniform(0.0, 0.01)), at_s=at_s)
        _check_targets(folder, reference)
        sidecars = [p.name for p in folder.glob("*signal.json")]
        assert sidecars in ([], ["signal.json"])
    assert hits >= 1, "no kill landed while the output was being written"
    # Leftover temps do not disturb a later run in the same folder.
    _run(["excite", "-o", folder / "signal.csv", "--n-samples", 32768, "--periods", 24])
    assert _reference(folder, reference) == reference


@pytest.fixture(scope="module")
def validate_inputs(tmp_path_factory, scara_files):
    """gains.json of the built-in SCARA, 0.3 s of paper-sim, and an uninterrupted run's output."""
    gains, short = scara_files.gains, scara_files.short_log
    out = tmp_path_factory.mktemp("validate_ref") / "ref"
    start = time.monotonic()
    _run(_validate_args(gains, short, out))
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert len(pngs) >= 3
    return gains, short, _reference(out, ["validation.json"]), pngs, time.monotonic() - start


def _validate_args(gains, short, out):
    options = ["--controllers", "smc,pd", "--payload", "0", "--trajectory", short]
    return ["validate", gains, *options, "-o", out]


@pytest.mark.slow
def test_kill_during_validate_leaves_no_partial_file(tmp_path, validate_inputs):
    gains, short, reference, pngs, duration_s = validate_inputs
    before = gains.read_bytes()
    rng = np.random.default_rng(6)
    hits = 0
    for trial in range(4):
        out = tmp_path / f"t{trial}"
        at_s = None if trial < 3 else float(rng.uniform(0.5, 1.0) * duration_s)
        hits += _kill_during_write(
            _validate_args(gains, short, out), out, delay_s=float(rng.uniform(0, 0.002)), at_s=at_s
        )
        _check_targets(out, reference, png_names=pngs)
        present = set(os.listdir(out)) if out.is_dir() else set()
        # validation.json is written last: if it is there, so is every plot.
        if "validation.json" in present:
            assert set(pngs) <= present
    assert hits >= 1, "no kill landed while the outputs were being written"
    assert gains.read_bytes() == before
    _run(_validate_args(gains, short, out))
    assert _reference(out, reference) == reference


def test_a_failed_second_rename_keeps_the_csv_json_pair_consistent(tmp_path, monkeypatch):
    """Overwriting an older pair: if the second rename fails, the old pair must survive whole."""
    from click.testing import CliRunner

    import smcid._common.atomic
    from smcid.cli import main

    target = tmp_path / "signal.csv"
    old = CliRunner().invoke(main, ["excite", "-o", str(target), "--n-samples", 256])
    assert old.exit_code == 0
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    real_replace = smcid._common.atomic.os.replace
    calls = []

    def replace_then_fail(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(28, "No space left on device", str(dst))
        real_replace(src, dst)

    monkeypatch.setattr(smcid._common.atomic.os, "replace", replace_then_fail)
    result = CliRunner().invoke(main, ["excite", "-o", str(target), "--n-samples", 512])
    # Two installs, the second failing, then the rollback of the first.
    assert result.exit_code == 1 and len(calls) == 3
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
