"""Opening input files within bounds: size-checked before they are read, streams read once.

Every file smcid reads goes through :func:`open_input` or :func:`read_input_bytes`:

- a regular file larger than the reader's bound is refused before a byte is read;
- a FIFO, character device or pipe (``<(cat log.csv)``, ``/dev/stdin``) can be neither measured
  nor read twice, so it is read once, at most the bound, into a seekable buffer (memory, then
  an anonymous temporary file) that the reader may rewind; one holding more than the bound
  (``/dev/zero`` never ends) is refused;
- a folder, a symlink loop or a socket is a one-line :class:`~smcid._common.errors.DataError`;
- the path is recorded as an input of the active output transaction
  (:func:`smcid._common.atomic.note_input`), so no output of the command can replace it.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from smcid._common.atomic import note_input
from smcid._common.errors import DataError

#: Bytes of a stream kept in memory before the buffer moves to an anonymous temporary file.
SPOOL_BYTES = 32 * 1024 * 1024
_CHUNK = 1024 * 1024


def _size_text(n_bytes: int) -> str:
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.4g} {unit}"
    return f"{n_bytes} bytes"


def input_mode(path: str | os.PathLike[str]) -> int:
    """``st_mode`` of the file ``path`` names (symlinks followed); DataError for a symlink
    loop or a path through a file, OSError (no such file) otherwise."""
    try:
        return os.stat(path).st_mode
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise DataError(
                f"{os.fspath(path)}: a symlink loop (the links point at each other)"
            ) from None
        if exc.errno == errno.ENOTDIR:
            raise DataError(
                f"{os.fspath(path)}: a part of the path is a file, not a folder"
            ) from None
        raise


def is_stream(path: str | os.PathLike[str]) -> bool:
    """True for a FIFO, pipe or character device: readable once, size unknown."""
    mode = input_mode(path)
    return stat.S_ISFIFO(mode) or stat.S_ISCHR(mode)


def _check_kind(path: Path, mode: int, what: str) -> None:
    if stat.S_ISDIR(mode):
        raise DataError(f"{path}: is a folder, not a {what}")
    if not (stat.S_ISREG(mode) or stat.S_ISFIFO(mode) or stat.S_ISCHR(mode)):
        raise DataError(f"{path}: not a regular file, FIFO or pipe; cannot read it as a {what}")


@contextlib.contextmanager
def open_input(
    path: str | os.PathLike[str], *, max_bytes: int, what: str = "file"
) -> Iterator[BinaryIO]:
    """Open ``path`` for binary reading within ``max_bytes``; the handle is seekable.

    Parameters
    ----------
    path : str or path-like
        The input.
    max_bytes : int
        Largest accepted size, bytes: a larger regular file is refused before it is read, a
        stream as soon as it passes the bound.
    what : str
        What the file should be (``"CSV log"``), for messages.

    Yields
    ------
    binary file object
        The file itself (regular file) or a rewound buffer of the stream's content.

    Raises
    ------
    DataError
        Too large, a folder, a symlink loop, or not a file, FIFO or pipe.
    OSError
        The file cannot be opened.
    """
    path = Path(path)
    mode = input_mode(path)
    _check_kind(path, mode, what)
    note_input(path)
    if stat.S_ISREG(mode):
        size = os.stat(path).st_size
        if size > max_bytes:
            raise DataError(
                f"{path}: {_size_text(size)}, more than the {_size_text(max_bytes)} a {what} "
                f"may hold"
            )
        with path.open("rb") as handle:
            yield handle
        return
    with tempfile.SpooledTemporaryFile(max_size=SPOOL_BYTES) as buffer:
        with path.open("rb") as stream:
            copied = 0
            while chunk := stream.read(min(_CHUNK, max_bytes + 1 - copied)):
                buffer.write(chunk)
                copied += len(chunk)
                if copied > max_bytes:
                    raise DataError(
                        f"{path}: a stream of more than {_size_text(max_bytes)}, the most a "
                        f"{what} may hold (read once from a pipe or device)"
                    )
        buffer.seek(0)
        yield buffer  # type: ignore[misc]


def read_input_bytes(path: str | os.PathLike[str], *, max_bytes: int, what: str = "file") -> bytes:
    """The whole content of ``path``, read within ``max_bytes`` (see :func:`open_input`)."""
    with open_input(path, max_bytes=max_bytes, what=what) as handle:
        return handle.read()
