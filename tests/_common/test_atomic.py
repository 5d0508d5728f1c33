"""Atomic writes leave either the whole new file or the old one, never a partial file."""

import os
import stat
from pathlib import Path

import pytest

from smcid._common.atomic import atomic_path, atomic_paths, write_bytes_atomic, write_text_atomic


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


def test_atomic_paths_replace_all_files_together(tmp_path):
    csv, sidecar = tmp_path / "signal.csv", tmp_path / "signal.json"
    with atomic_paths(csv, sidecar) as (a, b):
        a.write_text("new csv")
        b.write_text("new json")
    assert (csv.read_text(), sidecar.read_text()) == ("new csv", "new json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["signal.csv", "signal.json"]


@pytest.mark.parametrize("old_files", [True, False])
def test_atomic_paths_roll_back_when_a_later_rename_fails(tmp_path, monkeypatch, old_files):
    csv, sidecar = tmp_path / "signal.csv", tmp_path / "signal.json"
    if old_files:
        write_text_atomic(csv, "old csv")
        write_text_atomic(sidecar, "old json")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    real_replace = os.replace
    calls = []

    def fail_second_install(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(28, "No space left on device", str(dst))
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", fail_second_install)
    with pytest.raises(OSError, match="No space"), atomic_paths(csv, sidecar) as (a, b):
        a.write_text("new csv")
        b.write_text("new json")
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


# --- the transaction ---------------------------------------------------------------------------

from smcid._common.atomic import (  # noqa: E402
    check_output_folder,
    output_transaction,
    resolve_output,
    staged_path,
)
from smcid._common.errors import OutputPathError  # noqa: E402


def test_nothing_is_visible_before_the_transaction_commits(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "sub" / "b.png"
    with output_transaction():
        write_text_atomic(a, "A")
        write_bytes_atomic(b, b"B")
        assert not a.exists() and not b.exists()
        assert staged_path(a).read_text() == "A"
    assert (a.read_text(), b.read_bytes()) == ("A", b"B")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.json", "b.png", "sub"]


def test_an_error_discards_every_staged_file_and_the_folders_it_made(tmp_path):
    (tmp_path / "a.json").write_text("old")
    with pytest.raises(RuntimeError), output_transaction():
        write_text_atomic(tmp_path / "a.json", "new")
        write_text_atomic(tmp_path / "new" / "deeper" / "b.json", "new")
        raise RuntimeError("boom")
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]
    assert (tmp_path / "a.json").read_text() == "old"


def test_an_output_that_is_an_input_is_refused_by_path_link_or_inode(tmp_path):
    source = tmp_path / "log.csv"
    source.write_text("data")
    os.link(source, tmp_path / "hard.csv")
    os.symlink(source, tmp_path / "soft.csv")
    for name in ("log.csv", "hard.csv", "soft.csv", "./log.csv"):
        with pytest.raises(OutputPathError, match="is the input"):
            with output_transaction(inputs=[source]):
                write_text_atomic(tmp_path / name, "new")
    assert source.read_text() == "data"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hard.csv", "log.csv", "soft.csv"]


def test_two_outputs_on_one_file_are_refused(tmp_path):
    os.symlink(tmp_path / "a.json", tmp_path / "b.json")
    with pytest.raises(OutputPathError, match="are the same file"), output_transaction():
        write_text_atomic(tmp_path / "a.json", "1")
        write_text_atomic(tmp_path / "b.json", "2")
    assert [p.name for p in tmp_path.iterdir()] == ["b.json"]


def test_a_nested_transaction_joins_the_outer_one(tmp_path):
    with output_transaction() as outer:
        with output_transaction() as inner:
            write_text_atomic(tmp_path / "a.json", "A")
        assert inner is outer and not (tmp_path / "a.json").exists()
    assert (tmp_path / "a.json").read_text() == "A"


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("", "is empty"),
        ("x\0y", "NUL byte"),
        ("folder", "is a folder"),
        ("file.txt/inner.json", "file.txt is a file, not a folder"),
        ("loop", "a symlink loop"),
    ],
)
def test_resolve_output_refuses_what_cannot_be_a_file(tmp_path, monkeypatch, name, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "folder").mkdir()
    (tmp_path / "file.txt").write_text("keep")
    os.symlink("loop2", tmp_path / "loop")
    os.symlink("loop", tmp_path / "loop2")
    with pytest.raises(OutputPathError, match=message):
        resolve_output(name)


def test_resolve_output_kinds(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "real.json").write_text("x")
    os.symlink(tmp_path / "real.json", tmp_path / "link.json")
    assert resolve_output("-").kind == "stdout"
    assert resolve_output(tmp_path / "fifo").kind == "stream"
    link = resolve_output(tmp_path / "link.json")
    assert (link.kind, link.path) == ("file", tmp_path / "real.json")


def test_check_output_folder(tmp_path):
    (tmp_path / "file").write_text("x")
    assert check_output_folder(tmp_path / "new") == tmp_path / "new"
    for name, message in (("-", "standard output"), (tmp_path / "file", "is not a folder")):
        with pytest.raises(OutputPathError, match=message):
            check_output_folder(name)


