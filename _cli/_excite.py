"""``smcid excite``: a test signal and its signal.json (the files are sigcomp's)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from smcid._cli._options import command
from smcid._clikit import (
    OutputFile,
    emit_json,
    example,
)
from smcid._common.atomic import atomic_paths


@command(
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
        files = _reciprocating_files(kind, params)
    else:
        files = _tsp_files(kind, params)
    with atomic_paths(csv_path, json_path) as (csv_tmp, json_tmp):
        csv_tmp.write_text(files.csv_text, encoding="utf-8")
        json_tmp.write_text(files.json_text, encoding="utf-8")
    emit_json({"signal_csv": str(csv_path), "signal_json": str(json_path), **files.to_dict()}, None)


_RECIPROCATING_OPTIONS = (
    ("stroke", "--stroke"),
    ("speed", "--speed"),
    ("ramp_s", "--ramp"),
    ("settle_s", "--settle"),
    ("position_unit", "--position-unit"),
    ("encoder_step", "--encoder-step"),
    ("start", "--start"),
)


def _given(params: dict[str, Any], *names: str) -> dict[str, Any]:
    """The options among ``names`` the user gave: sigcomp's own defaults fill in the others."""
    return {name: params[name] for name in names if params[name] is not None}


def _tsp_files(kind: str, params: dict[str, Any]) -> Any:
    """signal.csv, signal.json and the summary of a plain test signal."""
    from smcid.sigcomp import excitation_files, log_sweep, oatsp

    for name, flag in _RECIPROCATING_OPTIONS:
        if params[name] is not None:
            raise click.UsageError(f"{flag} applies to --protocol reciprocating only")
    band = (params["f_start_hz"], params["f_stop_hz"]) if kind == "log" else None
    resolution = _resolution(params, band)
    common = _given(params, "n_samples", "fs_hz", "amplitude", "bias", "periods", "warmup")
    common["seed"] = params["seed"]
    if resolution is not None:
        common["n_samples"] = resolution.n_samples
    if kind == "oatsp":
        for name, flag in (("f_start_hz", "--f-start"), ("f_stop_hz", "--f-stop")):
            if params[name] is not None:
                raise click.UsageError(f"{flag} applies to --kind log only")
        signal = oatsp(stretch=params["stretch"], **common)
    else:
        if params["stretch"] is not None:
            raise click.UsageError("--stretch applies to --kind oatsp only")
        for name, flag in (("f_start_hz", "--f-start"), ("f_stop_hz", "--f-stop")):
            if params[name] is None:
                raise click.UsageError(f"{flag} is required with --kind log")
        signal = log_sweep(f_start_hz=params["f_start_hz"], f_stop_hz=params["f_stop_hz"], **common)
    return excitation_files(signal, resolution)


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


def _reciprocating_files(kind: str, params: dict[str, Any]) -> Any:
    """signal.csv (time_s,u,q_ref), signal.json and the summary of the reciprocating protocol."""
    from smcid.sigcomp import excitation_files, reciprocating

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
    options = _given(params, "n_samples", "periods", "ramp_s", "settle_s", "position_unit", "start")
    if resolution is not None:
        options["n_samples"] = resolution.n_samples
    protocol = reciprocating(
        params["stroke"],
        params["speed"],
        stretch=params["stretch"],
        fs_hz=params["fs_hz"],
        amplitude=params["amplitude"],
        encoder_step=params["encoder_step"],
        seed=params["seed"],
        **options,
    )
    return excitation_files(protocol, resolution)
