"""The report of a design on a described plant (``smcid design --plant/--disturbance-log
--report``): one self-contained HTML file and its Markdown twin, as the robot's report.

Sections: the summary (the validation's existence checks), the identification evidence (when
the model is given), the plant description, the measured disturbance (when the plant came from
a log: :func:`disturbance_section`, the histogram of F with its range and the bounds), the
switching gains (:func:`~smcid.smc_design.reporting._design_tables.design_section`), the validation
(runs per disturbance, the Monte Carlo, the existence grid, the figures) and the sign
convention. Units follow each plant axis (rad or m).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from smcid._common.figures import figure_bytes
from smcid.smc_design.reporting._design_tables import design_section, sign_convention_blocks
from smcid.smc_design.reporting._document import (
    BulletList,
    Document,
    Heading,
    Image,
    Paragraph,
    Table,
)
from smcid.smc_design.reporting._findings import Check, evidence_checks, margin_check
from smcid.smc_design.reporting._formatting import fmt, percent, pretty_unit
from smcid.smc_design.reporting._identification import identification_section
from smcid.smc_design.reporting._plant_plots import (
    plant_validation_figures,
    plot_disturbance_histogram,
)
from smcid.smc_design.reporting._report import ReportFiles, write_document
from smcid.smc_design.reporting._style import REPORT_DPI

TITLE = "smcid gain-design report: described plant"
Progress = Callable[[str, int, int], None]


def _image(name: str, caption: str, handle: Any) -> Image:
    return Image(name, caption, figure_bytes(handle.figure, dpi=REPORT_DPI))


def disturbance_section(estimates: Sequence[Any]) -> list[Any]:
    """The measured disturbance: per axis its range, the J/B widening, the margin, the
    bounds and the histogram of F (``estimates``: DisturbanceEstimate per axis)."""
    if not estimates:
        return []
    rows = tuple(
        (
            e.name,
            e.force_unit or "–",
            fmt(e.F_min_nominal),
            fmt(e.F_max_nominal),
            f"{fmt(e.widening[0])} / {fmt(e.widening[1])}",
            percent(e.margin),
            fmt(e.F_min),
            fmt(e.F_max),
            fmt(e.qd_max),
            fmt(e.qdd_max),
            str(e.F.size),
        )
        for e in estimates
    )
    blocks: list[Any] = [
        Heading("Measured disturbance"),
        Paragraph(
            "F = k u − J q̈ − B q̇ on the log with the identified model, q̇ and q̈ from the "
            "inverse model's filtered columns; widened by the J/B box and a margin of the "
            "range on both sides. A force shorter than the filters' resolution (a breakaway "
            "spike) is not seen in F; the margin is there for it."
        ),
        Table(
            (
                "axis",
                "unit",
                "F min, measured",
                "F max, measured",
                "J/B widening −/+",
                "margin (%)",
                "F_min",
                "F_max",
                "|q̇| max",
                "|q̈| max",
                "rows",
            ),
            rows,
        ),
    ]
    for e in estimates:
        handle = plot_disturbance_histogram(e)
        caption = f"{e.name}: histogram of F on the log, its range and the bounds"
        blocks.append(_image(f"disturbance_{e.name}", caption, handle))
    return blocks


def write_plant_report(
    design: Any,
    validation: Any,
    html_path: str | os.PathLike[str],
    *,
    model: Any = None,
    disturbance: Sequence[Any] = (),
    compare: Any = None,
    progress: Progress | None = None,
) -> ReportFiles:
    """Write the HTML report and its Markdown twin.

    Parameters
    ----------
    design : GainDesign
        The designed gains.
    validation : PlantValidationReport
        From :func:`smcid.smc_design.evaluation._axis_validation.validate_plant` (its plant is the
        designed axes').
    html_path : path
        Where to write the HTML; the Markdown goes beside it with suffix ``.md``.
    model : IdentifiedModel, optional
        The identified model (its evidence section).
    disturbance : sequence of DisturbanceEstimate
        The measured disturbance per axis, when the plant came from a log.
    compare : CompareResult, optional
        ``smcid compare``'s residual test (:func:`smcid.identify.load_compare`), shown in the
        identification section.
    progress : callable, optional
        ``progress("figures", done, total)`` once the figures are drawn.

    Returns
    -------
    ReportFiles
        Paths of the HTML, its Markdown twin and the PNGs.
    """
    html_path = Path(html_path)
    document = plant_report_document(
        design, validation, model=model, disturbance=disturbance, compare=compare
    )
    if progress is not None:
        progress("figures", 1, 1)
    return write_document(document, html_path)


def plant_report_document(
    design: Any,
    validation: Any,
    *,
    model: Any = None,
    disturbance: Sequence[Any] = (),
    compare: Any = None,
) -> Document:
    """The report's blocks (parameters as :func:`write_plant_report`)."""
    plant = validation.plant
    checks = plant_sign_off_checks(design, validation, model=model, compare=compare)
    convention = design.to_dict()["convention"]
    blocks: list[Any] = [
        Heading(TITLE, 1),
        Paragraph(
            f"Axes {', '.join(design.names)} (hierarchy in this order); required margin of "
            f"every inequality {percent(design.margin)} %; sign convention {convention}."
        ),
        *_summary(checks, design),
    ]
    if model is not None:
        blocks += identification_section(model, compare=compare)
    blocks += _plant_section(plant, design)
    blocks += disturbance_section(disturbance)
    blocks += design_section(design, linear=[a.linear for a in plant.axes])
    blocks += _validation_section(validation, design)
    blocks += sign_convention_blocks(convention)
    return Document(TITLE, tuple(blocks))


def plant_sign_off_checks(
    design: Any, validation: Any, *, model: Any = None, compare: Any = None
) -> tuple[Check, ...]:
    """Every sign-off check of a design on a described plant: Eq. 15's margins, the validation's
    existence and chattering checks, the identification's quality and compare's residual test
    (a failed identification or compare fails the sign-off, with its cause)."""
    advice = {
        "existence": "the switching does not shrink |s| everywhere: lower the slope c or raise "
        "--margin, then validate again",
        "steady load": "the recommended law chatters at rest with this measurement: a steeper "
        "slope with --s-gain auto (a slow line leaves the axis creeping to rest count by count "
        "after a move) or a finer encoder; then design and validate again",
        "flexible": "the load swings on the spring at rest: design on the two-mass model "
        "(smcid identify --model two-mass, then smcid design) so that the loop stays below half "
        "of the anti-resonance; then validate again",
    }
    checks = [margin_check(design)]
    for c in validation.checks():
        kind = next((k for k in ("steady load", "flexible") if c.description.startswith(k)),
                    "existence")  # fmt: skip
        checks.append(Check(c.description, fmt(c.measured), fmt(c.target), c.passed, advice[kind]))
    return (*checks, *evidence_checks(model, compare))


def _summary(checks: Sequence[Check], design: Any) -> list[Any]:
    """The verdict (with the cause of every failed check), the checks and what to do next."""
    failed = [c for c in checks if not c.passed]
    if failed:
        verdict = (
            f"FAIL: {len(failed)} of {len(checks)} sign-off checks fail: "
            + "; ".join(f"{c.name} ({c.measured})" for c in failed)
            + "."
        )
        steps = [*dict.fromkeys(c.advice for c in failed if c.advice)]
        steps.append("Then run smcid design and smcid validate --plant again.")
    else:
        verdict = f"PASS: the gains meet all {len(checks)} sign-off checks."
        steps = [
            "Check the model on a log it was not fitted to: smcid compare model.json LOG.csv.",
            "Export the law: smcid export-c gains.json -o DIR (it states the measurement and "
            "drive it was designed for); first run at reduced speed, logging u and q.",
        ]
    blocks: list[Any] = [
        Heading("Summary"),
        Paragraph(verdict, "verdict"),
        Table(
            ("sign-off check", "measured", "target", "result"),
            tuple((c.name, c.measured, c.target, "pass" if c.passed else "FAIL") for c in checks),
        ),
        Paragraph("What to do next:"),
        BulletList(tuple(steps)),
    ]
    if design.warnings:
        blocks += [Paragraph("Design warnings:"), BulletList(tuple(dict.fromkeys(design.warnings)))]
    return blocks


def _plant_section(plant: Any, design: Any) -> list[Any]:
    """The plant table; each cell carries its unit, the axes' units differing (rad or m, the
    drive's input unit)."""

    def with_unit(text: str, unit: str | None) -> str:
        return text if text == "–" or not unit else f"{text} {pretty_unit(unit)}"

    def pair(value: Any, unit: str | None = None) -> str:
        text = "–" if value is None else f"[{fmt(value[0])}, {fmt(value[1])}]"
        return with_unit(text, unit)

    inputs = {axis.name: axis.input_unit for axis in design.axes}
    rows = []
    for a in plant.axes:
        length = "m" if a.linear else "rad"
        rows.append(
            (
                a.name,
                "linear (m)" if a.linear else "rotary (rad)",
                pair((a.F_min, a.F_max), a.force_unit),
                pair(a.F_rest, a.force_unit),
                with_unit(fmt(a.qd_max), f"{length}/s"),
                with_unit(fmt(a.qdd_max), f"{length}/s^2"),
                with_unit(fmt(a.u_max), inputs.get(a.name)),
                pair(a.range, length),
                pair(a.J_range),
                instruments_text(a.measurement, a.actuator, length, inputs.get(a.name)),
            )
        )
    return [
        Heading("Plant"),
        Paragraph("The limits each axis was designed and validated for (plant.json)."),
        Table(
            (
                "axis",
                "kind",
                "F range",
                "F at rest",
                "|q̇_d| max",
                "|q̈_d| max",
                "u_max",
                "range",
                "J over the load range",
                "measurement, drive",
            ),
            tuple(rows),
        ),
    ]


def _resonance_blocks(validation: Any) -> list[Any]:
    """The flexible axes' two-mass plants and the loop's margin to their resonance."""
    rows = tuple(
        (
            axis.name,
            fmt(t.f_ar_hz, 4),
            fmt(t.f_r_hz, 4),
            fmt(t.zeta_ar, 3),
            fmt(t.f_ar_min_hz, 4),
            fmt(t.loop_bandwidth_hz, 4),
            f"{percent(t.margin)} %",
            t.source,
        )
        for axis, t in zip(validation.plant.axes, validation.flexible, strict=True)
        if t is not None
    )
    return [
        Heading("Flexible axes: the two-mass plant", 3),
        Paragraph(
            "A flexible axis ran on the two-mass plant its model identified (motor and load on "
            "a spring, the extra inertia of the load range on the load side; the law reads the "
            "motor encoder): the errors above are the motor's, the load's beside them. The "
            "loop's bandwidth must stay below half of the anti-resonance at the heaviest load, "
            "f_ar_min (margin = 1 − bandwidth/(f_ar_min/2), ≥ 0: clear of it)."
        ),
        Table(
            (
                "axis",
                "f_ar (Hz)",
                "f_r (Hz)",
                "ζ_ar",
                "f_ar_min (Hz)",
                "loop bandwidth (Hz)",
                "margin",
                "from",
            ),
            rows,
        ),
    ]


def instruments_text(measurement: Any, actuator: Any, length: str, input_unit: Any) -> str:
    """The sensor and drive of an axis in words, e.g. "encoder 1e-05 m, velocity by
    differencing; drive exact" (units of the axis and its input)."""
    parts = [
        f"encoder {fmt(measurement.encoder_step)} {length}"
        if measurement.encoder_step
        else "ideal position",
        "velocity by differencing"
        + (
            f" through {fmt(measurement.velocity_filter_hz)} Hz"
            if measurement.velocity_filter_hz
            else ""
        ),
    ]
    if measurement.delay_samples:
        parts.append(f"read {measurement.delay_samples} sample(s) late")
    drive = []
    if actuator.resolution:
        drive.append(f"step {fmt(actuator.resolution)} {pretty_unit(input_unit or 'V')}")
    if actuator.bandwidth_hz:
        drive.append(f"current loop {fmt(actuator.bandwidth_hz)} Hz")
    if actuator.delay_samples:
        drive.append(f"{actuator.delay_samples} sample(s) late")
    return ", ".join(parts) + "; drive " + (", ".join(drive) if drive else "exact")


def _milli(values: Sequence[float | None]) -> str:
    """Per-axis lengths in thousandths (mm, mrad), "–" for an axis without the figure."""
    return " / ".join("–" if v is None else fmt(1e3 * v, 3) for v in values)


def _validation_section(validation: Any, design: Any) -> list[Any]:
    names = design.names
    flexible = any(t is not None for t in validation.flexible)
    rows = tuple(
        (
            r.controller,
            r.disturbance,
            "–" if r.load_share is None else f"{percent(r.load_share)} %",
            _milli(r.metrics.max_error),
            _milli(r.metrics.rms_error),
            *((_milli(r.load.max_error), _milli(r.load.rms_error)) if flexible else ()),
            " / ".join(fmt(v, 3) for v in r.metrics.tv_rate),
            " / ".join(fmt(v, 3) for v in r.metrics.sign_changes_per_s),
            " / ".join(fmt(v, 2) for v in r.metrics.existence_violation_fraction),
        )
        for r in validation.runs
    )
    units = " / ".join("mm" if a.linear else "mrad" for a in validation.plant.axes)
    tv_units = " / ".join(f"{pretty_unit(a.input_unit)}/s" for a in design.axes)
    blocks: list[Any] = [
        Heading("Validation in simulation"),
        Paragraph(
            f"Each axis as J q'' + B q' + f(q') + F(t) = k u with the identified B, J at 0, 50 "
            "and 100 % of the load range, and the identified friction curve f (stick-slip "
            f"exact), on {validation.trajectory.description}; read through each axis' "
            "measurement and driven through its actuator (the plant table above); F the rest "
            "of [F_min, F_max]: the worst case (the end that pushes against s), a random walk, "
            "and a steady load (at the load's share of the range). PD and computed torque are "
            "tuned from the model. Chattering over the "
            f"{validation.hold_s:g} s at rest after the moves. Per-axis values in the order "
            f"{', '.join(names)}."
        ),
        Table(
            (
                "controller",
                "disturbance",
                "load",
                f"max |e| ({units})",
                f"rms e ({units})",
                *((f"load max |e| ({units})", f"load rms e ({units})") if flexible else ()),
                f"input TV at rest ({tv_units})",
                "sign changes /s",
                "existence violations",
            ),
            rows,
        ),
    ]
    if flexible:
        blocks += _resonance_blocks(validation)
    mc = validation.monte_carlo
    if mc is not None:
        blocks += [
            Heading("Monte Carlo", 3),
            Paragraph(
                f"{mc['n_draws']} plants (seed {mc['seed']}): J over the load range plus the "
                "identification's error, B with its error (truncated at ±3 σ); each draw under "
                "the worst case and under its own random walk. Largest value over the draws."
            ),
            Table(
                (
                    "controller",
                    "disturbance",
                    f"max |e| ({units})",
                    f"input TV at rest ({tv_units})",
                    "existence violations",
                ),
                tuple(
                    (
                        s.controller,
                        s.disturbance,
                        " / ".join(fmt(1e3 * v, 3) for v in s.distributions["max_error"].max),
                        " / ".join(fmt(v, 3) for v in s.distributions["tv_rate"].max),
                        " / ".join(
                            fmt(v, 2) for v in s.distributions["existence_violation_fraction"].max
                        ),
                    )
                    for s in mc["summaries"]
                ),
            ),
        ]
    blocks += [
        Heading("The existence condition over a state grid", 3),
        Paragraph(
            "One held sample mapped exactly from every state of a box around the switching "
            "line (3× the largest |e| and |s| of the sliding-mode runs), at every corner of "
            "the J/B box, both ends of the F range and every corner of the rates: the states "
            "outside the sampled band where |s| does not decrease."
        ),
        Table(
            ("axis", "law", "e half-width", "s half-width", "band", "states", "violations"),
            tuple(
                (
                    c.axis,
                    c.variant,
                    fmt(c.e_max, 3),
                    fmt(c.s_max, 3),
                    fmt(c.band, 3),
                    str(c.n_states),
                    str(c.n_violations),
                )
                for c in validation.grid
            ),
        ),
    ]
    for stem, handle in plant_validation_figures(validation, design).items():
        blocks.append(_image(stem, stem.replace("_", " "), handle))
    return blocks
