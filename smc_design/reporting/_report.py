"""The gain-design report: one self-contained HTML file and its Markdown twin.

The report reads in the order a controls engineer signs gains off:

1. **Summary** (one screen): the verdict (do the gains pass every sign-off check, and which
   fails), the key figures per controller and payload, and what to do next.
2. **Identification evidence** per axis (when the model is given): method and why, fit,
   estimates with 95 % intervals, the Bode comparison, the residual test of ``smcid compare``
   (or a marked place for it) and the warnings, each once (:mod:`.identification`).
3. **Switching gains** per axis: the gains by branch, every Eq. 15 inequality with its bound,
   chosen value and margin, the dead zones and the hierarchy; every number with its unit.
4. **Disturbance envelope** the gains were designed for.
5. **Validation in simulation**: the sentences the results need (computed from them, see
   :mod:`.findings`), the tables and the figures.
6. **Sign convention**, written for the reader.

The HTML embeds every figure as a base64 PNG data URI and loads nothing from elsewhere. The
Markdown twin (same stem, ``.md``) links the same PNGs, written as files beside it
(``<stem>_<figure>.png``). Every file is written atomically (temporary file + rename), and
only after every figure has been rendered, so an error leaves no partial report.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smcid._common.atomic import write_bytes_atomic
from smcid._common.figures import figure_bytes
from smcid.identify._compare_json import CompareResult
from smcid.smc_design.evaluation._validation import comparison_checks, validate
from smcid.smc_design.plant._params import AXIS_NAMES
from smcid.smc_design.reporting._design_tables import design_section, sign_convention_blocks
from smcid.smc_design.reporting._document import (
    BulletList,
    Document,
    Group,
    Heading,
    Image,
    Paragraph,
    Table,
    render_html,
    render_markdown,
)
from smcid.smc_design.reporting._findings import (
    FINAL_LAW,
    SLIDING_MODE_LAWS,
    Check,
    computed_torque_comparison,
    dead_zone_tradeoff,
    payload_effect,
    payloads,
    run_axis_names,
    sign_off_checks,
    trajectories,
)
from smcid.smc_design.reporting._formatting import error_unit, fmt, gain_units, percent
from smcid.smc_design.reporting._identification import AxisEvidence, identification_section
from smcid.smc_design.reporting._plots import (
    PlotHandle,
    input_units,
    plot_envelope_series,
    validation_figure_makers,
)
from smcid.smc_design.reporting._style import REPORT_DPI

TITLE = "smcid gain-design report"
#: ``progress(stage, done, total)``: stage ``"simulations"`` or ``"figures"``.
Progress = Callable[[str, int, int], None]

_FIGURE_CAPTIONS = {
    "tracking_errors": "joint tracking errors e = q − q_d, symmetric log scale (linear inside "
    "the grey band around zero)",
    "ee_error": "end-effector position error, log scale",
    "control_input": "control input u(t); a law that chatters is drawn as its min–max band "
    "beneath the others, and the right column zooms into the grey stretch",
    "chattering": "chattering at rest: plain switching vs dead zone vs continuous dead zone",
    "phase_plane": "s–e phase plane with the switching line, |s| = ε and the dead zone; lines "
    "outside a panel are named above it",
}


@dataclass(frozen=True)
class ReportFiles:
    """Paths the report wrote: the HTML, the Markdown twin and the PNGs beside it.

    Attributes
    ----------
    html_path, markdown_path : pathlib.Path
        The HTML report and its Markdown twin.
    image_paths : tuple of pathlib.Path
        The PNGs beside them.
    """

    html_path: Path
    markdown_path: Path
    image_paths: tuple[Path, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict of the paths (strings)."""
        return {
            "html": str(self.html_path),
            "markdown": str(self.markdown_path),
            "images": [str(p) for p in self.image_paths],
        }


class _Figures:
    """Renders figures to PNG one at a time and reports progress (stage ``"figures"``)."""

    def __init__(self, total: int, progress: Progress | None):
        self.total, self.done, self.progress = total, 0, progress

    def image(self, name: str, caption: str, handle: Any) -> Image:
        png = figure_bytes(handle.figure, dpi=REPORT_DPI)
        self.done += 1
        if self.progress is not None:
            self.progress("figures", self.done, self.total)
        return Image(name, caption, png)


