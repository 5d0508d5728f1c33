"""``smcid plant`` (plant.json) and ``smcid demo`` (the whole chain on the built-in SCARA)."""

from __future__ import annotations

import click

from smcid._cli._options import (
    command,
    group,
)
from smcid._clikit import (
    InputFile,
    OutputFile,
    OutputFolder,
    emit_json,
    example,
)
from smcid._common.atomic import write_text_atomic


@group(epilog=example("smcid plant scara -o plant.json"))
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
        save_plant,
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
    save_plant(description, output or "-")


@command(epilog=example("smcid demo -o demo_out --seed 0"))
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
