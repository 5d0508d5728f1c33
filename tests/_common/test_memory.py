"""The process's memory policy: numpy's huge-page hint off where the kernel stalls on it."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from smcid._common import memory

REPO = Path(__file__).resolve().parents[2]


def _thp(folder: Path, enabled: str, defrag: str) -> Path:
    folder.mkdir(exist_ok=True)
    (folder / "enabled").write_text(enabled + "\n")
    (folder / "defrag").write_text(defrag + "\n")
    return folder


@pytest.mark.parametrize(
    ("enabled", "defrag", "stalls"),
    [
        ("always [madvise] never", "always defer defer+madvise [madvise] never", True),
        ("[always] madvise never", "always defer [defer+madvise] madvise never", True),
        ("always madvise [never]", "always defer defer+madvise [madvise] never", False),
        ("always [madvise] never", "always [defer] defer+madvise madvise never", False),
        ("always [madvise] never", "always defer defer+madvise madvise [never]", False),
        ("always [madvise] never", "[always] defer defer+madvise madvise never", False),
    ],
)
def test_the_hint_is_dropped_only_where_the_kernel_compacts_for_it(
    tmp_path, enabled, defrag, stalls
):
    thp = _thp(tmp_path / "thp", enabled, defrag)
    assert memory.hugepage_hints_stall(thp) is stalls


def test_no_sysfs_means_no_change(tmp_path):
    assert memory.hugepage_hints_stall(tmp_path / "missing") is False


def test_the_users_setting_and_an_imported_numpy_are_left_alone(tmp_path):
    thp = _thp(tmp_path / "thp", "always [madvise] never", "[madvise] never")
    # numpy is imported in this process: the switch would do nothing, so nothing is set.
    environ: dict[str, str] = {}
    assert memory.prefer_small_pages(environ, thp) is False
    assert environ == {}


def _hint_after_a_command(tmp_path: Path, enabled: str, defrag: str, env: dict[str, str]) -> str:
    """numpy's huge-page switch in a fresh process after ``smcid excite`` ran there."""
    thp = _thp(tmp_path / "thp", enabled, defrag)
    script = textwrap.dedent(
        f"""
        import sys
        from pathlib import Path
        from smcid import cli
        from smcid._common import memory
        memory.THP = Path({str(thp)!r})
        assert "numpy" not in sys.modules
        cli.main(["excite", "-o", {str(tmp_path / "signal.csv")!r}, "--n-samples", "256",
                  "--amplitude", "1"], standalone_mode=False)
        import numpy
        core = getattr(numpy, "_core", None) or numpy.core  # numpy 2 / numpy 1.26
        print(core.multiarray._get_madvise_hugepage())
        """
    )
    run_env = {k: v for k, v in os.environ.items() if k != memory.NUMPY_SWITCH} | env
    out = subprocess.run(
        [sys.executable, "-c", script], cwd=REPO, env=run_env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "signal.csv").is_file()
    return out.stdout.strip().splitlines()[-1]


def test_the_command_turns_the_hint_off_before_numpy_loads_where_it_stalls(tmp_path):
    assert (
        _hint_after_a_command(tmp_path, "always [madvise] never", "[madvise] never", {}) == "False"
    )


def test_the_command_keeps_the_hint_where_it_does_not_stall_or_the_user_asks(tmp_path):
    kernel = tuple(int(p) for p in os.uname().release.split(".")[:2] if p.isdigit())
    if kernel < (4, 6):
        pytest.skip("numpy keeps its hint off on kernels before 4.6 whatever smcid does")
    assert _hint_after_a_command(tmp_path, "always [madvise] never", "[defer] never", {}) == "True"
    asked = {memory.NUMPY_SWITCH: "1"}
    assert _hint_after_a_command(tmp_path, "always [madvise] never", "[madvise]", asked) == "True"