def write_report(
    design: Any,
    envelope: Any,
    validation: Any,
    html_path: str | os.PathLike[str],
    *,
    model: Any = None,
    params: Any = None,
    evidence: Mapping[str, AxisEvidence] | None = None,
    compare: CompareResult | None = None,
    progress: Progress | None = None,
) -> ReportFiles:
    """Write the HTML report and its Markdown twin.

    Parameters
    ----------
    design : GainDesign
        The designed gains (``inequalities()`` gives the per-axis tables).
    envelope : DisturbanceEnvelope
        The disturbance envelope the design used (F(t) series per payload).
    validation : ValidationReport
        Runs, simulations and optional Monte-Carlo summary.
    html_path : path
        Where to write the HTML; the Markdown goes beside it with suffix ``.md``.
    model : IdentifiedModel, optional
        The identified model (J, B, Fc, offset with standard errors); without it the report
        has no identification evidence.
    params : ScaraParams, optional
        Robot geometry for the end-effector error (default: the project's parameter file).
    evidence : mapping of axis name -> AxisEvidence, optional
        Bode comparisons and true values per axis (e.g. from ``smcid demo``).
    compare : CompareResult, optional
        The residual test of ``smcid compare`` (:func:`smcid.identify.load_compare`); a
        marked placeholder per axis without it.
    progress : callable, optional
        ``progress("figures", done, total)`` after each figure is rendered.

    Returns
    -------
    ReportFiles
    """
    if params is None:
        from smcid.smc_design.plant._params import load_scara_params

        params = load_scara_params()
    html_path = Path(html_path)
    document = report_document(
        design,
        envelope,
        validation,
        model=model,
        params=params,
        evidence=evidence,
        compare=compare,
        progress=progress,
    )
    return write_document(document, html_path)


def write_document(document: Document, html_path: str | os.PathLike[str]) -> ReportFiles:
    """Write ``document`` as self-contained HTML at ``html_path``, its Markdown twin beside it
    (suffix ``.md``) and the PNGs the twin links (``<stem>_<figure>.png``)."""
    html_path = Path(html_path)
    images = document.images()
    image_paths = tuple(html_path.with_name(f"{html_path.stem}_{b.name}.png") for b in images)
    markdown_text = render_markdown(
        document, {b.name: p.name for b, p in zip(images, image_paths, strict=True)}
    )
    html_text = render_html(document)
    for image, path in zip(images, image_paths, strict=True):
        write_bytes_atomic(path, image.png)
    markdown_path = html_path.with_suffix(".md")
    write_bytes_atomic(markdown_path, markdown_text.encode("utf-8"))
    write_bytes_atomic(html_path, html_text.encode("utf-8"))
    return ReportFiles(html_path, markdown_path, image_paths)


def write_design_report(
    design: Any,
    envelope: Any,
    html_path: str | os.PathLike[str],
    *,
    model: Any = None,
    trajectory: str = "paper-sim",
    payloads_kg: Sequence[float] = (0.0, 8.0),
    params: Any = None,
    compare: CompareResult | None = None,
    progress: Progress | None = None,
) -> ReportFiles:
    """Validate a fresh design with every controller, then write its report (``design --report``).

    Runs :func:`smcid.smc_design.evaluation._validation.validate` with the five controllers at
    ``payloads_kg`` (kg) on ``trajectory`` (a built-in name or a trajectory file), without
    Monte Carlo, and passes everything to :func:`write_report`; ``progress`` also hears
    ``("simulations", done, total)`` after each run. Other parameters as there.

    Parameters
    ----------
    design : GainDesign
        The designed gains.
    envelope : DisturbanceEnvelope
        The disturbance envelope the design used.
    html_path : path
        Where to write the HTML; the Markdown twin and the PNGs go beside it.
    model : IdentifiedModel, optional
        The identified model behind the gains (the report's identification evidence).
    trajectory : str
        A built-in move or a trajectory file.
    payloads_kg : sequence of float
        Payloads validated, kg.
    params : ScaraParams, optional
        Robot geometry (default: the project's parameter file).
    compare : CompareResult, optional
        The residual test of ``smcid compare``.
    progress : callable, optional
        ``progress(stage, done, total)``, stage ``"simulations"`` or ``"figures"``.

    Returns
    -------
    ReportFiles
        Paths of the HTML, its Markdown twin and the PNGs.
    """
    validation = validate(
        design,
        payloads_kg=payloads_kg,
        trajectories=(trajectory,),
        params=params,
        model=model,
        run_progress=None if progress is None else lambda d, t: progress("simulations", d, t),
    )
    return write_report(
        design,
        envelope,
        validation,
        html_path,
        model=model,
        params=params,
        compare=compare,
        progress=progress,
    )


