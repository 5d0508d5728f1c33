"""``smcid fleet``: many logs into a database, and drift."""

from __future__ import annotations

import contextlib

import click

from smcid._cli._options import group
from smcid._clikit import (
    CliError,
    InputFile,
    OutputFile,
    StageProgress,
    emit_json,
    example,
    finish,
)
from smcid._common.atomic import write_text_atomic


@group(epilog=example("smcid fleet identify manifest.csv --config fleet.json --db fleet.sqlite"))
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
        load_fleet_config,
        plan,
        read_manifest,
    )

    if sum([serial, workers is not None, scheduler is not None]) > 1:
        raise click.UsageError("give at most one of --workers, --scheduler and --serial")
    tasks = plan(read_manifest(manifest_path), load_fleet_config(config_path))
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
