"""Output safety: the files one command writes are one transaction, replaced together or not at all.

A write is *staged*: its content goes to a temporary file ``.<name>.<random><suffix>`` beside
its target (the same file system, so the final rename is atomic; the suffix kept for writers
that pick a format from it), and nothing the user can see changes until
:meth:`OutputTransaction.commit`. The commit replaces every target; if one rename fails, the
targets already replaced get their old content back (kept as hard links meanwhile) or are
removed if they did not exist. :meth:`OutputTransaction.discard` (an error, SIGINT, SIGTERM)
removes the temporaries and every folder the transaction created, so a failed command leaves
the folder as it found it.

Each target is resolved before anything is written to it:

- ``-`` is standard output, written at the commit after the files;
- a symlink is followed: the file it points at is replaced, the link stays a link;
- an existing FIFO or character device is written through at the commit (opened, never
  renamed over); a FIFO that no process reads is refused rather than waited on; folders,
  block devices and sockets are refused, as are an empty name, a symlink loop and a path
  through a regular file (``file.csv/m.json``);
- a target that is the same file as an input of the command (same real path, or same inode:
  a hard link) or as another of its outputs is refused with :class:`OutputPathError`.

Inside an active transaction (:func:`output_transaction`) the helpers :func:`atomic_path`,
:func:`atomic_paths`, :func:`write_text_atomic` and :func:`write_bytes_atomic` stage into it.
A library function that writes files therefore joins its caller's unit without a writer
argument threaded through every layer; called outside a transaction, each helper is a
transaction of its own. Readers call :func:`note_input` (through
:mod:`smcid._common.inputs`), so a derived output name that hits a file read along the way is
refused too.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import secrets
import shutil
import signal
import stat
import sys
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from smcid._common.errors import OutputPathError

#: What a target is: a regular file (replaced by rename), a stream written through at the
#: commit (an existing FIFO or character device), or standard output.
FILE, STREAM, STDOUT = "file", "stream", "stdout"

_ACTIVE: contextvars.ContextVar[OutputTransaction | None] = contextvars.ContextVar(
    "smcid_output_transaction", default=None
)


class Terminated(SystemExit):
    """SIGTERM or SIGHUP arrived while a transaction was open: it was discarded.

    The exit status is ``128 + signal number``, as a shell reports a process the signal ended.
    """

    def __init__(self, signum: int, *, committed: bool = False):
        super().__init__(128 + signum)
        self.signum = signum
        self.committed = committed

    def __str__(self) -> str:
        name = signal.Signals(self.signum).name
        if self.committed:
            return f"stopped by {name} after the outputs were written"
        return f"stopped by {name}; no output was written"


@dataclass(frozen=True)
class _Target:
    """A resolved output: ``name`` as given, ``path`` the file written, ``kind`` its kind."""

    name: str
    path: Path
    kind: str


@dataclass(frozen=True)
class _Identity:
    """What makes two names the same file: the real path, and (if it exists) device and inode."""

    name: str
    real: str
    inode: tuple[int, int] | None

    def same_as(self, other: _Identity) -> bool:
        return self.real == other.real or (self.inode is not None and self.inode == other.inode)


def _identity(name: str, path: str | os.PathLike[str]) -> _Identity:
    try:
        info = os.stat(path)
        inode: tuple[int, int] | None = (info.st_dev, info.st_ino)
    except OSError:
        inode = None
    return _Identity(name, os.path.realpath(path), inode)


def _file_ancestor(path: Path) -> Path | None:
    """The nearest existing ancestor of ``path`` if it is not a folder (``file.csv`` in
    ``file.csv/m.json``), else None."""
    for parent in path.parents:
        if parent.exists():
            return None if parent.is_dir() else parent
    return None


def _os_failure(name: str, exc: OSError) -> OutputPathError | None:
    """The clear message for a stat failure that says the path cannot be an output."""
    if exc.errno == errno.ELOOP:
        return OutputPathError(
            f"output {name}: a symlink loop (the links point at each other); remove or fix the link"
        )
    if exc.errno == errno.ENOTDIR:
        ancestor = _file_ancestor(Path(name))
        where = f"{ancestor} is a file" if ancestor is not None else "a part of it is a file"
        return OutputPathError(f"output {name}: {where}, not a folder")
    return None


def resolve_output(path: str | os.PathLike[str]) -> _Target:
    """Where writing ``path`` goes; :class:`OutputPathError` if it cannot be an output.

    Parameters
    ----------
    path : str or path-like
        The output as named by the user (``-`` for standard output).
    """
    name = os.fspath(path)
    if name == "":
        raise OutputPathError("output '' is empty: give a file name")
    if name == "-":
        return _Target(name, Path("-"), STDOUT)
    if "\0" in name:
        raise OutputPathError(f"output {name!r} holds a NUL byte")
    try:
        info = os.stat(name)
    except FileNotFoundError:
        # Absent, or a dangling symlink: the file is created where the link points.
        real = Path(os.path.realpath(name))
        ancestor = _file_ancestor(real)
        if ancestor is not None:
            raise OutputPathError(f"output {name}: {ancestor} is a file, not a folder") from None
        return _Target(name, real, FILE)
    except OSError as exc:
        failure = _os_failure(name, exc)
        if failure is None:
            raise
        raise failure from None
    mode = info.st_mode
    if stat.S_ISREG(mode):
        return _Target(name, Path(os.path.realpath(name)), FILE)
    if stat.S_ISFIFO(mode) or stat.S_ISCHR(mode):
        return _Target(name, Path(name), STREAM)
    what = "a folder" if stat.S_ISDIR(mode) else _special_kind(mode)
    raise OutputPathError(
        f"output {name} is {what}; smcid writes regular files (or through a FIFO or a "
        f"character device)"
    )


def _special_kind(mode: int) -> str:
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def check_output_folder(path: str | os.PathLike[str]) -> Path:
    """A folder for outputs: absent (created when the first file is staged) or a folder.

    Raises
    ------
    OutputPathError
        An empty name, ``-`` (standard output cannot hold files), a symlink loop, an existing
        file that is not a folder, or a path through a file.
    """
    name = os.fspath(path)
    if name == "":
        raise OutputPathError("output folder '' is empty: give a folder name")
    if name == "-":
        raise OutputPathError("output folder '-': standard output cannot hold a folder of files")
    try:
        info = os.stat(name)
    except FileNotFoundError:
        ancestor = _file_ancestor(Path(os.path.realpath(name)))
        if ancestor is not None:
            raise OutputPathError(f"output {name}: {ancestor} is a file, not a folder") from None
        return Path(name)
    except OSError as exc:
        failure = _os_failure(name, exc)
        if failure is None:
            raise
        raise failure from None
    if not stat.S_ISDIR(info.st_mode):
        raise OutputPathError(f"output folder {name} exists and is not a folder")
    return Path(name)


@dataclass
class _Staged:
    target: _Target
    tmp: Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@dataclass
class OutputTransaction:
    """The outputs of one command: staged to temporaries, then replaced together.

    Use :func:`output_transaction` rather than this class directly: it makes the transaction
    the active one (so the module's write helpers join it), commits on success, discards on
    any exception, and turns SIGTERM into a clean discard.
    """

    _inputs: list[_Identity] = field(default_factory=list)
    _declared: list[_Identity] = field(default_factory=list)
    _staged: list[_Staged] = field(default_factory=list)
    _created_dirs: list[Path] = field(default_factory=list)
    _guard: _SignalGuard | None = None
    _done: bool = False
    #: Every output is installed (the commit went through).
    committed: bool = False

    def add_input(self, path: str | os.PathLike[str]) -> None:
        """Record a file the command reads: no output may be the same file."""
        name = os.fspath(path)
        if name in ("", "-"):
            return
        self._inputs.append(_identity(name, name))

    def declare(self, path: str | os.PathLike[str], *, label: str | None = None) -> None:
        """Check an output named on the command line before any work: resolvable, not an
        input, not another declared output. ``label`` (``--report``) prefixes the message."""
        try:
            target = resolve_output(path)
            if target.kind != STDOUT:
                self._check_new(_identity(target.name, target.path), self._declared)
                self._declared.append(_identity(target.name, target.path))
        except OutputPathError as exc:
            text = str(exc)
            if label and text.startswith("output "):
                text = f"{label} {text.removeprefix('output ')}"
            raise OutputPathError(text) from None

    def stage(self, path: str | os.PathLike[str]) -> Path:
        """A temporary file to write ``path``'s content to; installed by :meth:`commit`."""
        if self._done:
            raise RuntimeError("the output transaction is already closed")
        target = resolve_output(path)
        if target.kind != STDOUT:
            staged = [_identity(s.target.name, s.target.path) for s in self._staged]
            self._check_new(_identity(target.name, target.path), staged)
        # A signal between creating the temporary file (or a parent folder) and recording it
        # would leave it behind: it is held back until then, and discards it with the rest.
        with _deferred_signals(self._guard, committed=False):
            if target.kind == STDOUT:
                tmp = self._scratch(".stdout")
            elif target.kind == STREAM:
                tmp = self._scratch(target.path.suffix)
            else:
                tmp = self._temp_beside(target.path)
            self._staged.append(_Staged(target, tmp))
        return tmp

    def unstage(self, tmp: Path) -> None:
        """Drop one staged output (its writer failed) and remove its temporary file."""
        for staged in self._staged:
            if staged.tmp == tmp:
                self._staged.remove(staged)
                tmp.unlink(missing_ok=True)
                return

    def staged_path(self, path: str | os.PathLike[str]) -> Path:
        """Where the staged content of ``path`` is until the commit (``path`` if not staged)."""
        real = os.path.realpath(path)
        for staged in reversed(self._staged):
            if staged.target.kind == FILE and os.fspath(staged.target.path) == real:
                return staged.tmp
        return Path(path)

    def _check_new(self, new: _Identity, outputs: Iterable[_Identity]) -> None:
        for other in self._inputs:
            if new.same_as(other):
                raise OutputPathError(
                    f"output {new.name} is the input {other.name}: an output must not replace "
                    f"a file the command reads"
                )
        for other in outputs:
            if new.same_as(other):
                raise OutputPathError(
                    f"outputs {other.name} and {new.name} are the same file: each output of a "
                    f"command needs its own name"
                )

    def _make_parents(self, folder: Path) -> None:
        missing = []
        for parent in (folder, *folder.parents):
            if parent.exists():
                break
            missing.append(parent)
        for parent in reversed(missing):
            try:
                parent.mkdir()
            except FileExistsError:
                # Another process (a fleet worker writing the same robot's next day) made it
                # between the check and here: it is theirs, so it is not ours to remove.
                if not parent.is_dir():
                    raise
                continue
            self._created_dirs.append(parent)

    def _temp_beside(self, target: Path) -> Path:
        self._make_parents(target.parent)
        fd, tmp = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent
        )
        os.close(fd)
        return Path(tmp)

    def _scratch(self, suffix: str) -> Path:
        fd, tmp = tempfile.mkstemp(prefix=".smcid-", suffix=suffix)
        os.close(fd)
        return Path(tmp)

    def commit(self) -> None:
        """Write the streams, replace the files together (rolled back on failure), then
        write standard output. Signals that arrive meanwhile take effect afterwards."""
        if self._done:
            return
        with _deferred_signals(self._guard):
            try:
                for staged in self._staged:
                    if staged.target.kind == STREAM:
                        _write_through(staged.target, staged.tmp)
                _install_all([s for s in self._staged if s.target.kind == FILE])
                self._created_dirs.clear()
                for staged in self._staged:
                    if staged.target.kind == STDOUT:
                        _write_stdout(staged.tmp)
                self.committed = True
            finally:
                self.discard()

    def discard(self) -> None:
        """Remove every temporary file and every folder the transaction created."""
        for staged in self._staged:
            staged.tmp.unlink(missing_ok=True)
        self._staged.clear()
        for folder in reversed(self._created_dirs):
            with contextlib.suppress(OSError):
                folder.rmdir()
        self._created_dirs.clear()
        self._done = True


