"""``smcid identify``, ``bode``, ``compare`` and ``merge``: models from logs, and their checks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from smcid._cli._options import (
    _bode_targets,
    _controllers,
    _excitation,
    _friction_option,
    _gains_per_axis,
    _log_column_options,
    _read_axis_logs,
    _save_figures,
    _tolerance_option,
    _unit_notes,
    command,
)
from smcid._clikit import (
    FiniteFloat,
    InputFile,
    OutputFile,
    emit_json,
    example,
    finish,
)


@command(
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
    from smcid.identify import pool_models, pooled_verdict, save_model

    if not opts["pool"]:
        raise click.UsageError(
            f"{len(log_paths)} logs given: pass --pool to pool repeated runs of one test, or "
            "identify each log on its own (smcid merge joins axes of separate logs)"
        )
    if len(log_paths) < 2:
        raise click.UsageError("--pool needs at least two logs (repeated runs of one test)")
    if opts["bode_path"]:
        raise click.UsageError("--bode applies to one log; plot each run with smcid bode")
    runs = []
    for path in log_paths:  # a run that fails its own check is named in the pooled verdict
        logs = _read_axis_logs(path, opts)
        excitation, _ = _excitation(opts["excitation"], path, opts["method"])
        gains = _gains_per_axis(opts["gains"], len(logs))
        friction = _friction_option(opts["friction"], opts["no_friction"])
        controllers = _controllers(opts["controllers"], len(logs))
        runs.append((path, _identified(logs, opts, excitation, gains, friction, controllers)))
    pooled = pool_models(runs)
    verdict = pooled_verdict(runs, pooled, min_fit_percent=opts["min_fit"])
    if opts["output"] not in (None, "-"):
        save_model(pooled, opts["output"])
    save_model(pooled, "-")
    for note in _unit_notes(opts):
        click.echo(note, err=True)
    for axis in pooled.axes:
        for warning in axis.warnings:
            click.echo(f"Warning: {axis.name}: {warning}", err=True)
        click.echo(f"{axis.name}: {axis.method_reason}", err=True)
    finish(verdict)


def _identified(
    logs: tuple[Any, ...],
    opts: dict[str, Any],
    excitation: Any,
    gains: Any,
    friction: str,
    controllers: Any,
) -> Any:
    """identify_logs with the command's method options (the per-axis ones parsed)."""
    from smcid.identify import identify_logs

    return identify_logs(
        logs,
        method=opts["method"],
        gains=gains,
        friction=friction,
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


def _identify_one(log_path: str, opts: dict[str, Any]) -> None:
    from smcid.identify import quality_verdict, save_model

    logs = _read_axis_logs(log_path, opts)
    gains = _gains_per_axis(opts["gains"], len(logs))
    controllers = _controllers(opts["controllers"], len(logs))
    notes = _unit_notes(opts)
    targets = (
        _bode_targets(opts["bode_path"], tuple(a.name for a in logs)) if opts["bode_path"] else []
    )
    excitation, found = _excitation(opts["excitation"], log_path, opts["method"])
    notes += found
    friction = _friction_option(opts["friction"], opts["no_friction"])
    model = _identified(logs, opts, excitation, gains, friction, controllers)
    plots: tuple[Any, ...] = ()
    if targets:
        from smcid.identify import bode_plots  # matplotlib: imported only when plotting

        plots = bode_plots(logs, model, excitation=excitation)
    verdict = quality_verdict(model, min_fit_percent=opts["min_fit"])
    if opts["output"] not in (None, "-"):
        save_model(model, opts["output"])
    _save_figures(plots, targets)
    save_model(model, "-")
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


@command(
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


@command(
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
    from smcid.identify import compare_models, load_model, plot_compare, save_compare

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
    if opts["output"] not in (None, "-"):
        save_compare(result, opts["output"])
    _save_figures(tuple(plots), targets)
    save_compare(result, "-")
    for ranking in result.rankings if len(models) > 1 else ():
        click.echo(f"{ranking.axis}: {ranking.describe()}", err=True)
    finish(result.verdict(min_fit_percent=opts["min_fit"]))


@command(epilog=example("smcid merge axis1.json axis2.json axis3.json -o model.json"))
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
    from smcid.identify import load_model, merge_models, pool_models, save_model

    models = [(path, load_model(path)) for path in model_paths]
    merged = pool_models(models) if pool else merge_models(models)
    save_model(merged, output or "-")
    if output not in (None, "-"):
        click.echo(f"wrote {output}: axes {', '.join(merged.names)}", err=True)
