"""What the hostile-input suites share: a folder of valid inputs and a snapshot of a folder.

``hostile_inputs`` is a folder with one valid input of every kind a command reads: an open-loop
position log ``log.csv`` of J q'' + B q' = u driven by a biased OATSP, with its excitation
sidecar ``log.signal.json``; the built-in SCARA's ``model.json``, ``gains.json`` and
``plant.json`` (``smcid plant scara --model model.json``); the short joint trajectory
``short.csv``. Tests copy it into their own ``tmp_path``; ``snapshot(root)``
records every entry below a folder (regular files by content hash, symlinks by target, FIFOs
and devices by kind and device number), so "nothing changed, nothing stray" is one comparison.
"""

import hashlib
import math
import os
import shutil
import stat
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.sigcomp._signals import oatsp, signal_to_json

J_TRUE, B_TRUE, FS_HZ = 0.02, 0.2, 1000.0


def _zoh_position(u, *, J=J_TRUE, B=B_TRUE, fs_hz=FS_HZ):
    """Exact samples of q for J q'' + B q' = u with u held over each sample, from rest."""
    a = math.exp(-B / (J * fs_hz))
    v = np.zeros(u.size + 1)
    q = np.zeros(u.size + 1)
    for n, un in enumerate(u):
        vss = un / B
        q[n + 1] = q[n] + vss / fs_hz + (v[n] - vss) * (J / B) * (1 - a)
        v[n + 1] = vss + (v[n] - vss) * a
    return q[:-1]


def tsp_log_text(signal):
    """``time_s,u,q`` of the first-order axis driven by ``signal`` (every sample)."""
    u = signal.waveform()
    q = _zoh_position(u)
    t = np.arange(u.size) / signal.fs_hz
    rows = "".join(f"{a:.6f},{b:.17g},{c:.17g}\n" for a, b, c in zip(t, u, q, strict=True))
    return "time_s,u,q\n" + rows


@pytest.fixture(scope="session")
def hostile_inputs(tmp_path_factory, scara_files):
    """A folder of valid inputs (see the module docstring); never modified: copy it."""
    root = tmp_path_factory.mktemp("hostile_inputs")
    signal = oatsp(2048, 512, periods=2, warmup=1, bias=0.5)
    (root / "log.csv").write_text(tsp_log_text(signal), encoding="utf-8")
    (root / "log.signal.json").write_text(signal_to_json(signal), encoding="utf-8")
    for shared in (scara_files.model, scara_files.gains, scara_files.short_log):
        shutil.copyfile(shared, root / shared.name)
    plant = CliRunner().invoke(
        main,
        ["plant", "scara", "--model", str(root / "model.json"), "-o", str(root / "plant.json")],
    )
    assert plant.exit_code == 0, plant.output
    return root


@pytest.fixture
def inputs_copy(hostile_inputs, tmp_path):
    """A private copy of ``hostile_inputs`` in ``tmp_path / "in"``."""
    folder = tmp_path / "in"
    shutil.copytree(hostile_inputs, folder)
    return folder


def _entry(path: Path):
    info = os.lstat(path)
    mode = info.st_mode
    if stat.S_ISLNK(mode):
        return ("symlink", os.readlink(path))
    if stat.S_ISREG(mode):
        return ("file", hashlib.sha256(path.read_bytes()).hexdigest())
    if stat.S_ISDIR(mode):
        return ("dir",)
    if stat.S_ISFIFO(mode):
        return ("fifo", info.st_ino)
    if stat.S_ISCHR(mode):
        return ("chardev", info.st_rdev, info.st_ino)
    return ("other", stat.S_IFMT(mode))


def _snapshot(root):
    """Every entry below ``root`` (not following links): relative path -> what it is."""
    root = Path(root)
    out = {}
    for folder, dirs, files in os.walk(root):
        for name in [*dirs, *files]:
            path = Path(folder) / name
            out[str(path.relative_to(root))] = _entry(path)
    return out


@pytest.fixture(scope="session")
def snapshot():
    """``snapshot(root)``: relative path -> content hash, link target or node kind."""
    return _snapshot


def _assert_hostile_failure(result, *fragments, code):
    """Failed cleanly: exit ``code``, no traceback, nothing on stdout, one ``Error:`` line
    holding each fragment (for usage errors click's usage text stands above it)."""
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert result.exit_code == code, (result.exit_code, result.stderr)
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    errors = [line for line in lines if line.startswith("Error: ")]
    assert len(errors) == 1, result.stderr
    assert "Traceback" not in result.stderr
    if code != 2:
        assert lines == errors, result.stderr
    for fragment in fragments:
        assert fragment in errors[0], errors[0]


@pytest.fixture(scope="session")
def assert_hostile_failure():
    """``assert_hostile_failure(result, *fragments, code)``."""
    return _assert_hostile_failure


def _try_mknod(path, major, minor):
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(major, minor))
    except OSError:
        return False
    return True


@pytest.fixture(scope="session")
def try_mknod():
    """``try_mknod(path, major, minor)``: make a character device node (1,3 null, 1,7 full)
    under a test's folder; False where that is not permitted."""
    return _try_mknod