def _write_through(target: _Target, tmp: Path) -> None:
    """Copy ``tmp`` into an existing FIFO or character device, opened (never replaced)."""
    is_fifo = stat.S_ISFIFO(os.stat(target.path).st_mode)
    flags = os.O_WRONLY | getattr(os, "O_NOCTTY", 0) | (os.O_NONBLOCK if is_fifo else 0)
    try:
        fd = os.open(target.path, flags)
    except OSError as exc:
        if exc.errno == errno.ENXIO:
            raise OutputPathError(
                f"output {target.name} is a FIFO that no process reads; start its reader first"
            ) from None
        raise
    os.set_blocking(fd, True)
    with open(fd, "wb") as out, tmp.open("rb") as data:
        shutil.copyfileobj(data, out)


def _write_stdout(tmp: Path) -> None:
    # Looked up at the commit, not import time: a test runner swaps sys.stdout.
    data = tmp.read_bytes()
    stream = sys.stdout
    stream.flush()
    if hasattr(stream, "buffer"):
        stream.buffer.write(data)
        stream.buffer.flush()
    else:
        stream.write(data.decode("utf-8"))
        stream.flush()


def _install(tmp: Path, target: Path) -> None:
    # A replaced file keeps its permissions; a new one gets 0o666 less the umask (not
    # mkstemp's private 0o600).
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mode = 0o666 & ~_umask()
    os.chmod(tmp, mode)
    os.replace(tmp, target)


