"""The ``smcid`` command line: a thin click layer over sigcomp, identify and smc_design.

Results go to stdout as JSON (or to ``-o FILE``), progress and warnings to stderr.
Exit codes: 0 ok, 1 data/identification/design error, 2 usage error, 3 quality check failed.
Files are written atomically, so an error never leaves partial output.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from smcid._clikit import (
    CliError,
    FiniteFloat,
    InputFile,
    OutputFile,
    OutputFolder,
    SGain,
    SmcidGroup,
    StageProgress,
    emit_json,
    example,
    finish,
    once,
)
from smcid._common.atomic import (
    atomic_paths,
    write_bytes_atomic,
    write_text_atomic,
)
from smcid._common.figures import figure_bytes
from smcid._common.memory import prefer_small_pages


def _law_notice(gains: Any) -> None:
    """Warn on stderr when gains.json predates the boundary layer (what smc then runs)."""
    if gains.law_notice is not None:
        click.echo(f"Warning: {gains.law_notice}", err=True)


@click.group(cls=SmcidGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="smcid")
def main() -> None:
    """smcid: identify robot axes and design sliding-mode switching gains."""
    # Before any command imports numpy (smcid._common.memory says why).
    prefer_small_pages()


@main.command(
    epilog=example(
        "smcid excite -o signal.csv --n-samples 4096 --amplitude 1 --bias 0.5 --periods 4"
    )
    + "\n\n\b\n  smcid excite -o signal.csv --protocol reciprocating --stroke 1.0 --speed 0.2"
    " --n-samples 1024 --amplitude 1 --periods 24"
)
@click.option("-o", "--output", required=True, type=OutputFile(stdout=False), help="signal.csv")
@click.option(
    "--protocol",
    type=click.Choice(["tsp", "reciprocating"]),
    default="tsp",
    show_default=True,
    help="tsp: the signal alone; reciprocating: also a q_ref for your position loop.",
)
@click.option("--kind", type=click.Choice(["oatsp", "log"]), default="oatsp", show_default=True)
@click.option(
    "--n-samples", type=int, default=None, help="Samples per period [4096; reciprocating 1024]."
)
@click.option("--stretch", type=int, default=None, help="OATSP stretch m, samples [n-samples/4].")
@click.option("--fs", "fs_hz", type=float, default=1000.0, show_default=True, help="Sampling, Hz.")
@click.option(
    "--amplitude", type=float, default=1.0, show_default=True, help="Peak of abs(u - bias)."
)
@click.option("--bias", type=float, default=0.0, show_default=True, help="DC level added to u.")
@click.option(
    "--periods", type=int, default=None, help="Measured periods [4; reciprocating 16, in all]."
)
@click.option("--warmup", type=int, default=None, help="Warm-up periods [1] (tsp only).")
@click.option("--f-start", "f_start_hz", type=float, default=None, help="Log sweep start, Hz.")
@click.option("--f-stop", "f_stop_hz", type=float, default=None, help="Log sweep stop, Hz.")
@click.option("--stroke", type=float, default=None, help="Reciprocating: stroke S, rad or m.")
@click.option("--speed", type=float, default=None, help="Reciprocating: speed V, rad/s or m/s.")
@click.option("--ramp", "ramp_s", type=float, default=None, help="Reciprocating: ramp, s [0.25].")
@click.option(
    "--settle", "settle_s", type=float, default=None, help="Reciprocating: settling, s [0.5]."
)
@click.option(
    "--position-unit",
    type=click.Choice(["rad", "m"]),
    default=None,
    help="Reciprocating: unit of the stroke and q_ref [rad].",
)
@click.option(
    "--encoder-step",
    type=float,
    default=None,
    help="Reciprocating: encoder resolution, rad or m (dithers speed and strokes).",
)
@click.option(
    "--resolve-hz",
    type=float,
    default=None,
    help="Choose the period so a resonance at this frequency is resolved (bins 1/4 of its "
    "half-power width apart), and say so.",
)
@click.option(
    "--resolve-damping",
    type=float,
    default=None,
    help="Damping ratio of the resonance for --resolve-hz [0.02, the lightest expected].",
)
@click.option(
    "--start",
    type=float,
    default=None,
    help="Reciprocating: where the strokes begin, rad or m; q_ref stays in "
    "[start, start + stroke] [0].",
)
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=None,
    help="Recorded only; signals are deterministic.",
)
def excite(output: str, protocol: str, kind: str, **params: Any) -> None:
    """Write a periodic test signal and its signal.json sidecar.

    The signal goes to -o signal.csv (columns time_s,u; with --protocol reciprocating also
    q_ref), every parameter to signal.json.

    \b
    --protocol reciprocating: signal.csv gains q_ref (rad or m), a reference for your own
    position loop that strokes back and forth inside [--start, --start + --stroke] at
    --speed (--start 0 by default: from where the axis is; give the stroke's start inside
    the axis' range, e.g. a slide's travel, so it does not begin at an end stop); add u to the
    loop's drive output and log time, the total drive input and the position. The test
    signal's periods sit in the constant-velocity parts; keep its velocity swing below the
    speed (amplitude <= speed * kd / 2 for a PD loop with derivative gain kd). With
    --encoder-step the speed is moved to a fractional count per sample and the strokes start
    at sub-count offsets, so that quantization acts as noise (docs/protocol.md).

    --resolve-hz F (a resonance you expect, e.g. a belt's or a gear's): the period is the
    shortest power of two whose bins lie at most a quarter of the resonance's half-power width
    (2 x damping x F) apart, stated on stderr and in the summary's resolution; with
    --n-samples it is checked instead (docs/identification.md, flexible axes).
    """
    csv_path = Path(output)
    json_path = csv_path.with_suffix(".json")
    if csv_path.suffix.lower() == ".json":
        raise click.UsageError(f"-o {output}: the sidecar would overwrite it; use a .csv name")
    if protocol == "reciprocating":
        csv_text, json_text, summary = _reciprocating_files(kind, params)
    else:
        csv_text, json_text, summary = _tsp_files(kind, params)
    with atomic_paths(csv_path, json_path) as (csv_tmp, json_tmp):
        csv_tmp.write_text(csv_text, encoding="utf-8")
        json_tmp.write_text(json_text, encoding="utf-8")
    emit_json({"signal_csv": str(csv_path), "signal_json": str(json_path), **summary}, None)


_RECIPROCATING_OPTIONS = (
    ("stroke", "--stroke"),
    ("speed", "--speed"),
    ("ramp_s", "--ramp"),
    ("settle_s", "--settle"),
    ("position_unit", "--position-unit"),
    ("encoder_step", "--encoder-step"),
    ("start", "--start"),
)


def _tsp_files(kind: str, params: dict[str, Any]) -> tuple[str, str, dict[str, Any]]:
    """signal.csv, signal.json and the summary of a plain test signal."""
    from smcid.sigcomp import log_sweep, oatsp, signal_to_csv, signal_to_json

    for name, flag in _RECIPROCATING_OPTIONS:
        if params[name] is not None:
            raise click.UsageError(f"{flag} applies to --protocol reciprocating only")
    n_samples = 4096 if params["n_samples"] is None else params["n_samples"]
    band = (params["f_start_hz"], params["f_stop_hz"]) if kind == "log" else None
    resolution = _resolution(params, band)
    if resolution is not None:
        n_samples = resolution.n_samples
    common = {k: params[k] for k in ("fs_hz", "amplitude", "bias", "seed")}
    common["periods"] = 4 if params["periods"] is None else params["periods"]
    common["warmup"] = 1 if params["warmup"] is None else params["warmup"]
    if kind == "oatsp":
        for name, flag in (("f_start_hz", "--f-start"), ("f_stop_hz", "--f-stop")):
            if params[name] is not None:
                raise click.UsageError(f"{flag} applies to --kind log only")
        signal = oatsp(n_samples, params["stretch"], **common)
    else:
        if params["stretch"] is not None:
            raise click.UsageError("--stretch applies to --kind oatsp only")
        for name, flag in (("f_start_hz", "--f-start"), ("f_stop_hz", "--f-stop")):
            if params[name] is None:
                raise click.UsageError(f"{flag} is required with --kind log")
        signal = log_sweep(
            n_samples, f_start_hz=params["f_start_hz"], f_stop_hz=params["f_stop_hz"], **common
        )
    summary = {
        "kind": signal.kind,
        "n_samples": signal.n_samples,
        "stretch": signal.stretch,
        "periods": signal.periods,
        "warmup": signal.warmup,
        "total_samples": signal.total_samples,
        "duration_s": signal.total_samples / signal.fs_hz,
        "u_min": float(signal.period.min()),
        "u_max": float(signal.period.max()),
        "energy_per_period": signal.energy_per_period,
    }
    if resolution is not None:
        summary["resolution"] = resolution.to_dict()
    return signal_to_csv(signal), signal_to_json(signal), summary


def _resolution(params: dict[str, Any], band: tuple[float, float] | None) -> Any:
    """excite --resolve-hz: the period that resolves the resonance, stated on stderr."""
    from smcid.sigcomp import RESOLUTION_DAMPING, resolving_length

    if params["resolve_hz"] is None:
        if params["resolve_damping"] is not None:
            raise click.UsageError("--resolve-damping applies with --resolve-hz only")
        return None
    damping = RESOLUTION_DAMPING if params["resolve_damping"] is None else params["resolve_damping"]
    choice = resolving_length(
        params["resolve_hz"],
        fs_hz=params["fs_hz"],
        damping=damping,
        n_samples=params["n_samples"],
        band_hz=None if band is None or None in band else band,
    )
    click.echo(choice.statement(), err=True)
    return choice


def _reciprocating_files(kind: str, params: dict[str, Any]) -> tuple[str, str, dict[str, Any]]:
    """signal.csv (time_s,u,q_ref), signal.json and the summary of the reciprocating protocol."""
    from smcid.sigcomp import (
        DEFAULT_RAMP_S,
        DEFAULT_SETTLE_S,
        protocol_to_csv,
        protocol_to_json,
        reciprocating,
    )

    if kind != "oatsp":
        raise click.UsageError("--protocol reciprocating plays an OATSP: drop --kind log")
    for name, flag in (("stroke", "--stroke"), ("speed", "--speed")):
        if params[name] is None:
            raise click.UsageError(f"{flag} is required with --protocol reciprocating")
    if params["warmup"] is not None:
        raise click.UsageError(
            "--warmup applies to --protocol tsp; each stroke settles for --settle seconds"
        )
    if params["bias"] != 0.0:
        raise click.UsageError("--bias applies to --protocol tsp; the position loop sets the mean")
    for name, flag in (("f_start_hz", "--f-start"), ("f_stop_hz", "--f-stop")):
        if params[name] is not None:
            raise click.UsageError(f"{flag} applies to --kind log only")
    resolution = _resolution(params, None)
    n_samples = 1024 if params["n_samples"] is None else params["n_samples"]
    protocol = reciprocating(
        params["stroke"],
        params["speed"],
        n_samples=n_samples if resolution is None else resolution.n_samples,
        stretch=params["stretch"],
        fs_hz=params["fs_hz"],
        amplitude=params["amplitude"],
        periods=16 if params["periods"] is None else params["periods"],
        ramp_s=DEFAULT_RAMP_S if params["ramp_s"] is None else params["ramp_s"],
        settle_s=DEFAULT_SETTLE_S if params["settle_s"] is None else params["settle_s"],
        position_unit=params["position_unit"] or "rad",
        encoder_step=params["encoder_step"],
        seed=params["seed"],
        start=0.0 if params["start"] is None else params["start"],
    )
    signal = protocol.signal
    summary = {
        "protocol": "reciprocating",
        "kind": signal.kind,
        "n_samples": signal.n_samples,
        "stretch": signal.stretch,
        "periods": protocol.periods,
        "periods_per_stroke": protocol.periods_per_stroke,
        "strokes": protocol.strokes,
        "stroke": protocol.stroke,
        "speed": protocol.speed,
        "position_unit": protocol.position_unit,
        "encoder_step": protocol.encoder_step,
        "ramp_s": protocol.ramp_s,
        "settle_s": protocol.settle_s,
        "peak_acceleration": protocol.peak_acceleration,
        "total_samples": protocol.total_samples,
        "duration_s": protocol.duration_s,
        "u_min": float(signal.period.min()),
        "u_max": float(signal.period.max()),
        "start": protocol.start,
        "q_ref_min": protocol.start,
        "q_ref_max": protocol.start + protocol.stroke + float(protocol.stroke_offsets.max()),
    }
    if resolution is not None:
        summary["resolution"] = resolution.to_dict()
    return protocol_to_csv(protocol), protocol_to_json(protocol), summary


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
    from smcid._common.errors import DataError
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
    units = columns["output_unit"] or ("rad/s" if columns["output_kind"] == "velocity" else "rad",)
    try:
        output, specs = output_scales(
            specs, units, columns["counts_per_unit"], columns["counts_unit"]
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
    from smcid._common.errors import DataError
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
    from smcid._common.errors import DataError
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


@main.command(
    epilog=example(
        "smcid identify axis2.csv --input-col u2 --output-col q2 "
        "--axis axis2 --gain 64 -o model.json"
    )
)
@click.argument(
    "log_paths", metavar="LOG.csv|LOG.mat|LOG.parquet...", nargs=-1, required=True, type=InputFile()
)
@_log_column_options
@click.option(
    "--gain",
    "gains",
    type=float,
    multiple=True,
    help="Drive gain k (force per input unit): once for all axes, or once per axis by order.",
)
@click.option(
    "--method", type=click.Choice(["auto", "sigcomp", "idim"]), default="auto", show_default=True
)
@click.option(
    "--excitation",
    type=InputFile(),
    help="signal.json (default: LOG.signal.json or signal.json beside the log, if any).",
)
@click.option(
    "--friction",
    type=click.Choice(["auto", "coulomb", "asymmetric", "stribeck", "none"]),
    default="auto",
    is_flag=False,
    flag_value="auto",
    show_default=True,
    help="Friction family; auto (also a bare --friction): the one that predicts held-out "
    "blocks of the log best.",
)
@click.option("--no-friction", is_flag=True, help="Same as --friction none.")
@click.option(
    "--cutoff-hz", type=float, default=None, help="IDIM low-pass cut-off, Hz [from the data]."
)
@click.option(
    "--zero-velocity",
    type=float,
    default=None,
    help="IDIM: drop rows where abs(q') is below this, rad/s or m/s; 0 keeps every row "
    "[5 % of RMS].",
)
@click.option(
    "--input-timing",
    type=click.Choice(["held", "sample"]),
    default="held",
    show_default=True,
    help="IDIM force at sample n: held = (u[n-1]+u[n])/2 (a drive holds u), sample = u[n].",
)
@click.option("--asymmetric-friction", is_flag=True, help="Also fit Fv+/-, Fc+/- (IDIM).")
@click.option(
    "--reference-col",
    "reference_cols",
    multiple=True,
    help="Closed loop: the position reference the loop tracked (output's unit); once per axis.",
)
@click.option(
    "--controller",
    "controllers",
    multiple=True,
    help="Closed loop: controller.json or FORM:key=value,... (e.g. "
    "cascade:kp=160,kv=243,velocity=two-tap,saturation=10); once, or once per axis.",
)
@click.option(
    "--estimator",
    type=click.Choice(["auto", "iv", "ls", "output-error"]),
    default="auto",
    show_default=True,
    help="IDIM: iv (instrumental variables, consistent in closed loop; needs --reference-col; "
    "friction none, coulomb or asymmetric, stribeck falls back to ls) or ls (least squares); "
    "auto takes iv for a closed loop with its reference; output-error: auto's estimate refined "
    "by output error (multiple shooting), taken when it predicts held-out blocks of the log "
    "better (position logs only).",
)
@click.option(
    "--loop",
    type=click.Choice(["auto", "open", "closed"]),
    default="auto",
    show_default=True,
    help="How the log was recorded; auto: closed with a reference, else detected.",
)
@click.option(
    "--model",
    type=click.Choice(["auto", "rigid", "two-mass"]),
    default="auto",
    show_default=True,
    help="Axis model of a compressed response (TSP or protocol log): auto takes two-mass "
    "(a resonance pair) only when a likelihood-ratio test against rigid finds the pair "
    "significant; IDIM logs are rigid.",
)
@click.option(
    "--tolerance",
    default=None,
    metavar="SHARE|NAME=SHARE,...",
    help="IDIM sensitivity check: a move fails only beyond this share (J, B of their value; "
    "Fc, offset of the RMS force), e.g. 0.02 or J=0.01,B=0.02 [0.01 each].",
)
@click.option(
    "--max-delay-samples",
    type=click.IntRange(0, 100),
    default=0,
    show_default=True,
    help="IDIM: also try input delays of -D..D samples (negative: the output leads the input).",
)
@click.option(
    "--min-fit",
    type=FiniteFloat(0.0, 100.0),
    default=50.0,
    show_default=True,
    help="Quality check: lowest acceptable fit_percent, %.",
)
@click.option(
    "--pool",
    is_flag=True,
    help="LOGs are repeated runs of one test: identify each, then pool them per axis (random "
    "effects: the interval predicts a further run).",
)
@click.option("-o", "--output", type=OutputFile(), default=None, help="model.json")
@click.option("--bode", "bode_path", type=OutputFile(stdout=False), help="Bode plot .png/.svg")
def identify(log_paths: tuple[str, ...], **opts: Any) -> None:
    """Identify J, B, Fc and offset of each axis in a log.

    The model (model.json) goes to stdout, and to -o FILE if given.

    \b
    Methods: sigcomp (a log of the known test signal, --excitation or a sidecar signal.json)
    or idim (any log, closed loop and position-only included; the cut-off is chosen from the
    data unless --cutoff-hz is given). auto picks sigcomp when it can and says why in
    method_reason. --friction auto (the default) fits the Coulomb, asymmetric and Stribeck
    friction families and keeps the simplest one that no richer one predicts held-out blocks
    of the log significantly better than (model.json friction.selection). LOG may be .csv,
    .mat (v4-v7.3) or .parquet. Exit 3 after writing the result when a quality check fails
    (fit below --min-fit, a J/B standard error above 20 %, the IDIM sensitivity check: an
    estimate that moves with the band or the zero-velocity rows by more than 3 standard errors
    and by more than --tolerance; a sample rate below 50 Hz or above 200 kHz: a time column in
    another unit, see --time-unit; an input in V beyond 1000 V; an input delay the fit points
    to, see --max-delay-samples; a compressed response the rigid model does not explain: a
    resonance pair, a reduced chi-square far above 1 or an acausal delay, named with the
    resonance's frequency; see --model). A two-mass axis carries model.json's flexible block
    (f_ar, f_r, their damping, the physical inertias, stiffness and damping, with sigma);
    J and B are then its rigid J and B.

    \b
    Closed loop: with the loop's reference (--reference-col) the default estimator is IDIM-IV
    (instrumental variables), consistent where least squares are biased by the loop; with the
    controller (--controller) its instruments come from the model simulated in the same loop.

    With --pool and several LOGs (repeated runs of one test, same columns): each run is
    identified alike and the runs are pooled per axis; every run's value and the between-run
    scatter are in diagnostics.pool, and each J_stderr, B_stderr, ... is the predictive one
    (±1.96 of it is the 95 % interval of a further run). Exit 3 also when a run fails its check.
    """
    if opts["pool"] or len(log_paths) > 1:
        _identify_pooled(log_paths, opts)
        return
    _identify_one(log_paths[0], opts)


def _identify_pooled(log_paths: tuple[str, ...], opts: dict[str, Any]) -> None:
    """identify --pool: every run identified alike, then pooled per axis."""
    from smcid._common.verdict import Verdict
    from smcid.identify import identify_logs, pool_models, quality_verdict

    if not opts["pool"]:
        raise click.UsageError(
            f"{len(log_paths)} logs given: pass --pool to pool repeated runs of one test, or "
            "identify each log on its own (smcid merge joins axes of separate logs)"
        )
    if len(log_paths) < 2:
        raise click.UsageError("--pool needs at least two logs (repeated runs of one test)")
    if opts["bode_path"]:
        raise click.UsageError("--bode applies to one log; plot each run with smcid bode")
    runs, failures = [], []
    for path in log_paths:  # a run that fails its own check is named in the pooled verdict
        logs = _read_axis_logs(path, opts)
        excitation, _ = _excitation(opts["excitation"], path, opts["method"])
        model = identify_logs(
            logs,
            method=opts["method"],
            gains=_gains_per_axis(opts["gains"], len(logs)),
            friction=_friction_option(opts["friction"], opts["no_friction"]),
            excitation=excitation,
            cutoff_hz=opts["cutoff_hz"],
            zero_velocity=opts["zero_velocity"],
            asymmetric=opts["asymmetric_friction"],
            max_delay_samples=opts["max_delay_samples"],
            input_timing=opts["input_timing"],
            controllers=_controllers(opts["controllers"], len(logs)),
            estimator=opts["estimator"],
            loop=opts["loop"],
            tolerance=_tolerance_option(opts["tolerance"]),
            model=opts["model"],
        )
        runs.append((path, model))
        run_verdict = quality_verdict(model, min_fit_percent=opts["min_fit"])
        failures += [f"{path}: {failure}" for failure in run_verdict.failures]
    pooled = pool_models(runs)
    verdict = Verdict(tuple(failures)) + quality_verdict(pooled, min_fit_percent=opts["min_fit"])
    result = pooled.to_dict()
    if opts["output"] not in (None, "-"):
        emit_json(result, opts["output"])
    emit_json(result, None)
    for note in _unit_notes(opts):
        click.echo(note, err=True)
    for axis in pooled.axes:
        for warning in axis.warnings:
            click.echo(f"Warning: {axis.name}: {warning}", err=True)
        click.echo(f"{axis.name}: {axis.method_reason}", err=True)
    finish(verdict)


def _identify_one(log_path: str, opts: dict[str, Any]) -> None:
    from smcid.identify import identify_logs, quality_verdict

    logs = _read_axis_logs(log_path, opts)
    gains = _gains_per_axis(opts["gains"], len(logs))
    controllers = _controllers(opts["controllers"], len(logs))
    notes = _unit_notes(opts)
    targets = (
        _bode_targets(opts["bode_path"], tuple(a.name for a in logs)) if opts["bode_path"] else []
    )
    excitation, found = _excitation(opts["excitation"], log_path, opts["method"])
    notes += found
    model = identify_logs(
        logs,
        method=opts["method"],
        gains=gains,
        friction=_friction_option(opts["friction"], opts["no_friction"]),
        excitation=excitation,
        cutoff_hz=opts["cutoff_hz"],
        zero_velocity=opts["zero_velocity"],
        asymmetric=opts["asymmetric_friction"],
        max_delay_samples=opts["max_delay_samples"],
        input_timing=opts["input_timing"],
        controllers=controllers,
        estimator=opts["estimator"],
        loop=opts["loop"],
        tolerance=_tolerance_option(opts["tolerance"]),
        model=opts["model"],
    )
    plots: tuple[Any, ...] = ()
    if targets:
        from smcid.identify import bode_plots  # matplotlib: imported only when plotting

        plots = bode_plots(logs, model, excitation=excitation)
    verdict = quality_verdict(model, min_fit_percent=opts["min_fit"])
    result = model.to_dict()
    if opts["output"] not in (None, "-"):
        emit_json(result, opts["output"])
    _save_figures(plots, targets)
    emit_json(result, None)
    for note in notes:
        click.echo(note, err=True)
    for axis in model.axes:
        for warning in axis.warnings:
            click.echo(f"Warning: {axis.name}: {warning}", err=True)
        click.echo(f"{axis.name}: method {axis.method} ({axis.method_reason})", err=True)
        units = axis.units
        click.echo(
            f"{axis.name}: units J {units.get('J')}, B {units.get('B')}, Fc and offset "
            f"{units.get('Fc')} (input in {axis.input_unit})",
            err=True,
        )
    finish(verdict)


@main.command(
    epilog=example(
        "smcid bode model.json axis2.csv --input-col u2 --output-col q2 --axis axis2 -o bode.png"
    )
)
@click.argument("model_path", metavar="MODEL.json", type=InputFile())
@click.argument("log_path", metavar="LOG.csv|LOG.mat|LOG.parquet", type=InputFile())
@_log_column_options
@click.option(
    "--excitation",
    type=InputFile(),
    help="signal.json (default: LOG.signal.json or signal.json beside the log, if any).",
)
@click.option("--reference", type=InputFile(), help="Reference model.json.")
@click.option("-o", "--output", required=True, type=OutputFile(stdout=False), help=".png/.svg")
def bode(model_path: str, log_path: str, **opts: Any) -> None:
    """Bode plot of a log's measured response against a model.

    LOG's response against MODEL.json's, and a reference model's (e.g. the truth). The
    measured response is the compressed one when the log holds the known test signal
    (--excitation, or a sidecar found as identify finds it), else an H1 estimate. A JSON
    summary (file and response source per axis) goes to stdout.
    """
    from smcid.identify import bode_plots, load_model

    model = load_model(model_path)
    reference = load_model(opts["reference"]) if opts["reference"] else None
    logs = _read_axis_logs(log_path, opts)
    targets = _bode_targets(opts["output"], tuple(a.name for a in logs))
    excitation, notes = _excitation(opts["excitation"], log_path, "auto")
    plots = bode_plots(logs, model, excitation=excitation, reference=reference)
    _save_figures(plots, targets)
    for note in notes:
        click.echo(note, err=True)
    for target in targets:
        click.echo(f"wrote {target}", err=True)
    summary = {
        "axes": [
            {
                "name": log.name,
                "file": str(target),
                "source": plot.source,
                "input_timing": model.axis(log.name).input_timing,
            }
            for log, plot, target in zip(logs, plots, targets, strict=True)
        ]
    }
    emit_json(summary, None)


@main.command(
    epilog=example(
        "smcid compare model.json fresh.csv --input-col u2 --output-col q2 --axis axis2 "
        "-o compare.json --plot compare.png\n"
        "  smcid compare coulomb.json stribeck.json fresh.csv --simulate -o compare.json"
    )
)
@click.argument("paths", metavar="MODEL.json... LOG...", nargs=-1, required=True, type=InputFile())
@_log_column_options
@click.option("-o", "--output", type=OutputFile(), default=None, help="compare.json")
@click.option(
    "--plot",
    "plot_path",
    type=OutputFile(stdout=False),
    help="Plot .png/.svg (of the first model given).",
)
@click.option(
    "--min-fit",
    type=FiniteFloat(0.0, 100.0),
    default=50.0,
    show_default=True,
    help="Quality check: lowest acceptable force_fit_percent, %.",
)
@click.option(
    "--simulate",
    is_flag=True,
    help="Rank by the open-loop simulation error (simulation_rmse) instead of the force "
    "residual's.",
)
@click.option(
    "--init-samples",
    type=click.IntRange(3, None),
    default=20,
    show_default=True,
    help="Samples the open-loop simulation takes its initial state from (not scored).",
)
@click.option(
    "--cutoff-hz",
    type=float,
    default=None,
    help="Pre-filter cut-off for every model, Hz [chosen from the log].",
)
def compare(paths: tuple[str, ...], **opts: Any) -> None:
    """Check and rank models on logs: fit, simulation, residuals.

    Ideally against fresh logs, not the ones the models were identified from. The .json
    arguments are models, the others logs.

    \b
    Per axis and model, on one pre-filter fixed by the log (recorded in compare.json):
    force_fit_percent (the inverse model predicting k*u from the filtered output),
    simulation_rmse and simulation_fit_percent (the model simulated open loop from u after
    --init-samples samples, the state taken from them, exact stick-slip, no drift removed),
    and the residual test (the model errors the residual carries beyond its noise: J, viscous
    and Coulomb terms of each direction, a Stribeck rise, a delay; each failing only when
    significant and material). Several models are ranked per axis, each difference with a
    paired test. Exit 3 after writing when the (best-ranked) model fails the residual test or
    its force fit is below --min-fit.
    """
    from smcid.identify import compare_models, load_model, plot_compare

    model_paths = [p for p in paths if p.lower().endswith(".json")]
    log_paths = [p for p in paths if not p.lower().endswith(".json")]
    if not model_paths or not log_paths:
        raise click.UsageError(
            f"compare needs at least one MODEL.json and one LOG; got {len(model_paths)} "
            f"model(s) and {len(log_paths)} log(s)"
        )
    models = [(path, load_model(path)) for path in model_paths]
    logs = [log for log_path in log_paths for log in _read_axis_logs(log_path, opts)]
    targets: list[Path] = []
    if opts["plot_path"]:
        targets = _bode_targets(opts["plot_path"], tuple(log.name for log in logs))
    result = compare_models(
        models,
        logs,
        metric="simulation" if opts["simulate"] else "force",
        cutoff_hz=opts["cutoff_hz"],
        init_samples=opts["init_samples"],
    )
    first = result.comparisons[0]
    plots = [plot_compare(axis) for axis in first.axes] if targets else []
    document = result.to_dict()
    if opts["output"] not in (None, "-"):
        emit_json(document, opts["output"])
    _save_figures(tuple(plots), targets)
    emit_json(document, None)
    for ranking in result.rankings if len(models) > 1 else ():
        click.echo(f"{ranking.axis}: {ranking.describe()}", err=True)
    finish(result.verdict(min_fit_percent=opts["min_fit"]))


@main.command(epilog=example("smcid merge axis1.json axis2.json axis3.json -o model.json"))
@click.argument(
    "model_paths", metavar="A.json B.json ...", nargs=-1, required=True, type=InputFile()
)
@click.option("-o", "--output", type=OutputFile(), default=None, help="model.json")
@click.option(
    "--pool",
    is_flag=True,
    help="The files are repeated runs: pool each axis over them (random effects) instead.",
)
def merge(model_paths: tuple[str, ...], output: str | None, pool: bool) -> None:
    """Merge per-axis models into one model.json (or --pool runs).

    For axes identified from separate logs (one excitation per axis, as the demo does).

    The axes keep the order of the files. Two axes of the same name, or axes in different force
    units (with and without --gain, or per V beside per A), are an error. With --pool the
    files are runs of the same axes: each axis name must be in at least two of them, and the
    pooled axis carries the random-effects mean, the predictive standard errors and
    diagnostics.pool (every run's value and the between-run scatter).
    """
    from smcid.identify import load_model, merge_models, pool_models

    models = [(path, load_model(path)) for path in model_paths]
    merged = pool_models(models) if pool else merge_models(models)
    emit_json(merged.to_dict(), output)
    if output not in (None, "-"):
        click.echo(f"wrote {output}: axes {', '.join(merged.names)}", err=True)


@main.command(
    "export-c", epilog=example("smcid export-c gains.json -o c_out/ --variant smc --real float")
)
@click.argument("gains_path", metavar="gains.json", type=InputFile())
@click.option(
    "-o",
    "--output",
    "out_dir",
    required=True,
    type=OutputFolder(),
    help="Directory for smcid_controller.h and smcid_controller.c (created if missing).",
)
@click.option(
    "--variant",
    type=click.Choice(["smc", "smc-deadzone", "smc-plain"]),
    default="smc",
    show_default=True,
)
@click.option(
    "--real",
    type=click.Choice(["double", "float"]),
    default="double",
    show_default=True,
    help="Default SMCID_REAL (a build may override it with -DSMCID_REAL=...).",
)
@click.option(
    "--trajectory",
    "trajectories",
    multiple=True,
    help="Warn if this move (paper-sim, paper-exp or a CSV) exceeds the rates the band holds for.",
)
def export_c_command(
    gains_path: str, out_dir: str, variant: str, real: str, trajectories: tuple[str, ...]
) -> None:
    """Export the sliding-mode controller of gains.json as C99 source."""
    from smcid.smc_design import (
        POSITION_UNITS,
        export_c,
        load_gains,
        load_scara_params,
        load_trajectory,
        rate_exceedances,
    )

    gains = load_gains(gains_path)
    params = load_scara_params() if trajectories else None
    moves = [load_trajectory(name, params) for name in trajectories]
    export = export_c(gains_path, variant=variant, real=real)
    if variant == "smc":
        _law_notice(gains)
    units = POSITION_UNITS if len(gains.axes) == len(POSITION_UNITS) else ()
    for move in moves:
        for found in rate_exceedances(gains, move, position_units=units):
            click.echo(f"Warning: {found.message}", err=True)
    names = list(export.files)
    with atomic_paths(*(Path(out_dir) / name for name in names)) as temps:
        for name, tmp in zip(names, temps, strict=True):
            tmp.write_text(export.files[name], encoding="utf-8", newline="\n")
    emit_json({"directory": str(out_dir), **export.to_dict()}, None)


@main.command(
    epilog=example(
        "smcid validate gains.json --payload 0 --payload 8 --controllers smc,pd,ct -o val/"
    )
)
@click.argument("gains_path", metavar="GAINS.json", type=InputFile())
@click.option(
    "--payload", "payloads", type=float, multiple=True, help="Payload, kg; repeat [0, 2, 4, 6, 8]."
)
@click.option(
    "--controllers",
    default="smc,smc-deadzone,smc-plain,pd,ct",
    show_default=True,
    help="Comma list of smc, smc-deadzone, smc-plain, pd, ct.",
)
@click.option(
    "--trajectory",
    "trajectories",
    multiple=True,
    help="paper-sim, paper-exp or a CSV file (time_s,q1..q4) [paper-sim].",
)
@click.option("--monte-carlo", type=int, default=0, show_default=True, help="Perturbed robots.")
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    help="Seed of the Monte Carlo.",
)
@click.option(
    "--model",
    "model_path",
    type=InputFile(),
    default=None,
    help="model.json: its J/B stderrs set the Monte-Carlo spread [the gains' J/B box].",
)
@click.option(
    "--plant",
    "plant_path",
    type=InputFile(),
    default=None,
    help="plant.json: simulate each axis as J q'' + B q' + f(q') + F(t) = k u on its limits, "
    "read through its measurement and driven through its actuator [the built-in SCARA].",
)
@click.option(
    "--ideal-instruments",
    is_flag=True,
    default=False,
    help="--plant: read the true state and drive exactly, ignoring plant.json's measurement "
    "and actuator (to compare).",
)
@click.option(
    "--plots/--no-plots",
    default=True,
    show_default=True,
    help="Write the PNG figures beside validation.json (--no-plots: the JSON and the checks "
    "alone, for quick iterations).",
)
@click.option("-o", "--output", required=True, type=OutputFolder(), help="DIR")
def validate(
    gains_path: str,
    payloads: tuple[float, ...],
    controllers: str,
    trajectories: tuple[str, ...],
    monte_carlo: int,
    seed: int,
    model_path: str | None,
    plant_path: str | None,
    ideal_instruments: bool,
    plots: bool,
    output: str,
) -> None:
    """Simulate the gains against PD and computed torque.

    Writes DIR/validation.json and the validation plots (PNG).

    \b
    With --plant: worst-case and random-walk disturbances inside each axis' [F_min, F_max],
    moves at its rates and range (or --trajectory CSV: time_s + one column per axis), the
    existence condition over a state grid; exit 3 when an existence check fails.
    """
    from smcid.identify import load_model
    from smcid.smc_design import (
        DEFAULT_PAYLOADS_KG,
        load_gains,
        load_scara_params,
        write_validation_dir,
    )
    from smcid.smc_design import validate as run_validation

    gains = load_gains(gains_path)
    _law_notice(gains)
    model = None if model_path is None else load_model(model_path)
    if plant_path is not None:
        if payloads:
            raise click.UsageError("--payload applies to the built-in SCARA, not to --plant")
        if len(trajectories) > 1:
            raise click.UsageError("--plant takes at most one --trajectory CSV")
        options = {
            "controllers": controllers.split(","),
            "monte_carlo": monte_carlo,
            "seed": seed,
            "instruments": not ideal_instruments,
        }
        trajectory = trajectories[0] if trajectories else None
        _validate_plant(gains, plant_path, model, trajectory, options, output, plots)
        return
    if ideal_instruments:
        raise click.UsageError("--ideal-instruments applies to --plant only")
    params = load_scara_params()
    with StageProgress() as progress:
        report = run_validation(
            gains,
            payloads_kg=payloads or DEFAULT_PAYLOADS_KG,
            controllers=controllers.split(","),
            trajectories=trajectories or ("paper-sim",),
            monte_carlo=monte_carlo,
            seed=seed,
            progress=lambda done, total: progress("Monte Carlo", done, total),
            run_progress=lambda done, total: progress("simulations", done, total),
            params=params,
            model=model,
        )
        files = write_validation_dir(
            report,
            gains,
            params,
            output,
            progress=lambda done, total: progress("figures", done, total),
            figures=plots,
        )
    summary = report.summary()
    summary["output_dir"] = str(output)
    summary["files"] = files
    emit_json(summary, None)
    for warning in report.warnings:
        click.echo(f"Warning: {warning}", err=True)
    finish(report.verdict())


def _validate_plant(
    gains: Any,
    plant_path: str,
    model: Any,
    trajectory: str | None,
    options: dict[str, Any],
    output: str,
    plots: bool = True,
) -> None:
    """``validate --plant``: the design on the described axes; exit 3 when a check fails."""
    from smcid.smc_design import load_plant, validate_plant, write_plant_validation_dir

    with StageProgress() as stages:

        def progress(done: int, total: int) -> None:
            stages("simulations", done, total)

        report = validate_plant(
            gains,
            load_plant(plant_path),
            trajectory=trajectory,
            model=model,
            progress=progress,
            source=plant_path,
            **options,
        )
    files = write_plant_validation_dir(report, gains, output, figures=plots)
    summary = report.summary()
    summary["output_dir"] = str(output)
    summary["files"] = files
    emit_json(summary, None)
    verdict = report.verdict()
    if model is not None:
        from smcid.identify import quality_verdict

        # one verdict: a model that failed its identification fails the sign-off here too
        verdict = verdict + quality_verdict(model)
    finish(verdict)


@main.command(epilog=example("smcid design model.json -o gains.json --report report.html"))
@click.argument("model_path", metavar="model.json", type=InputFile())
@click.option(
    "--plant",
    "plant_path",
    type=InputFile(),
    default=None,
    help="plant.json: your machine's F range, rates and limits per axis [the built-in SCARA].",
)
@click.option(
    "--disturbance-log",
    "disturbance_log",
    metavar="LOG.csv",
    type=InputFile(),
    default=None,
    help="A closed-loop log of the axes at work (identify's column options): F = k u - J q'' "
    "- B q' sets each axis' F range and rates.",
)
@_log_column_options
@click.option("--cutoff-hz", type=float, default=None, help="--disturbance-log: cut-off, Hz.")
@click.option(
    "--disturbance-margin",
    type=FiniteFloat(0.0, 10.0),
    default=0.1,
    show_default=True,
    help="--disturbance-log: margin on both sides, share of the measured range.",
)
@click.option(
    "--write-plant",
    "plant_out",
    type=OutputFile(stdout=False),
    default=None,
    help="--disturbance-log: also write the plant.json taken from the log.",
)
@click.option(
    "--axes",
    default=None,
    help="Comma list of the axes to design, e.g. axis1,axis2 (on the SCARA the others are held).",
)
@click.option(
    "--slope",
    "slopes",
    type=float,
    multiple=True,
    help="Switching-line slope c, 1/s; once for all axes or once per axis "
    "[SCARA: 15,15,12,20; --plant: half of B/J].",
)
@click.option("--payload-max", type=float, default=8.0, show_default=True, help="Payload, kg.")
@click.option(
    "--trajectory",
    "trajectories",
    multiple=True,
    help="paper-sim, paper-exp or a CSV file (time_s,q1..q4); repeat to cover several [paper-sim].",
)
@click.option("--margin", type=float, default=0.1, show_default=True, help="Inequality margin.")
@click.option(
    "--s-gain",
    type=SGain(),
    default=0.0,
    show_default=True,
    help="Term -K*s in the law: 0 (c < B/J), auto (the smallest K the slope needs) or K.",
)
@click.option(
    "--encoder-counts",
    type=click.IntRange(min=1),
    default=None,
    help="Counts per motor revolution of the encoders the law reads [ideal measurement].",
)
@click.option(
    "--rate-headroom",
    type=FiniteFloat(min=1.0),
    default=1.0,
    show_default=True,
    help="The band also holds for the moves run this many times faster.",
)
@click.option("-o", "--output", type=OutputFile(), default=None, help="gains.json")
@click.option(
    "--report",
    "report_path",
    type=OutputFile(stdout=False),
    default=None,
    help="report.html (+ report.md and PNGs beside it): model, gains, envelope, validation.",
)
@click.option(
    "--compare",
    "compare_path",
    type=InputFile(),
    default=None,
    help="compare.json (smcid compare): its residual test in the --report.",
)
def design(model_path: str, **opts: Any) -> None:
    """Design sliding-mode switching gains for an identified model.

    Every gain satisfies the existence condition (Eq. 15) with the required margin; the
    gains go to stdout as gains.json (and to -o FILE).

    \b
    Without --plant the model is the built-in SCARA's (axes axis1..axis4; a model of some
    of them designs those, the others held). With --plant plant.json every model axis the
    plant names is designed from the plant's F range, rates and drive limit; with
    --disturbance-log LOG.csv from the F range and rates measured on the log's axes.
    """
    from smcid.identify import load_model

    model = load_model(model_path)
    chosen = None if opts["axes"] is None else tuple(a.strip() for a in opts["axes"].split(","))
    if opts["plant_path"] is not None and opts["disturbance_log"] is not None:
        raise click.UsageError("give --plant or --disturbance-log, not both")
    if opts["disturbance_log"] is None:
        for key in ("plant_out", "cutoff_hz"):
            if opts[key] is not None:
                flag = "--write-plant" if key == "plant_out" else "--cutoff-hz"
                raise click.UsageError(f"{flag} applies to --disturbance-log only")
    if opts["compare_path"] is not None and opts["report_path"] is None:
        raise click.UsageError("--compare applies to --report only")
    compare = _read_compare(opts["compare_path"], model)
    if opts["plant_path"] is not None or opts["disturbance_log"] is not None:
        # A described plant states its rates as limits and has no gear for an encoder count.
        for key, flag, unset in (
            ("encoder_counts", "--encoder-counts", None),
            ("rate_headroom", "--rate-headroom", 1.0),
            ("trajectories", "--trajectory", ()),
        ):
            if opts[key] != unset:
                raise click.UsageError(f"{flag} applies to the built-in SCARA only, not --plant")
        _design_plant(model, chosen, opts, compare)
        return
    from smcid.smc_design import DEFAULT_PAYLOADS_KG, design_for_scara

    payload_max = opts["payload_max"]
    result = design_for_scara(
        model,
        trajectory=opts["trajectories"] or ("paper-sim",),
        slopes=opts["slopes"] or None,
        payload_max_kg=payload_max,
        margin=opts["margin"],
        axes=chosen,
        s_gain=opts["s_gain"],
        rate_headroom=opts["rate_headroom"],
        encoder_counts=opts["encoder_counts"],
    )
    for warning in result.design.warnings:
        click.echo(f"Warning: {warning}", err=True)
    if opts["report_path"] is not None:
        from smcid.smc_design import write_design_report

        grid = (*(m for m in DEFAULT_PAYLOADS_KG if m < payload_max), payload_max)
        with StageProgress() as progress:
            files = write_design_report(
                result.design,
                result.envelope,
                opts["report_path"],
                model=model,
                trajectory=(opts["trajectories"] or ("paper-sim",))[0],
                payloads_kg=grid,
                compare=compare,
                progress=progress,
            )
        click.echo(f"Report: {files.html_path} and {files.markdown_path.name}", err=True)
    emit_json(result.design.to_dict(), opts["output"])


def _read_compare(path: str | None, model: Any) -> Any:
    """compare.json for the report: validated, and of axes the model has."""
    if path is None:
        return None
    from smcid._common.errors import DataError
    from smcid._common.jsonio import read_json
    from smcid.smc_design import read_compare

    compare = read_compare(read_json(path), source=path)
    unknown = [a.name for a in compare.axes if a.name not in model.names]
    if unknown:
        raise DataError(
            f"{path}: axis {unknown[0]!r} is not in the model (axes {', '.join(model.names)})"
        )
    return compare


def _design_plant(
    model: Any, axes: tuple[str, ...] | None, opts: dict[str, Any], compare: Any = None
) -> None:
    """``design --plant`` or ``--disturbance-log``: the model axes the plant describes."""
    from smcid.smc_design import design_for_plant, load_plant

    estimates: tuple[Any, ...] = ()
    if opts["plant_path"] is not None:
        source = opts["plant_path"]
        plant = load_plant(source)
    else:
        from smcid.smc_design import disturbance_plant

        source = opts["disturbance_log"]
        plant, estimates = disturbance_plant(
            _read_axis_logs(source, opts),
            model,
            margin=opts["disturbance_margin"],
            cutoff_hz=opts["cutoff_hz"],
            source=source,
        )
        for e in estimates:
            click.echo(
                f"{e.name}: F measured in [{e.F_min_nominal:.4g}, {e.F_max_nominal:.4g}], "
                f"bounds [{e.F_min:.4g}, {e.F_max:.4g}] (J/B box and "
                f"{100 * e.margin:g} % margin)",
                err=True,
            )
    result = design_for_plant(
        model,
        plant,
        axes=axes,
        slopes=opts["slopes"] or None,
        margin=opts["margin"],
        s_gain=opts["s_gain"],
        source=source,
    )
    for warning in result.warnings:
        click.echo(f"Warning: {warning}", err=True)
    if opts["plant_out"] is not None:
        emit_json(plant.to_dict(), opts["plant_out"])
    if opts["report_path"] is not None:
        from smcid.smc_design import validate_plant, write_plant_report

        with StageProgress() as progress:
            validation = validate_plant(
                result.design,
                result.plant,
                model=model,
                progress=lambda done, total: progress("simulations", done, total),
                source=source,
            )
            files = write_plant_report(
                result.design,
                validation,
                opts["report_path"],
                model=model,
                disturbance=estimates,
                compare=compare,
                progress=progress,
            )
        click.echo(f"Report: {files.html_path} and {files.markdown_path.name}", err=True)
    emit_json(result.design.to_dict(), opts["output"])


@main.command(
    epilog=example("smcid sweep gains.json --param M1d --values 0.2,0.3,0.4 --axes axis3 -o sweep/")
)
@click.argument("gains_path", metavar="gains.json", type=InputFile())
@click.option("--param", type=click.Choice(["M1d", "D"]), required=True, help="Swept parameter.")
@click.option(
    "--values",
    required=True,
    help="Comma list: M1d's half-width about the zone centre (V), or D (Eq. 16's distance).",
)
@click.option("--relative", is_flag=True, help="Values are multiples of the design's own.")
@click.option("--axes", default=None, help="Comma list of the axes swept [every axis].")
@click.option(
    "--plant",
    "plant_path",
    type=InputFile(),
    default=None,
    help="plant.json: validate on the described plant [the built-in SCARA].",
)
@click.option(
    "--payload", "payloads", type=float, multiple=True, help="Payload, kg; repeat [0, 2, 4, 6, 8]."
)
@click.option(
    "--trajectory",
    "trajectories",
    multiple=True,
    help="paper-sim, paper-exp or a CSV file (time_s,q1..q4) [paper-sim].",
)
@click.option("-o", "--output", required=True, type=OutputFolder(), help="DIR")
def sweep(
    gains_path: str,
    param: str,
    values: str,
    relative: bool,
    axes: str | None,
    plant_path: str | None,
    payloads: tuple[float, ...],
    trajectories: tuple[str, ...],
    output: str,
) -> None:
    """Sweep the dead zone's M1d or D: tracking error against chattering.

    Each value is validated with the discrete dead-zone law (smc-deadzone); DIR gets
    sweep.json, tradeoff.png and sweep.html/.md. A value the designer would not choose (an
    M1d below the at-rest load, a narrower zone) is run for replay, with a warning.
    """
    from smcid.smc_design import (
        AXIS_NAMES,
        DEFAULT_PAYLOADS_KG,
        load_for_replay,
        load_scara_params,
        write_sweep_dir,
    )
    from smcid.smc_design import sweep as run_sweep

    try:
        numbers = [float(v) for v in values.split(",")]
    except ValueError:
        raise click.UsageError(f"--values {values!r} must be a comma list of numbers") from None
    gains = load_for_replay(gains_path)
    for warning in gains.warnings:
        click.echo(f"Warning: {warning}", err=True)
    chosen = None if axes is None else tuple(a.strip() for a in axes.split(","))
    plant_description = None
    if plant_path is not None:
        from smcid.smc_design import load_plant

        if payloads or trajectories:
            raise click.UsageError("--payload and --trajectory apply to the built-in SCARA")
        plant_description = load_plant(plant_path)
    result = run_sweep(
        gains,
        param,
        numbers,
        axes=chosen,
        relative=relative,
        plant=plant_description,
        trajectories=trajectories or ("paper-sim",),
        payloads_kg=payloads or DEFAULT_PAYLOADS_KG,
        params=None if plant_path is not None else load_scara_params(),
        source=plant_path or "plant.json",
    )
    for point in result.points:
        for warning in point.warnings:
            click.echo(f"Warning: {param}={point.value:g}: {warning}", err=True)
    if plant_description is not None:
        linear = [plant_description.axis(n).linear for n in result.axes]
    else:
        linear = [AXIS_NAMES.index(n) == 2 if n in AXIS_NAMES else False for n in result.axes]
    input_units = [gains.axis(n).input_unit for n in result.axes]
    files = write_sweep_dir(result, linear, output, input_units=input_units)
    emit_json({**result.to_dict(), "output_dir": str(output), "files": files}, None)


@main.group(epilog=example("smcid plant scara -o plant.json"))
def plant() -> None:
    """Describe a plant by its limits: plant.json.

    The file (schema smcid.plant/1) that smcid design --plant and validate --plant read.
    """


@plant.command(
    "init",
    epilog=example("smcid plant init --axes slide:linear,arm:rotary --model model.json -o p.json"),
)
@click.option(
    "--axes",
    "axes_text",
    required=True,
    help="Comma list of name:kind, kind linear (m) or rotary (rad), in hierarchy order.",
)
@click.option(
    "--model",
    "model_path",
    type=InputFile(),
    default=None,
    help="model.json: each axis it has gets its kind, force unit, friction and J filled in.",
)
@click.option("-o", "--output", type=OutputFile(), default=None, help="plant.json")
def plant_init(axes_text: str, model_path: str | None, output: str | None) -> None:
    """Write a plant.json template to fill in: every key with a comment, unknowns null.

    design --plant refuses the file, naming the key, until every null is filled in.
    """
    from smcid.identify import load_model
    from smcid.smc_design import parse_axes, plant_template

    axes = parse_axes(axes_text)
    model = None if model_path is None else load_model(model_path)
    emit_json(plant_template(axes, model), output)


@plant.command("scara", epilog=example("smcid plant scara -o plant.json"))
@click.option(
    "--model",
    "model_path",
    type=InputFile(),
    default=None,
    help="model.json whose units and J/B uncertainty the envelope uses [the robot's own values].",
)
@click.option(
    "--trajectory",
    default="paper-sim",
    show_default=True,
    help="paper-sim, paper-exp or a CSV file (time_s,q1..q4).",
)
@click.option("--payload-max", type=float, default=8.0, show_default=True, help="Payload, kg.")
@click.option("-o", "--output", type=OutputFile(), default=None, help="plant.json")
def plant_scara(
    model_path: str | None, trajectory: str, payload_max: float, output: str | None
) -> None:
    """The built-in SCARA as a plant.json, from its disturbance envelope along the trajectory.

    Designing with --plant on this file gives the gains of the built-in path (same model,
    same slopes).
    """
    from smcid.identify import load_model
    from smcid.smc_design import (
        ScaraModel,
        load_scara_params,
        load_trajectory,
        scara_plant_description,
        true_model,
    )

    params = load_scara_params()
    if model_path is None:
        start = load_trajectory(trajectory, params).start
        model = true_model(ScaraModel(params), start)
    else:
        model = load_model(model_path)
    description = scara_plant_description(
        model, trajectory=trajectory, payload_max_kg=payload_max, params=params
    )
    emit_json(description.to_dict(), output)


@main.command(epilog=example("smcid demo -o demo_out --seed 0"))
@click.option(
    "-o",
    "--output",
    "out_dir",
    default="demo_out",
    show_default=True,
    type=OutputFolder(),
    help="Folder for the logs, model, Bode plots, gains, validation and report.",
)
@click.option(
    "--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the noise."
)
def demo(out_dir: str, seed: int) -> None:
    """Run the whole chain on the built-in SCARA robot.

    Experiment, identify, Bode, design, validate and report, into one folder.

    A summary table goes to stdout (summary.json holds the same figures), progress to stderr.
    Re-running into the same folder replaces its files.
    """
    from smcid.smc_design import run_demo

    result = run_demo(out_dir, seed=seed, progress=lambda message: click.echo(message, err=True))
    write_text_atomic("-", result.table() + "\n")


# ---- fleet: many logs into a database, and drift ----


@main.group(
    epilog=example("smcid fleet identify manifest.csv --config fleet.json --db fleet.sqlite")
)
def fleet() -> None:
    """Identify a fleet's logs into SQLite and flag axes that drift."""


@fleet.command(
    "identify",
    epilog=example("smcid fleet identify manifest.csv --config fleet.json --db fleet.sqlite"),
)
@click.argument("manifest_path", metavar="MANIFEST.csv", type=InputFile())
@click.option("--config", "config_path", required=True, type=InputFile(), help="fleet.json")
@click.option(
    "--db", "db_path", required=True, type=click.Path(dir_okay=False), help="fleet.sqlite"
)
@click.option("--workers", type=click.IntRange(1), default=None, help="Local worker processes.")
@click.option("--scheduler", default=None, help="Address of a running Dask scheduler.")
@click.option("--serial", is_flag=True, help="Run in this process, without Dask.")
@click.option(
    "--batch-size",
    type=click.IntRange(1),
    default=64,
    show_default=True,
    help="Logs per database transaction.",
)
@click.option(
    "--retry-failed", is_flag=True, help="Try again the failed logs that MANIFEST.csv lists."
)
def fleet_identify(
    manifest_path: str,
    config_path: str,
    db_path: str,
    workers: int | None,
    scheduler: str | None,
    serial: bool,
    batch_size: int,
    retry_failed: bool,
) -> None:
    """Identify every log of MANIFEST.csv not yet in the database; a summary JSON on stdout.

    \b
    MANIFEST.csv: path,robot,recorded_at (ISO 8601)[,notes]; fleet.json (smcid.fleet/1):
    per robot model the columns, units, drive gains and method options.
    Runs on a new local Dask cluster (--workers N, default one per core), on a running one
    (--scheduler tcp://HOST:8786), or in this process (--serial). Re-runs skip logs whose
    content hash is stored; a killed run loses only its uncommitted batch. A log that fails
    is recorded in the failures table, an axis that smcid identify would exit 3 on is stored
    with its flags; exit 3 if any. --db is a file name (never a URI).
    """
    from smcid.identify.fleet import (
        FleetStore,
        dask_client,
        identify_fleet,
        plan,
        read_fleet_config,
        read_manifest,
    )

    if sum([serial, workers is not None, scheduler is not None]) > 1:
        raise click.UsageError("give at most one of --workers, --scheduler and --serial")
    tasks = plan(read_manifest(manifest_path), read_fleet_config(config_path))
    with contextlib.ExitStack() as stack:
        store = stack.enter_context(FleetStore(db_path))
        client = (
            None
            if serial
            else stack.enter_context(dask_client(workers=workers, scheduler=scheduler))
        )
        progress = stack.enter_context(StageProgress())
        try:
            summary = identify_fleet(
                tasks,
                store,
                client=client,
                batch_size=batch_size,
                progress=lambda done, total: progress("identify", done, total),
                retry_failed=retry_failed,
            )
        except KeyboardInterrupt:
            counts = store.counts()
            raise CliError(
                f"interrupted: {counts['logs']} log(s) and {counts['failures']} failure row(s) "
                f"are stored in {db_path}; run the same command again to go on"
            ) from None
        result = {**summary.to_dict(), "database": str(db_path), "tables": store.counts()}
    emit_json(result, None)
    for warning in summary.warnings:
        click.echo(f"Warning: {warning}", err=True)
    finish(summary.verdict())


@fleet.command(
    "drift",
    epilog=example("smcid fleet drift --db fleet.sqlite --report fleet.html -o drift.json"),
)
@click.option(
    "--db", "db_path", required=True, type=click.Path(dir_okay=False), help="fleet.sqlite"
)
@click.option("--report", "report_path", type=OutputFile(stdout=False), help="fleet.html")
@click.option("-o", "--output", type=OutputFile(), default=None, help="drift.json")
@click.option(
    "--baseline-logs",
    type=click.IntRange(5),
    default=20,
    show_default=True,
    help="Logs of each series that make its baseline.",
)
def fleet_drift(
    db_path: str, report_path: str | None, output: str | None, baseline_logs: int
) -> None:
    """Per robot, axis and parameter: baseline, change detector and alarms; JSON on stdout.

    \b
    The detector is a two-sided CUSUM of the estimates standardized by their standard error
    and the fleet's own day-to-day scatter; its limits hold the false-alarm probability of a
    series below 1e-4 over 40 monitored logs (20-log baseline). --report writes the HTML
    fleet report.
    """
    from smcid.identify.fleet import FleetStore, analyse_drift

    with FleetStore(db_path, readonly=True) as store:
        rows = store.series_rows()
    report = analyse_drift(rows, baseline_logs=baseline_logs)
    result = {**report.to_dict(), "database": str(db_path)}
    if report_path is not None:
        from smcid.identify.fleet import fleet_report_html

        write_text_atomic(report_path, fleet_report_html(report))
    if output not in (None, "-"):
        emit_json(result, output)
    emit_json(result, None)
    for alarm in report.alarms:
        click.echo(
            f"alarm: {alarm.robot} {alarm.axis} {alarm.parameter} {alarm.direction} "
            f"from {alarm.onset[:10]} (flagged {alarm.alarm_at[:10]})",
            err=True,
        )
    if report.flagged:
        click.echo(
            f"Warning: {report.flagged} estimate(s) stored with quality flags left out of the "
            f"baselines, the scatter and the detector (see the flags column of estimates)",
            err=True,
        )
    if report.unreadable:
        click.echo(
            f"Warning: {report.unreadable} estimate(s) left out: a stored value is not a finite "
            f"number (or a standard error is negative)",
            err=True,
        )
    finish(report.verdict())


if __name__ == "__main__":
    main()
