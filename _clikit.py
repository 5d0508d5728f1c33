"""The command line's machinery: errors and exit codes, file options, the output transaction,
progress bars and option types. :mod:`smcid.cli` holds the commands themselves.

Exit codes: 0 ok, 1 data/identification/design error (:class:`CliError`), 2 usage error,
3 written but a quality check failed (:class:`QualityCheckFailed`, from a
:class:`~smcid._common.verdict.Verdict`).
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import sys
from collections.abc import Iterator
from typing import Any

import click

from smcid import SmcidError, Verdict
from smcid._common.atomic import (
    Terminated,
    check_output_folder,
    output_transaction,
    write_text_atomic,
)
from smcid._common.errors import OutputPathError
from smcid._common.jsonio import dumps_json


class CliError(click.ClickException):
    """A data, identification or design error: one line on stderr, exit code 1."""

    exit_code = 1

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


class QualityCheckFailed(CliError):
    """The result was written, but a quality check failed: exit code 3."""

    exit_code = 3


class InputFile(click.Path):
    """An input file option: it must exist; a symlink loop or a dangling link is said so."""

    def __init__(self) -> None:
        super().__init__(exists=True, dir_okay=False)

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        name = os.fspath(value)
        try:
            os.stat(name)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                self.fail(
                    f"{name!r} is a symlink loop (its links point at each other).", param, ctx
                )
            if os.path.islink(name):
                target = os.readlink(name)
                self.fail(f"{name!r} is a symlink to {target!r}, which does not exist.", param, ctx)
        return super().convert(value, param, ctx)


class OutputFile(click.Path):
    """An output file option; ``-`` is standard output where ``stdout`` allows it.

    :class:`SmcidCommand` checks it with the command's inputs before any work starts.
    """

    def __init__(self, *, stdout: bool = True):
        super().__init__(dir_okay=False)
        self.stdout = stdout


class OutputFolder(click.Path):
    """An output folder option (created when its first file is written)."""

    def __init__(self) -> None:
        super().__init__(file_okay=False)


def _param_values(ctx: click.Context, param: click.Parameter) -> list[str]:
    value = ctx.params.get(param.name) if param.name else None
    values = value if isinstance(value, tuple | list) else [value]
    return [os.fspath(v) for v in values if isinstance(v, str | os.PathLike)]


def _declare_outputs(ctx: click.Context, transaction: Any) -> None:
    """Check every output option before the command runs; any option value naming an
    existing file is an input no output may replace."""
    params = ctx.command.params
    for param in params:
        if not isinstance(param.type, OutputFile | OutputFolder):
            for value in _param_values(ctx, param):
                if os.path.exists(value):
                    transaction.add_input(value)
    for param in params:
        label = "/".join(param.opts)
        for value in _param_values(ctx, param):
            if isinstance(param.type, OutputFolder):
                try:
                    check_output_folder(value)
                except OutputPathError as exc:
                    text = str(exc).removeprefix("output folder ").removeprefix("output ")
                    raise OutputPathError(f"{label} {text}") from None
            elif isinstance(param.type, OutputFile):
                if value == "-" and not param.type.stdout:
                    raise OutputPathError(f"{label} -: this output needs a file name")
                transaction.declare(value, label=label)


@contextlib.contextmanager
def command_outputs(ctx: click.Context) -> Iterator[Any]:
    """The outputs of one command as one unit (:mod:`smcid._common.atomic`).

    Output options are checked first (usage error, exit 2, nothing written); every file the
    command writes is staged and replaced together when it returns, also when it ends with
    :class:`QualityCheckFailed` (written, but a check failed), and discarded on any other
    error or on SIGINT/SIGTERM.
    """
    try:
        with output_transaction() as transaction:
            _declare_outputs(ctx, transaction)
            try:
                yield transaction
            except QualityCheckFailed:
                transaction.commit()
                raise
    except OutputPathError as exc:
        raise click.UsageError(str(exc), ctx) from None
    except Terminated as exc:
        click.echo(f"Error: {exc}", err=True)
        raise


class SmcidCommand(click.Command):
    """A command whose outputs form one transaction (:func:`command_outputs`)."""

    def invoke(self, ctx: click.Context) -> Any:
        with command_outputs(ctx):
            return super().invoke(ctx)


class SmcidGroup(click.Group):
    """The command group: smcid's own errors and unreadable files become :class:`CliError`.

    Every command (and nested group) runs inside :meth:`invoke`, so no command handles them;
    every command is a :class:`SmcidCommand`. An exception nothing expected still ends as
    one line (exit 1), naming its type, rather than a traceback.
    """

    command_class = SmcidCommand
    group_class = type

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except SmcidError as exc:
            raise CliError(str(exc)) from None
        except OSError as exc:
            raise CliError(os_error_line(exc)) from None
        except (click.ClickException, click.exceptions.Exit, click.Abort):
            raise
        except MemoryError:
            raise CliError("out of memory: the input or an option is too large") from None
        except Exception as exc:  # the last resort; each known cause has its own check
            raise CliError(
                f"unexpected {type(exc).__name__}: {exc} (a bug in smcid: please report it "
                f"with the command line)"
            ) from None


def os_error_line(exc: OSError) -> str:
    name = exc.filename if exc.filename is not None else ""
    return f"{exc.strerror or exc}: {name}".rstrip(": ")


def example(command: str) -> str:
    """A ``--help`` epilog showing one example invocation (kept on one line by ``\\b``)."""
    return f"Example:\n\n\b\n  {command}"


class FiniteFloat(click.FloatRange):
    """A float option that must be finite (click's FloatRange lets NaN through its bounds)."""

    name = "finite float"

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        number = click.types.FloatParamType.convert(self, value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return super().convert(number, param, ctx)


class StageProgress:
    """``progress(stage, done, total)``: one click progress bar per stage, on stderr.

    Quiet when stderr is not a terminal (a log or a pipe gets no bar lines). A new stage
    closes the previous stage's bar, so the bars stack one per line.
    """

    def __init__(self) -> None:
        self._enabled = _stderr_is_terminal()
        self._stage: str | None = None
        self._bar: Any = None

    def __enter__(self) -> StageProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self._close()

    def _close(self) -> None:
        if self._bar is not None:
            self._bar.__exit__(None, None, None)
            self._bar = None

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self._enabled:
            return
        if stage != self._stage:
            self._close()
            self._stage = stage
            self._bar = click.progressbar(length=total, label=stage, file=sys.stderr)
            self._bar.__enter__()
        self._bar.update(done - self._bar.pos)


def _stderr_is_terminal() -> bool:
    return sys.stderr.isatty()


class SGain(click.ParamType):
    """``--s-gain``: ``auto`` or a finite number >= 0 (V per rad/s)."""

    name = "auto|K"

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        if isinstance(value, float) or value == "auto":
            return value
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not (math.isfinite(number) and number >= 0):
            self.fail(f"{value!r} is neither 'auto' nor a finite number >= 0.", param, ctx)
        return number


def finish(verdict: Verdict) -> None:
    """End a command that wrote its outputs: exit 3 with the verdict's reasons if it failed."""
    if not verdict.ok:
        raise QualityCheckFailed(verdict.message)


def emit_json(obj: Any, output: str | None) -> None:
    """Write a JSON result to ``output`` or (None or ``-``) to stdout, with the other outputs."""
    write_text_atomic("-" if output is None else output, dumps_json(obj))


def once(*decls: str, default: Any = None, show_default: bool = False, **kwargs: Any) -> Any:
    """An option that holds one value for the whole log (every axis): given twice, it is a
    usage error rather than click's silent last-one-wins, since a repeat reads as per axis."""

    def pick(ctx: click.Context, param: click.Parameter, values: tuple[Any, ...]) -> Any:
        if len(values) > 1:
            listed = ", ".join(repr(v) for v in values)
            raise click.UsageError(
                f"{param.opts[0]} given {len(values)} times ({listed}): it applies to every "
                "axis of the log; identify axes that differ in it in separate runs and join "
                "them with smcid merge",
                ctx,
            )
        return values[0] if values else default

    if show_default:  # as click shows a single option's default (a multiple's reads "(x)")
        shown = f"[default: {default}]"
        kwargs["help"] = f"{kwargs['help']}  {shown}" if kwargs.get("help") else shown
    return click.option(*decls, multiple=True, callback=pick, **kwargs)