def _install_all(staged: list[_Staged]) -> None:
    """Rename every temporary onto its target; on failure put back the ones done before."""
    backups: list[Path | None] = []
    installed = 0
    try:
        for item in staged:
            target = item.target.path
            backup = None
            if target.exists():
                backup = target.with_name(f".{target.name}.{secrets.token_hex(8)}.old")
                os.link(target, backup)
            backups.append(backup)
            _install(item.tmp, target)
            installed += 1
    except BaseException:
        for item, backup in zip(staged[:installed], backups[:installed], strict=True):
            if backup is None:
                item.target.path.unlink(missing_ok=True)
            else:
                os.replace(backup, item.target.path)
        raise
    finally:
        for backup in backups:
            if backup is not None:
                backup.unlink(missing_ok=True)


class _SignalGuard:
    """While a transaction is open, SIGTERM and SIGHUP raise :class:`Terminated` (SIGINT raises
    KeyboardInterrupt as usual), so the transaction is discarded on the way out. During the
    commit a signal is held back and takes effect once the commit is done."""

    SIGNALS = ("SIGTERM", "SIGHUP", "SIGINT")

    def __init__(self) -> None:
        self.deferring = False
        self.pending: int | None = None
        self.previous: dict[int, object] = {}

    def handle(self, signum: int, frame: object) -> None:
        if self.deferring:
            self.pending = signum
            return
        self.raise_for(signum)

    @staticmethod
    def raise_for(signum: int, *, committed: bool = False) -> None:
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(signum, committed=committed)

    def install(self) -> bool:
        if threading.current_thread() is not threading.main_thread():
            return False
        for name in self.SIGNALS:
            signum = getattr(signal, name, None)
            if signum is None:
                continue
            current = signal.getsignal(signum)
            # Only the defaults are replaced: a handler the caller installed stays in charge.
            if current in (signal.SIG_DFL, signal.default_int_handler):
                self.previous[signum] = current
                signal.signal(signum, self.handle)
        return True

    def restore(self) -> None:
        for signum, handler in self.previous.items():
            signal.signal(signum, handler)  # type: ignore[arg-type]
        self.previous.clear()