def test_a_replaced_file_keeps_its_permissions(tmp_path):
    target = tmp_path / "secret.json"
    target.write_text("old")
    target.chmod(0o600)
    write_text_atomic(target, "new")
    assert target.read_text() == "new" and stat.S_IMODE(target.stat().st_mode) == 0o600


@pytest.mark.parametrize("target", ["deeper/out.json", "out.json", "-"])
def test_a_signal_while_a_temporary_file_is_made_leaves_none(tmp_path, monkeypatch, target):
    """SIGTERM right after the temporary file (and its new parent folder) exists, before the
    transaction has recorded it: it is held back until then, and everything is discarded."""
    import signal
    import tempfile

    from smcid._common import atomic

    real = tempfile.mkstemp

    def mkstemp_then_signal(*args, **kwargs):
        made = real(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGTERM)
        return made

    monkeypatch.setattr(atomic.tempfile, "mkstemp", mkstemp_then_signal)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "scratch"))
    (tmp_path / "scratch").mkdir()
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(atomic.Terminated) as raised, atomic.output_transaction() as transaction:
        transaction.stage(target if target == "-" else out / target)
        pytest.fail("the signal was not raised once the file was recorded")
    assert not raised.value.committed
    assert list(out.iterdir()) == [] and list((tmp_path / "scratch").iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


@pytest.mark.parametrize("fail", [True, False])
def test_a_signal_during_the_clean_up_does_not_cut_it_short(tmp_path, monkeypatch, fail):
    """SIGTERM while the temporaries are removed (after a failure, or after the commit): every
    one is removed, the default handler is back, and the signal says whether the outputs were
    written."""
    import pathlib
    import signal

    from smcid._common import atomic

    real = pathlib.Path.unlink
    sent = []

    def unlink_then_signal(self, *args, **kwargs):
        real(self, *args, **kwargs)
        if not sent:
            sent.append(self)
            os.kill(os.getpid(), signal.SIGTERM)

    out = tmp_path / "out"
    with pytest.raises(atomic.Terminated) as raised, atomic.output_transaction() as transaction:
        for name in ("a.json", "b.json", "c.json"):
            transaction.stage(out / name).write_text(name)
        monkeypatch.setattr(pathlib.Path, "unlink", unlink_then_signal)
        if fail:
            raise OSError(28, "No space left on device")
    assert sent, "the clean-up removed nothing"
    assert raised.value.committed is not fail
    if fail:  # the folder the transaction made goes too
        assert not out.exists()
    else:
        assert sorted(p.name for p in out.iterdir()) == ["a.json", "b.json", "c.json"]
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_a_signal_just_after_the_commit_says_the_outputs_were_written(tmp_path, monkeypatch):
    """The window between the commit and the clean-up: the outputs are installed, so the
    signal must not say that none was written."""
    import signal

    from smcid._common import atomic

    real = atomic.OutputTransaction.commit

    def commit_then_signal(self):
        real(self)
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(atomic.OutputTransaction, "commit", commit_then_signal)
    with pytest.raises(atomic.Terminated) as raised, atomic.output_transaction() as transaction:
        transaction.stage(tmp_path / "a.json").write_text("{}")
    assert raised.value.committed and "after the outputs were written" in str(raised.value)
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_a_folder_another_process_makes_meanwhile_is_used_and_left_alone(tmp_path, monkeypatch):
    # Two fleet workers write one robot's days: both see logs/r000 missing, one makes it first.
    # The other must write into it, and a failure afterwards must not remove the folder it
    # did not make.
    folder = tmp_path / "logs" / "r000"
    real_mkdir = Path.mkdir

    def raced_mkdir(self, *args, **kwargs):
        if self == folder:
            real_mkdir(self)  # the other worker
            (self / "day2.csv").write_text("theirs")
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", raced_mkdir)
    write_text_atomic(folder / "day1.csv", "ours")
    assert (folder / "day1.csv").read_text() == "ours"

    other = tmp_path / "logs" / "r001"
    raced = {"done": False}

    def raced_empty(self, *args, **kwargs):
        if self == other and not raced["done"]:
            raced["done"] = True
            real_mkdir(self)  # made by the other worker, still empty
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", raced_empty)
    with pytest.raises(RuntimeError), atomic_path(other / "day1.csv") as tmp:
        tmp.write_text("half")
        raise RuntimeError("failed while writing")
    assert other.is_dir() and list(other.iterdir()) == []


def test_a_file_where_the_folder_should_be_is_still_an_error(tmp_path, monkeypatch):
    folder = tmp_path / "logs"
    real_mkdir = Path.mkdir

    def file_meanwhile(self, *args, **kwargs):
        if self == folder:
            folder.write_text("a file")
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", file_meanwhile)
    with pytest.raises(FileExistsError):
        write_text_atomic(folder / "day1.csv", "ours")
    assert folder.read_text() == "a file"