def report_document(
    design: Any,
    envelope: Any,
    validation: Any,
    *,
    params: Any,
    model: Any = None,
    evidence: Mapping[str, AxisEvidence] | None = None,
    compare: CompareResult | None = None,
    progress: Progress | None = None,
) -> Document:
    """The report's blocks (parameters as :func:`write_report`); renders every figure."""
    makers = validation_figure_makers(validation, design, params)
    bodes = [
        a
        for a in (model.axes if model else ())
        if getattr((evidence or {}).get(a.name), "bode", None)
    ]
    figures = _Figures(len(makers) + 1 + len(bodes), progress)
    checks = sign_off_checks(design, validation, params, model=model, compare=compare)
    convention = design.to_dict()["convention"]
    blocks: list[Any] = [
        Heading(TITLE, 1),
        Paragraph(
            f"Axes {', '.join(design.names)}; required margin of every inequality "
            f"{percent(design.margin)} %; sign convention {convention} (see the last section)."
        ),
        summary_group(checks, validation, design, compare_given=compare is not None),
    ]
    if model is not None:
        blocks += identification_section(
            model, evidence=evidence, compare=compare, render=figures.image
        )
    blocks += design_section(design)
    blocks += _envelope_section(envelope, figures)
    blocks += _validation_section(validation, design, params, envelope, makers, figures)
    blocks += sign_convention_blocks(convention)
    return Document(TITLE, tuple(blocks))


# --- summary ---------------------------------------------------------------------------------


def summary_group(
    checks: Sequence[Check], validation: Any, design: Any, *, compare_given: bool
) -> Group:
    """The one-screen summary: verdict, key figures, the checks and what to do next."""
    failed = [c for c in checks if not c.passed]
    if failed:
        verdict = (
            f"NOT READY: {len(failed)} of {len(checks)} sign-off checks fail: "
            + "; ".join(f"{c.name} ({c.measured})" for c in failed)
            + "."
        )
    else:
        verdict = f"PASS: the gains meet all {len(checks)} sign-off checks."
    blocks: list[Any] = [
        Heading("Summary"),
        Paragraph(verdict, "verdict"),
        _key_figures(validation, rate_unit(design)),
        Table(
            ("sign-off check", "measured", "target", "result"),
            tuple((c.name, c.measured, c.target, "pass" if c.passed else "FAIL") for c in checks),
        ),
        Paragraph("What to do next:"),
        BulletList(tuple(_next_steps(failed, validation, compare_given))),
    ]
    if design.warnings:
        blocks += [Paragraph("Design warnings:"), BulletList(tuple(dict.fromkeys(design.warnings)))]
    return Group("summary", tuple(blocks), "summary fail" if failed else "summary pass")


def rate_unit(design: Any) -> str:
    """The unit of the input's total variation summed over the robot's axes: the drives' one
    input unit per second (held axes are in V), or "input units/s" where they differ."""
    units = set(input_units(design, AXIS_NAMES))
    return f"{units.pop()}/s" if len(units) == 1 else "input units/s"


def _key_figures(validation: Any, tv_unit: str) -> Table:
    traj = trajectories(validation)
    headers: list[str] = ["controller"]
    columns = []
    for trajectory in traj:
        where = f"{trajectory}, " if len(traj) > 1 else ""
        for payload in payloads(validation, trajectory):
            headers.append(f"EE max error, {where}{payload:g} kg (mm)")
            columns.append((trajectory, payload, "ee"))
        for payload in payloads(validation, trajectory):
            headers.append(f"input TV at rest, {where}{payload:g} kg ({tv_unit})")
            columns.append((trajectory, payload, "tv"))
    by_key = {(r.trajectory, float(r.payload_kg), r.controller): r.metrics for r in validation.runs}
    rows = []
    for controller in dict.fromkeys(r.controller for r in validation.runs):
        row = [controller]
        for trajectory, payload, kind in columns:
            metrics = by_key.get((trajectory, payload, controller))
            if metrics is None:
                row.append("–")
            elif kind == "ee":
                row.append(fmt(metrics.ee_max_error_mm, 3))
            else:
                row.append(fmt(float(np.sum(metrics.tv_rate)), 3))
        rows.append(tuple(row))
    return Table(tuple(headers), tuple(rows))