@contextlib.contextmanager
def _deferred_signals(
    guard: _SignalGuard | None, *, committed: bool | Callable[[], bool] = True
) -> Iterator[None]:
    """Hold SIGTERM, SIGHUP and SIGINT back while the block runs; one that came is raised
    after it (``committed``: whether the outputs are installed by then, or a function that
    says so at the end). Inside a hold already in place this adds nothing: the outer one
    raises."""
    if guard is None or guard.deferring:
        yield
        return
    guard.deferring = True
    try:
        yield
    finally:
        guard.deferring = False
        pending, guard.pending = guard.pending, None
    if pending is not None:
        guard.raise_for(pending, committed=committed() if callable(committed) else committed)


@contextlib.contextmanager
def output_transaction(
    *, inputs: Iterable[str | os.PathLike[str]] = ()
) -> Iterator[OutputTransaction]:
    """Open the active transaction: commit on success, discard on any exception.

    Inside an already active transaction this joins it (its inputs are added) and leaves
    the commit to the outer one.

    Parameters
    ----------
    inputs : iterable of path
        Files the work reads; no output may be one of them.

    Yields
    ------
    OutputTransaction
    """
    active = _ACTIVE.get()
    if active is not None:
        for path in inputs:
            active.add_input(path)
        yield active
        return
    guard = _SignalGuard()
    transaction = OutputTransaction(_guard=guard if guard.install() else None)
    token = _ACTIVE.set(transaction)
    try:
        for path in inputs:
            transaction.add_input(path)
        yield transaction
    except BaseException:
        _close(transaction, token, guard, commit=False)
        raise
    _close(transaction, token, guard, commit=True)


