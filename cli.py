"""The ``smcid`` command line: a thin click layer over sigcomp, identify and smc_design.

Results go to stdout as JSON (or to ``-o FILE``), progress and warnings to stderr.
Exit codes: 0 ok, 1 data/identification/design error, 2 usage error, 3 quality check failed.
Files are written atomically, so an error never leaves partial output.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import click

from sigcomp.errors import SmcidError

EXIT_ERROR = 1
EXIT_QUALITY = 3


def _fail(message: str) -> None:
    """Print one line on stderr and exit 1 (no traceback)."""
    click.echo(f"Error: {' '.join(str(message).split())}", err=True)
    sys.exit(EXIT_ERROR)


def handle_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn smcid's own errors (and unreadable files) into one line on stderr and exit 1."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except SmcidError as exc:
            _fail(str(exc))
        except OSError as exc:
            name = exc.filename if exc.filename is not None else ""
            _fail(f"{exc.strerror or exc}: {name}".rstrip(": "))

    return wrapper


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    finally:
        tmp_path.unlink(missing_ok=True)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically (temp file + rename)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def dumps_json(obj: Any) -> str:
    """Serialize a result dict the same way every time (stable keys order, 2-space indent)."""
    return json.dumps(obj, indent=2, allow_nan=False) + "\n"


def emit_json(obj: Any, output: str | None) -> None:
    """Write a JSON result to ``output`` (atomically) or to stdout."""
    text = dumps_json(obj)
    if output is None or output == "-":
        click.echo(text, nl=False)
    else:
        write_text_atomic(output, text)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="smcid")
def main() -> None:
    """smcid: identify robot axes and design sliding-mode switching gains."""


if __name__ == "__main__":
    main()
