"""The gain design as the report shows it: gains by branch, the Eq. 15 inequalities, the dead
zones and the hierarchy per axis, and the sign convention written for the reader.

Every number carries its unit, in its column header where a column holds one quantity, and
in a unit column where the rows differ (the inequality table). Units are those of each axis'
input (its drive's ``input_unit``: V, A, N·m or N) and, on a linear axis (the SCARA's
axis 3), m instead of rad.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from smcid.smc_design.reporting._document import Equation, Heading, Paragraph, Table
from smcid.smc_design.reporting._formatting import axis_gain_units, fmt, percent, pretty_unit

# --- gains -----------------------------------------------------------------------------------

_TERM_SYMBOLS = {"alpha": "φα", "beta": "φβ", "gamma": "φγ", "c": "c"}
_BRANCH_TEXT = {
    "all": "–",
    "se_pos": "s·e > 0",
    "se_neg": "s·e < 0",
    "s_dqd_pos": "s·q̇d > 0",
    "s_dqd_neg": "s·q̇d < 0",
    "s_ddqd_pos": "s·q̈d > 0",
    "s_ddqd_neg": "s·q̈d < 0",
    "s_pos": "s > 0",
    "s_neg": "s < 0",
}


def _inequality_text(text: str) -> str:
    for old, new in (
        ("phi_alpha", "φα"),
        ("phi_beta", "φβ"),
        ("phi_gamma", "φγ"),
        ("phi_f", "φf"),
        ("J c", "J·c"),
        (" - ", " − "),
    ):
        text = text.replace(old, new)
    return text


def _row_unit(term: str, units: Mapping[str, str]) -> str:
    return units.get(term, units["M1"])


def design_section(design: Any, *, linear: Sequence[bool] | None = None) -> list[Any]:
    """The switching-gain section: per axis, gains, inequalities, dead zones.

    ``linear`` says which axes are linear (a described plant's); default: the SCARA's.
    """
    blocks: list[Any] = [
        Heading("Switching gains and the existence condition (Eq. 15)"),
        Paragraph(
            "Per axis: the gains of Eq. 13–14 by branch; then each sufficient inequality of "
            "Eq. 15 with its worst case over the J/B uncertainty box and the disturbance "
            "envelope, the chosen value and its margin (slack relative to |bound|); then the "
            f"dead zones (Eq. 16, Fig. 18) and the hierarchy. {input_units_text(design)}"
        ),
    ]
    for index, axis in enumerate(design.axes):
        units = axis_gain_units(index, axis, linear=None if linear is None else linear[index])
        blocks += [
            Heading(f"{axis.name}: c = {axis.c:g} 1/s", 3),
            _gains_table(axis, units),
            Table(
                ("term", "branch", "inequality", "bound", "chosen", "unit", "margin (%)"),
                tuple(
                    (
                        _TERM_SYMBOLS.get(row.term, row.term),
                        _BRANCH_TEXT.get(row.branch, row.branch),
                        _inequality_text(row.inequality),
                        fmt(row.bound),
                        fmt(row.value),
                        _row_unit(row.term, units),
                        "–" if row.margin is None else percent(row.margin),
                    )
                    for row in axis.inequalities()
                ),
            ),
            _dead_zone_table(axis, units),
        ]
    return blocks


def input_units_text(design: Any) -> str:
    """What the controller output u is in: one unit for every axis, or each axis' own."""
    units = {axis.name: pretty_unit(axis.input_unit) for axis in design.axes}
    if len(set(units.values())) == 1:
        return f"Inputs are in {next(iter(units.values()))}."
    listed = ", ".join(f"{name} in {unit}" for name, unit in units.items())
    return f"Inputs: {listed}."


def _gains_table(axis: Any, units: Mapping[str, str]) -> Table:
    columns = (
        ("φα", "alpha", "alpha"),
        ("φβ", "beta", "beta"),
        ("φγ", "gamma", "gamma"),
        ("M1L", "M1L", "M1"),
        ("M1S", "M1S", "M1"),
        ("M2", "M2", "M2"),
        ("M1d", "M1d", "M1"),
    )
    headers = ("branch", *(f"{symbol} ({units[unit]})" for symbol, _, unit in columns))
    rows = tuple(
        (
            f"{'> 0' if side == 'pos' else '< 0'} (s·e, s·q̇d, s·q̈d, s)",
            *(fmt(getattr(getattr(axis, attr), side)) for _, attr, _ in columns),
        )
        for side in ("pos", "neg")
    )
    return Table(headers, rows)


def _dead_zone_table(axis: Any, units: Mapping[str, str]) -> Table:
    cdz = axis.continuous_dead_zone
    s_unit, v, kp = units["s"], units["M1"], units["kp"]
    return Table(
        (
            f"ε ({s_unit})",
            f"dead zone D ({s_unit})",
            f"MH ({v})",
            f"ML ({v})",
            f"DH ({s_unit})",
            f"DL ({s_unit})",
            f"centre ({v})",
            f"kp before sliding ({kp})",
            f"sampled band |s| ({s_unit})",
        ),
        (
            tuple(
                fmt(value)
                for value in (
                    axis.eps,
                    axis.dead_zone_D,
                    cdz.MH,
                    cdz.ML,
                    cdz.DH,
                    cdz.DL,
                    cdz.center,
                    axis.kp_before_sliding,
                    axis.sampled_band,
                )
            ),
        ),
    )


# --- sign convention -------------------------------------------------------------------------


def sign_convention_blocks(convention: str) -> list[Any]:
    """The sign-convention section: symbols, the control law and the branch rule.

    Written here, not drawn from a docstring, so it is the same under ``python -OO``.
    """
    return [
        Heading("Sign convention"),
        Paragraph(
            f"gains.json and this report use one convention, which gains.json states as "
            f'"{convention}":'
        ),
        Table(
            ("symbol", "meaning", "unit"),
            (
                ("e", "tracking error, actual minus desired: e = q − q_d", "rad (m on axis3)"),
                ("s", "sliding variable s = c·e + ė; s = 0 is the switching line", "rad/s (m/s)"),
                ("c", "slope of the switching line (c < B/J)", "1/s"),
            ),
        ),
        Paragraph("The control law (Eq. 13 and 14) is"),
        Equation("u = φα·e + φβ·q̇d + φγ·q̈d + φf,   φf = M1 + M2·|e|"),
        Paragraph(
            "and each gain takes one of two values, chosen by the sign of its product with s:"
        ),
        Table(
            ("gain", "value used when … > 0 (gains.json key)", "when … < 0 (gains.json key)"),
            (
                ("φα", "s·e > 0 (alpha.se_pos)", "s·e < 0 (alpha.se_neg)"),
                ("φβ", "s·q̇d > 0 (beta.s_dqd_pos)", "s·q̇d < 0 (beta.s_dqd_neg)"),
                ("φγ", "s·q̈d > 0 (gamma.s_ddqd_pos)", "s·q̈d < 0 (gamma.s_ddqd_neg)"),
                ("M1, M2, M1d", "s > 0 (*.s_pos)", "s < 0 (*.s_neg)"),
            ),
        ),
        Paragraph(
            "M1 is M1L when s·e > 0 (driving s to zero also drives e to zero) and M1S when "
            "s·e < 0; inside the dead zone M1d replaces it. A positive s needs a "
            "negative-going input, so the s > 0 values are the smaller (usually negative) "
            "ones. The paper's Tables 2 and 4–7 mix this convention with e = q_d − q: compare "
            "their magnitudes, not their signs."
        ),
    ]