def _close(
    transaction: OutputTransaction, token: contextvars.Token, guard: _SignalGuard, *, commit: bool
) -> None:
    """Commit (or not), clean up and put the signal handlers back, with signals held back
    throughout: one arriving meanwhile must not cut the clean-up short (leaving temporaries
    behind, or smcid's handlers in the caller's process), and is raised after it, saying
    whether the outputs were written."""
    with _deferred_signals(transaction._guard, committed=lambda: transaction.committed):
        try:
            if commit:
                transaction.commit()
        finally:
            transaction.discard()
            _ACTIVE.reset(token)
            guard.restore()


def active_transaction() -> OutputTransaction | None:
    """The transaction outputs currently join, if any."""
    return _ACTIVE.get()


def note_input(path: str | os.PathLike[str]) -> None:
    """Tell the active transaction (if any) that the command reads ``path``."""
    transaction = _ACTIVE.get()
    if transaction is not None:
        transaction.add_input(path)


def staged_path(path: str | os.PathLike[str]) -> Path:
    """Where ``path``'s new content is while the active transaction stages it (for a step
    that reads back what an earlier step wrote); ``path`` itself otherwise."""
    transaction = _ACTIVE.get()
    return Path(path) if transaction is None else transaction.staged_path(path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path for ``path``'s new content, installed only on success.

    In an active transaction the file is staged there (installed at its commit); otherwise
    it is installed when the block ends without an exception. Parent folders are created
    as needed. A new file gets the usual permissions (``0o666`` less the umask), a replaced
    one keeps its own.

    Parameters
    ----------
    path : str or path-like
        The file to write (``-`` for standard output).

    Yields
    ------
    pathlib.Path
        A temporary file with the same suffix as ``path``.
    """
    with atomic_paths(path) as (tmp,):
        yield tmp


@contextlib.contextmanager
def atomic_paths(*paths: str | os.PathLike[str]) -> Iterator[list[Path]]:
    """Like :func:`atomic_path` for files that belong together: all are replaced, or none.

    Parameters
    ----------
    *paths : str or path-like
        The files to write, in the order they are installed.

    Yields
    ------
    list of pathlib.Path
        One temporary file per target.
    """
    with output_transaction() as transaction:
        temps: list[Path] = []
        try:
            temps.extend(transaction.stage(path) for path in paths)
            yield temps
        except BaseException:
            for tmp in temps:
                transaction.unstage(tmp)
            raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (staged in the active transaction)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (staged in the active transaction)."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