def _next_steps(failed: Sequence[Check], validation: Any, compare_given: bool) -> list[str]:
    if failed:
        steps = [c.advice for c in failed if c.advice]
        steps.append("Then run smcid design and smcid validate again and re-read this summary.")
        return steps
    worst = max(
        (r for r in validation.runs if r.controller == FINAL_LAW),
        key=lambda r: r.metrics.ee_max_error_mm,
        default=None,
    )
    steps = []
    if not compare_given:
        steps.append(
            "Check the model on a log it was not fitted to: smcid compare model.json LOG.csv "
            "(residuals white, fit as identified)."
        )
    steps.append(f"Export the final law: smcid export-c gains.json -o DIR (variant {FINAL_LAW}).")
    if worst is not None:
        steps.append(
            "First run on the robot at reduced speed, logging u and q; expect at most about "
            f"{fmt(worst.metrics.ee_max_error_mm, 3)} mm of end-effector error "
            f"({worst.trajectory}, {worst.payload_kg:g} kg here) and stop if the input "
            "saturates or the error grows past it."
        )
    return steps


def _envelope_section(envelope: Any, figures: _Figures) -> list[Any]:
    rows = tuple(
        (
            a.name,
            gain_units(i)["F"],
            fmt(a.F_min_nominal),
            fmt(a.F_max_nominal),
            f"{fmt(a.uncertainty_widening[0])} / {fmt(a.uncertainty_widening[1])}",
            fmt(a.allowance),
            fmt(a.F_min),
            fmt(a.F_max),
        )
        for i, a in enumerate(envelope.axes)
    )
    series = {
        float(m): np.stack([a.F_series[j] for a in envelope.axes])
        for j, m in enumerate(envelope.payloads_kg)
    }
    handle = plot_envelope_series(
        np.asarray(envelope.t_s),
        series,
        [a.F_min for a in envelope.axes],
        [a.F_max for a in envelope.axes],
        units=[gain_units(i)["F"] for i in range(len(envelope.axes))],
    )
    handle.figure.suptitle(f"disturbance F(t) of Eq. 6 along {envelope.trajectory_name}")
    return [
        Heading("Disturbance envelope"),
        Paragraph(
            f"F = k u_true − J q̈_d − B q̇_d along {envelope.trajectory_name} for payloads "
            f"{', '.join(f'{m:g}' for m in envelope.payloads_kg)} kg, widened by the ±"
            f"{envelope.sigma:g} σ J/B box and a {percent(envelope.error_allowance)} % "
            "tracking-error allowance."
        ),
        Table(
            (
                "axis",
                "unit",
                "F min, nominal",
                "F max, nominal",
                "J/B widening −/+",
                "allowance",
                "F_min",
                "F_max",
            ),
            rows,
        ),
        figures.image("envelope", "F(t) per payload with the design bounds [F_min, F_max]", handle),
    ]


# --- validation ------------------------------------------------------------------------------


def _validation_section(
    validation: Any,
    design: Any,
    params: Any,
    envelope: Any,
    makers: Mapping[str, Callable[[], PlotHandle]],
    figures: _Figures,
) -> list[Any]:
    names = run_axis_names(design, len(validation.runs[0].metrics.max_error))
    blocks: list[Any] = [
        Heading("Validation in simulation"),
        Paragraph(
            "Every controller on the virtual SCARA robot; computed torque (ct) uses the nominal "
            "model and is not told about the payload. Tracking metrics over the whole run; "
            f"chattering over the {validation.hold_s:g} s at rest after the move: input total "
            "variation Σ|Δu|/T, sign changes of u minus its 10 Hz low-pass, share of u's power "
            "in 50–500 Hz."
        ),
        Heading("What the results say", 3),
        BulletList(
            tuple(
                payload_effect(validation, params, names)
                + computed_torque_comparison(validation, params, envelope, names)
                + dead_zone_tradeoff(validation, tv_unit=rate_unit(design))
            )
        ),
        _runs_table(validation, rate_unit(design)),
        _axis_errors_table(validation, names),
    ]
    blocks += _existence_blocks(validation, names)
    checks = comparison_checks(validation)
    if checks:
        blocks += [
            Heading("Comparison with the paper's figures", 3),
            Table(
                ("trajectory", "payload (kg)", "check", "measured", "target", "result"),
                tuple(
                    (
                        c.trajectory,
                        f"{c.payload_kg:g}",
                        c.description,
                        fmt(c.measured),
                        fmt(c.target),
                        "pass" if c.passed else "FAIL",
                    )
                    for c in checks
                ),
            ),
        ]
    if validation.monte_carlo is not None:
        blocks += _monte_carlo_section(validation.monte_carlo)
    blocks.append(Heading("Figures", 3))
    for name, make in makers.items():
        kind = next(k for k in _FIGURE_CAPTIONS if name.startswith(k))
        blocks.append(figures.image(name, f"{_FIGURE_CAPTIONS[kind]} ({name})", make()))
    return blocks


