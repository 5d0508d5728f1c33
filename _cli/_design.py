"""``smcid design``: switching gains for an identified model, on the SCARA or a described plant."""

from __future__ import annotations

from typing import Any

import click

from smcid._cli._options import (
    _log_column_options,
    _read_axis_logs,
    command,
)
from smcid._clikit import (
    FiniteFloat,
    InputFile,
    OutputFile,
    SGain,
    StageProgress,
    example,
)


@command(epilog=example("smcid design model.json -o gains.json --report report.html"))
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
    "[SCARA: 15,15,12,20; --plant: half of B/J, from the encoder where quantized].",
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
    default=None,
    help="Term -K*s in the law: 0 (c < B/J), auto (the smallest K the slope needs) or K "
    "[0; --plant: auto on an encoder axis with the default slope].",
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
    compare = None
    if opts["compare_path"] is not None:
        from smcid.identify import load_compare

        compare = load_compare(opts["compare_path"], model=model)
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
    from smcid.smc_design import design_for_scara, save_gains

    result = design_for_scara(
        model,
        trajectory=opts["trajectories"] or ("paper-sim",),
        slopes=opts["slopes"] or None,
        payload_max_kg=opts["payload_max"],
        margin=opts["margin"],
        axes=chosen,
        s_gain=opts["s_gain"],
        rate_headroom=opts["rate_headroom"],
        encoder_counts=opts["encoder_counts"],
    )
    for warning in result.design.warnings:
        click.echo(f"Warning: {warning}", err=True)
    if opts["report_path"] is not None:
        from smcid.smc_design import validation_payloads, write_design_report

        with StageProgress() as progress:
            files = write_design_report(
                result.design,
                result.envelope,
                opts["report_path"],
                model=model,
                trajectory=(opts["trajectories"] or ("paper-sim",))[0],
                payloads_kg=validation_payloads(opts["payload_max"]),
                compare=compare,
                progress=progress,
            )
        click.echo(f"Report: {files.html_path} and {files.markdown_path.name}", err=True)
    save_gains(result.design, opts["output"] or "-")


def _design_plant(
    model: Any, axes: tuple[str, ...] | None, opts: dict[str, Any], compare: Any = None
) -> None:
    """``design --plant`` or ``--disturbance-log``: the model axes the plant describes."""
    from smcid.smc_design import design_for_plant, load_plant, save_gains, save_plant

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
        save_plant(plant, opts["plant_out"])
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
    save_gains(result.design, opts["output"] or "-")
