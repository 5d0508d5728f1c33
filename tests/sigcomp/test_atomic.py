"""Atomic writes leave either the whole new file or the old one, never a partial file."""

import os
import stat

import pytest

from sigcomp.atomic import atomic_path, write_bytes_atomic, write_text_atomic


def test_write_text_atomic_creates_parents_and_file(tmp_path):
    target = tmp_path / "a" / "b" / "out.json"
    write_text_atomic(target, "{}\n")
    assert target.read_text() == "{}\n"
    assert sorted(p.name for p in target.parent.iterdir()) == ["out.json"]


def test_failure_keeps_previous_file_and_leaves_no_temp(tmp_path):
    target = tmp_path / "out.csv"
    write_bytes_atomic(target, b"old")
    with pytest.raises(RuntimeError, match="boom"), atomic_path(target) as tmp:
        tmp.write_bytes(b"partial new content")
        raise RuntimeError("boom")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_temp_keeps_suffix_for_format_sniffing_writers(tmp_path):
    with atomic_path(tmp_path / "bode.png") as tmp:
        assert tmp.suffix == ".png"
        assert tmp.parent == tmp_path
        tmp.write_bytes(b"x")


def test_file_mode_follows_umask_not_mkstemp(tmp_path):
    old = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "gains.json", "{}")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "gains.json").stat().st_mode) == 0o644