def _runs_table(validation: Any, tv_unit: str) -> Table:
    return Table(
        (
            "controller",
            "trajectory",
            "payload (kg)",
            "EE max error (mm)",
            "EE rms error (mm)",
            f"input TV at rest, sum of axes ({tv_unit})",
            "sign changes at rest, max axis (1/s)",
            "50–500 Hz share at rest, max axis (%)",
        ),
        tuple(
            (
                r.controller,
                r.trajectory,
                f"{r.payload_kg:g}",
                fmt(r.metrics.ee_max_error_mm),
                fmt(r.metrics.ee_rms_error_mm),
                fmt(float(np.sum(r.metrics.tv_rate))),
                fmt(max(r.metrics.sign_changes_per_s)),
                percent(max(r.metrics.hf_energy_ratio)),
            )
            for r in validation.runs
        ),
    )


def _axis_errors_table(validation: Any, names: Sequence[str]) -> Table:
    headers = ["controller", "payload (kg)"]
    for i, name in enumerate(names):
        headers.append(f"max |e|, {name} ({error_unit(i)[0]})")
    headers += [f"reaching time, {name} (s)" for name in names]
    rows = []
    for r in validation.runs:
        errors = [fmt(error_unit(i)[1] * v) for i, v in enumerate(r.metrics.max_error)]
        reach = [fmt(v) for v in r.metrics.reaching_time_s]
        rows.append((r.controller, f"{r.payload_kg:g}", *errors, *reach))
    return Table(tuple(headers), tuple(rows))


def _existence_blocks(validation: Any, names: Sequence[str]) -> list[Any]:
    """Existence violations for the sliding-mode laws only (they mean nothing for PD or ct)."""
    rows = [
        (
            r.controller,
            r.trajectory,
            f"{r.payload_kg:g}",
            *(percent(v) for v in r.metrics.existence_violation_fraction),
        )
        for r in validation.runs
        if r.controller in SLIDING_MODE_LAWS
    ]
    mc = validation.monte_carlo
    if mc is not None:
        for s in mc.summaries:
            if s.controller in SLIDING_MODE_LAWS:
                worst = s.existence_violation_fraction.max
                values = worst if isinstance(worst, tuple | list) else [worst] * len(names)
                rows.append(
                    (
                        s.controller,
                        s.trajectory,
                        f"Monte Carlo max, {s.n_draws} robots",
                        *(percent(v) for v in values),
                    )
                )
    if not rows:
        return []
    return [
        Heading("Existence condition in simulation (sliding-mode laws)", 3),
        Paragraph(
            "Share of the samples outside the sampled-data band at which |s[k+1]| ≥ |s[k]|: "
            "the discrete existence condition failed there. PD and computed torque do not "
            "switch on s, so the figure does not apply to them."
        ),
        Table(
            (
                "controller",
                "trajectory",
                "payload (kg)",
                *(f"violations, {name} (% of samples)" for name in names),
            ),
            tuple(rows),
        ),
    ]


def _monte_carlo_section(mc: Any) -> list[Any]:
    rows = tuple(
        (
            s.controller,
            s.trajectory,
            str(s.n_draws),
            fmt(s.ee_max_error_mm.median),
            fmt(s.ee_max_error_mm.p95),
            fmt(s.ee_max_error_mm.max),
        )
        for s in mc.summaries
    )
    return [
        Heading("Monte Carlo", 3),
        Paragraph(
            f"{mc.n_draws} robots (seed {mc.seed}), payload uniform in "
            f"[{mc.payload_range_kg[0]:g}, {mc.payload_range_kg[1]:g}] kg, J and B scaled by "
            "the identified relative uncertainty (truncated at ±3 σ)."
        ),
        Table(
            (
                "controller",
                "trajectory",
                "draws",
                "EE max error, median (mm)",
                "EE max error, 95th percentile (mm)",
                "EE max error, worst (mm)",
            ),
            rows,
        ),
    ]
