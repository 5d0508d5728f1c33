"""Shared pieces of the commands: the log column options and how they are read, the
per-axis options, the plot files."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from smcid._clikit import (
    FiniteFloat,
    SmcidCommand,
    SmcidGroup,
    once,
)
from smcid._common.atomic import write_bytes_atomic
from smcid._common.figures import figure_bytes


def command(*args: Any, **kwargs: Any) -> Callable[[Callable[..., Any]], click.Command]:
    """``@command(...)``: a click command whose outputs form one transaction (SmcidCommand)."""
    return click.command(*args, cls=SmcidCommand, **kwargs)


def group(*args: Any, **kwargs: Any) -> Callable[[Callable[..., Any]], click.Group]:
    """``@group(...)``: a command group that turns smcid's errors into one line (SmcidGroup)."""
    return click.group(*args, cls=SmcidGroup, **kwargs)


def _law_notice(gains: Any) -> None:
    """Warn on stderr when gains.json predates the boundary layer (what smc then runs)."""
    if gains.law_notice is not None:
        click.echo(f"Warning: {gains.law_notice}", err=True)


def _log_column_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """The CSV column and unit options shared by ``identify``, ``bode``, ``compare`` and
    ``design --disturbance-log``."""
    options = [
        once(
            "--time-col",
            default="time_s",
            show_default=True,
            help="Time column. In a .mat log: a variable, a column of a matrix by number "
            "from 1 as in MATLAB (data:1), or a structure's field (a Simulink export's "
            "sig.time); the same for --input-col and --output-col (data:5, sig:2).",
        ),
        once(
            "--fs",
            "fs_hz",
            type=FiniteFloat(min=0.0, min_open=True),
            default=None,
            help="Sampling rate, Hz, of a log without a time column (row n at n/fs s).",
        ),
        once("--time-unit", type=click.Choice(["s", "ms", "us"]), default="s", show_default=True),
        click.option(
            "--input-col", "input_cols", multiple=True, help="Input column; repeat per axis."
        ),
        click.option(
            "--output-col", "output_cols", multiple=True, help="Output column; repeat per axis."
        ),
        click.option(
            "--axis",
            "axis_names",
            multiple=True,
            help="Axis name, paired with the column pairs by order; alone, selects NAME_u/NAME_y.",
        ),
        once("--output-kind", type=click.Choice(["position", "velocity"])),
        once(
            "--input-unit",
            type=click.Choice(["V", "A", "N*m", "N"]),
            help="Unit of the input columns.  [default: V, with a warning]",
        ),
        click.option(
            "--output-unit",
            type=click.Choice(["rad", "deg", "m", "mm", "rad/s", "rpm", "m/s", "counts"]),
            multiple=True,
            help="Default rad, or rad/s with --output-kind velocity; once for all axes or "
            "once per axis.",
        ),
        click.option(
            "--counts-per-unit",
            type=float,
            multiple=True,
            help="Encoder counts per unit; once, or once per axis in counts.",
        ),
        click.option(
            "--counts-unit",
            type=click.Choice(["rad", "deg", "m", "mm"]),
            multiple=True,
            help="The unit --counts-per-unit refers to; once, or once per axis in counts.  "
            "[default: rad]",
        ),
        once(
            "--jitter-tol",
            type=float,
            default=0.05,
            show_default=True,
            help="Largest accepted time-step deviation, as a fraction of the step.",
        ),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def _read_axis_logs(log_path: str, columns: dict[str, Any]) -> tuple[Any, ...]:
    from smcid import DataError
    from smcid.identify import DEFAULT_INPUT_UNIT, axis_columns, output_scales, read_log

    try:
        specs = axis_columns(columns["input_cols"], columns["output_cols"], columns["axis_names"])
    except DataError as exc:
        raise click.UsageError(str(exc)) from None
    if columns["fs_hz"] is not None:
        source = click.get_current_context().get_parameter_source("time_col")
        if source is not None and source.name != "DEFAULT":
            raise click.UsageError(
                "give --time-col or --fs (a log without a time column), not both"
            )
    specs = _with_references(specs, columns.get("reference_cols") or ())
    try:
        output, specs = output_scales(
            specs,
            columns["output_unit"],
            columns["counts_per_unit"],
            columns["counts_unit"],
            output_kind=columns["output_kind"],
        )
    except DataError as exc:
        raise click.UsageError(str(exc)) from None
    return read_log(
        log_path,
        specs,
        time_col=columns["time_col"],
        time_unit=columns["time_unit"],
        output=output,
        output_kind=columns["output_kind"],
        input_unit=columns["input_unit"] or DEFAULT_INPUT_UNIT,
        jitter_tol=columns["jitter_tol"],
        fs_hz=columns["fs_hz"],
    )


def _unit_notes(columns: dict[str, Any]) -> list[str]:
    """The units a log was read in without being told (each named once)."""
    from smcid.identify import assumed_units

    return [
        f"Warning: {note}"
        for note in assumed_units(
            input_unit=columns["input_unit"],
            output_units=columns["output_unit"],
            output_kind=columns["output_kind"],
        )
    ]


def _with_references(specs: tuple[Any, ...], references: tuple[str, ...]) -> tuple[Any, ...]:
    """Each axis with its loop's reference column (--reference-col, one per axis by order)."""
    if not references:
        return specs
    if len(references) != len(specs):
        axes = "axis" if len(specs) == 1 else "axes"
        raise click.UsageError(
            f"--reference-col given {len(references)} times for {len(specs)} {axes}: give it "
            f"once per axis, in the order of the column pairs"
        )
    import dataclasses

    return tuple(
        dataclasses.replace(spec, reference_col=col)
        for spec, col in zip(specs, references, strict=True)
    )


def _controllers(texts: tuple[str, ...], n_axes: int) -> list[Any] | None:
    """--controller once (every axis), once per axis, or not given (None)."""
    if not texts:
        return None
    from smcid.identify import parse_controller

    return [parse_controller(text) for text in _per_axis("--controller", texts, n_axes)]


def _excitation(path: str | None, log_path: str, method: str) -> tuple[Any, list[str]]:
    """The log's test signal (given or a sidecar) and the notes to print once it succeeded."""
    from smcid.identify import excitation_for_log

    excitation, notes = excitation_for_log(log_path, excitation=path, method=method)
    return excitation, list(notes)


def _per_axis(option: str, values: tuple[Any, ...], n_axes: int) -> list:
    """An option once (every axis) or once per axis; otherwise a usage error."""
    from smcid import DataError
    from smcid.identify import per_axis

    try:
        return per_axis(option, values, n_axes)
    except DataError as exc:
        raise click.UsageError(str(exc)) from None


def _gains_per_axis(gains: tuple[float, ...], n_axes: int) -> list[float | None]:
    """--gain given once (all axes), once per axis (by order of the column pairs), or not."""
    return _per_axis("--gain", gains, n_axes)


def _bode_targets(path: str, names: tuple[str, ...]) -> list[Path]:
    """One file per axis: PATH itself for one axis, PATH_stem_NAME.suffix for several."""
    target = Path(path)
    if target.suffix.lower() not in (".png", ".svg"):
        raise click.UsageError(f"plot file {path!r} must end in .png or .svg")
    if len(names) == 1:
        return [target]
    return [target.with_name(f"{target.stem}_{name}{target.suffix}") for name in names]


def _save_figures(plots: tuple[Any, ...], targets: list[Path]) -> None:
    for plot, target in zip(plots, targets, strict=True):
        data = figure_bytes(plot.figure, fmt=target.suffix.lower()[1:], dpi=120)
        write_bytes_atomic(target, data)


def _tolerance_option(text: str | None) -> Any:
    """--tolerance as an identify Tolerance (None: the defaults); a usage error when bad."""
    if text is None:
        return None
    from smcid import DataError
    from smcid.identify import Tolerance

    try:
        return Tolerance.parse(text)
    except DataError as exc:
        raise click.UsageError(f"--tolerance: {exc}") from None


def _friction_option(family: str, no_friction: bool) -> str:
    """--friction FAMILY, or --no-friction (the same as --friction none)."""
    if no_friction and family not in ("auto", "none"):
        raise click.UsageError(f"--no-friction contradicts --friction {family}: give one")
    return "none" if no_friction else family
