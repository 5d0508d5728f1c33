"""The report's identification evidence: per axis, how the model was found and how well it fits.

Per axis: the method and why it was chosen, the fit, the estimates with 95 % intervals, the
Bode comparison (measured response with its band against the model, and the truth when it is
known), the residual test of ``smcid compare`` (file schema ``smcid.compare/1``) when one is
given, and a clearly marked placeholder when not. The warnings are listed once, above the
axes: each distinct warning with the axes that raised it. A simulated experiment (the demo)
can add the true values, so every estimate is scored against them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from smcid._common.figures import figure_bytes
from smcid.identify._compare_json import CompareResult
from smcid.smc_design.reporting._document import (
    BulletList,
    Group,
    Heading,
    Image,
    Paragraph,
    Table,
)
from smcid.smc_design.reporting._formatting import fmt, interval, percent, pretty_unit

_BODE_READING = (
    "Magnitude in dB relative to 1 of the unit on its axis label, e.g. (rad/s)/V. Grey dots: "
    "bins below the coherence threshold. The model is the exact sampled (zero-order-hold) "
    "response: its phase is the continuous-time lag plus the delay of the hold and, for a "
    "position log, of the backward difference, half a sample each (90° at fs/4 for both); in "
    "the shaded band, fs/4 to fs/2, aliasing folds it back to a multiple of 180°, since every "
    "sampled response is real at fs/2."
)
_PARAMETERS = (
    ("J", "inertia"),
    ("B", "viscous damping"),
    ("Fc", "Coulomb friction"),
    ("offset", "constant force"),
)


@dataclass(frozen=True)
class TruthValue:
    """A true parameter value beside its estimate (a simulated experiment knows both).

    ``stderr`` is the estimate's one-sigma standard error (None: unknown); both values are
    in ``unit``.

    Attributes
    ----------
    parameter : str
        The parameter's name.
    estimate, truth : float
        The estimate and the true value, in ``unit``.
    stderr : float or None
        The estimate's standard error.
    unit : str
        The parameter's unit.
    """

    parameter: str
    estimate: float
    stderr: float | None
    truth: float
    unit: str

    @property
    def error_percent(self) -> float:
        """Relative error of the estimate, %."""
        return 100.0 * (self.estimate - self.truth) / self.truth if self.truth else float("nan")

    @property
    def error_sigmas(self) -> float | None:
        """Error in standard errors (None without a standard error)."""
        if not self.stderr:
            return None
        return (self.estimate - self.truth) / self.stderr


@dataclass(frozen=True)
class AxisEvidence:
    """What the report shows for one identified axis beyond model.json.

    Attributes
    ----------
    name : str
        Axis name (as in the model).
    bode : object, optional
        A drawn Bode comparison (anything with a ``figure``, e.g.
        ``smcid.identify._bode.BodePlot``).
    bode_note : str
        What the Bode figure compares (its caption).
    truth : tuple of TruthValue
        True values to score the estimates against (empty when unknown).
    """

    name: str
    bode: Any = None
    bode_note: str = ""
    truth: tuple[TruthValue, ...] = ()


def grouped_warnings(model: Any) -> list[str]:
    """Each distinct warning once, followed by the axes that raised it."""
    seen: dict[str, list[str]] = {}
    for axis in model.axes:
        for warning in dict.fromkeys(axis.warnings):
            seen.setdefault(warning, []).append(axis.name)
    return [f"{text} ({', '.join(axes)})" for text, axes in seen.items()]


def identification_section(
    model: Any,
    *,
    evidence: Mapping[str, AxisEvidence] | None = None,
    compare: CompareResult | None = None,
    render: Callable[[str, str, Any], Image] | None = None,
) -> list[Any]:
    """The identification evidence blocks: an overview, then one group per axis.

    ``render(name, caption, handle)`` turns a drawn figure into an :class:`Image` (default:
    a PNG at 100 dpi).
    """
    evidence = evidence or {}
    render = render or _render
    blocks: list[Any] = [
        Heading("Identification evidence"),
        Paragraph(
            "Each axis obeys J q'' + B q' + Fc sign(q') + offset = k u (k: drive gain). "
            "Intervals are ± 1.96 standard errors (95 %)."
        ),
        _overview_table(model),
    ]
    truths = [evidence[a.name] for a in model.axes if a.name in evidence and evidence[a.name].truth]
    if truths:
        blocks += [
            Heading("Estimates against the truth", 3),
            Paragraph(
                "The experiment was simulated, so the true values are known: each estimate "
                "with its 95 % interval, the truth, the relative error and the error in "
                "standard errors (|error| < 2σ for about 95 % of honest estimates)."
            ),
            _truth_table(truths),
        ]
    warnings = grouped_warnings(model)
    if warnings:
        blocks += [
            Paragraph("Identification warnings (each once, with the axes that raised it):"),
            BulletList(tuple(warnings)),
        ]
    for axis in model.axes:
        blocks.append(_axis_group(axis, evidence.get(axis.name), compare, render))
    return blocks


def _render(name: str, caption: str, handle: Any) -> Image:
    return Image(name, caption, figure_bytes(handle.figure, dpi=100))


def _overview_table(model: Any) -> Table:
    rows = []
    for a in model.axes:
        units = dict(a.units)
        rows.append(
            (
                a.name,
                a.method,
                fmt(a.fit_percent),
                fmt(a.k),
                *(
                    f"{interval(getattr(a, key), getattr(a, f'{key}_stderr'))} "
                    f"{pretty_unit(units.get(key))}".strip()
                    for key, _ in _PARAMETERS
                ),
                fmt(1e3 * a.delay_s, 3),
            )
        )
    return Table(
        (
            "axis",
            "method",
            "fit (%)",
            "k (force per input unit)",
            "J",
            "B",
            "Fc",
            "offset",
            "delay (ms)",
        ),
        tuple(rows),
    )


def _truth_table(evidence: Sequence[AxisEvidence]) -> Table:
    rows = []
    for item in evidence:
        for value in item.truth:
            sigmas = value.error_sigmas
            rows.append(
                (
                    item.name,
                    value.parameter,
                    interval(value.estimate, value.stderr),
                    fmt(value.truth),
                    pretty_unit(value.unit),
                    f"{value.error_percent:+.2f}",
                    "–" if sigmas is None else f"{sigmas:+.1f}",
                )
            )
    return Table(
        ("axis", "parameter", "estimate ± 95 %", "truth", "unit", "error (%)", "error (σ)"),
        tuple(rows),
    )


def _axis_group(
    axis: Any,
    evidence: AxisEvidence | None,
    compare: CompareResult | None,
    render: Callable[[str, str, Any], Image],
) -> Group:
    fit = "–" if axis.fit_percent is None else f"{fmt(axis.fit_percent)} %"
    blocks: list[Any] = [
        Heading(f"{axis.name}: {axis.method}, fit {fit}", 3),
        Paragraph(_method_text(axis)),
        _estimates_table(axis),
    ]
    if evidence is not None and evidence.bode is not None:
        caption = f"{axis.name}: Bode comparison. {evidence.bode_note} {_BODE_READING}"
        blocks.append(render(f"bode_{axis.name}", caption, evidence.bode))
    else:
        blocks.append(
            Paragraph(
                f"No log was given with the model, so there is no Bode comparison here: "
                f"smcid bode model.json LOG.csv -o bode_{axis.name}.png draws it."
            )
        )
    blocks.append(_residual_block(axis.name, compare))
    return Group(f"identification-{axis.name}", tuple(blocks), "axis-evidence")


def _method_text(axis: Any) -> str:
    if axis.method == "reference":
        return (
            "Method reference: the values come from elsewhere (a datasheet, a simulation's "
            "truth), not from a log, so there is no fit to judge."
        )
    reason = axis.method_reason or "chosen by the caller"
    return f"Method {axis.method}: {reason}. {axis.n_samples} samples at {fmt(axis.fs_hz)} Hz."


def _estimates_table(axis: Any) -> Table:
    units = dict(axis.units)
    rows = []
    for key, meaning in _PARAMETERS:
        value, stderr = getattr(axis, key), getattr(axis, f"{key}_stderr")
        relative = "–" if not stderr or not value else percent(1.96 * stderr / abs(value), 2)
        rows.append(
            (
                f"{key} ({meaning})",
                fmt(value),
                "–" if stderr is None else fmt(1.96 * stderr, 2),
                relative,
                pretty_unit(units.get(key)) or "–",
            )
        )
    return Table(("parameter", "estimate", "± 95 %", "± 95 % (% of estimate)", "unit"), tuple(rows))


def _residual_block(name: str, compare: CompareResult | None) -> Group:
    entry = None if compare is None else compare.axis(name)
    heading = Heading("Residual test (smcid compare)", 4)
    if entry is None:
        return Group(
            f"residual-{name}",
            (
                heading,
                Paragraph(
                    "Not run for this report. smcid compare model.json LOG.csv -o compare.json "
                    "on a log not used for the fit tests whether the residuals are white and "
                    "uncorrelated with the input; smcid design model.json --report report.html "
                    "--compare compare.json shows its result here."
                ),
            ),
            "pending",
        )
    return Group(
        f"residual-{name}",
        (
            heading,
            Table(
                (
                    "force fit (%)",
                    "simulation fit (%)",
                    "autocorrelation outside 99 % band (% of lags 1–25)",
                    "input cross-correlation outside 99 % band (% of lags 1–25)",
                    "residuals",
                ),
                (
                    (
                        fmt(entry.force_fit_percent),
                        fmt(entry.simulation_fit_percent),
                        percent(entry.autocorrelation_outside_99),
                        percent(entry.input_crosscorrelation_outside_99),
                        "white" if entry.white else "coloured",
                    ),
                ),
            ),
            *((Paragraph(entry.simulation_note),) if entry.simulation_note else ()),
        ),
        "residual",
    )
