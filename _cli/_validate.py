"""``smcid export-c``, ``validate`` and ``sweep``: what a gains.json does on a plant; its C code."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from smcid._cli._options import (
    _law_notice,
    command,
)
from smcid._clikit import (
    InputFile,
    OutputFolder,
    StageProgress,
    emit_json,
    example,
    finish,
)
from smcid._common.atomic import atomic_paths


@command(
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
    from smcid.smc_design import export_c, load_gains, trajectory_exceedances

    gains = load_gains(gains_path)
    exceeded = trajectory_exceedances(gains, trajectories)
    export = export_c(gains_path, variant=variant, real=real)
    if variant == "smc":
        _law_notice(gains)
    for found in exceeded:
        click.echo(f"Warning: {found.message}", err=True)
    names = list(export.files)
    with atomic_paths(*(Path(out_dir) / name for name in names)) as temps:
        for name, tmp in zip(names, temps, strict=True):
            tmp.write_text(export.files[name], encoding="utf-8", newline="\n")
    emit_json({"directory": str(out_dir), **export.to_dict()}, None)


@command(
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
    finish(report.verdict(model))


@command(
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
        DEFAULT_PAYLOADS_KG,
        load_gains,
        load_scara_params,
        write_sweep_dir,
    )
    from smcid.smc_design import sweep as run_sweep

    try:
        numbers = [float(v) for v in values.split(",")]
    except ValueError:
        raise click.UsageError(f"--values {values!r} must be a comma list of numbers") from None
    gains = load_gains(gains_path, replay=True)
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
    files = write_sweep_dir(result, output)
    emit_json({**result.to_dict(), "output_dir": str(output), "files": files}, None)
