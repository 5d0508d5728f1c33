"""Reading gains.json (schema ``smcid.gains/1``) back into a :class:`GainDesign`.

:meth:`GainDesign.to_dict` writes the file; this module validates what comes back. Beyond
types and finiteness it rejects what no design can produce and the law would run as nonsense:
branches in the wrong order (Eq. 15 puts every ``pos`` branch below its bound and the ``neg``
one above it), ``k, c, eps, ts_s <= 0``, negative widths or gains, inverted ranges, and a slope
outside the file's own box (``c >= B_min/J_max``). Every message names the file, the axis and
the key, and echoes the value.

Then every sufficient inequality of Eq. 15 is evaluated again (:func:`existence_violations`)
from what the file itself records: the J/B box (``uncertainty_box``, ``design_box``), the
disturbance envelope and its at-rest part, c and k. Each must hold with the file's required
``margin`` (the slope only strictly: c is the user's choice), M1d must hold the at-rest part
with it, the recorded ``margins`` must be the ones the gains give, and the boxes must nest
(identified values inside the box, the box inside the design box, the at-rest part inside the
envelope). A file that fails was edited by hand or tampered with, and its gains are not proven
to reach the sliding mode: it is refused, naming the inequality and its numbers, unless the
caller replays it against the condition on purpose (``replay=True``, e.g. a sweep of M1d),
in which case every violation is a warning of the returned design.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

from identify.parameters import ParameterEstimate
from smc_design.design.gains import (
    CONVENTION,
    IDENTIFIED_NAMES,
    PAIR_KEYS,
    SCHEMA,
    AxisGains,
    Branches,
    ContinuousDeadZone,
    GainDesign,
)
from smcid_common.errors import DataError
from smcid_common.jsonio import NONNEGATIVE, POSITIVE, Fields, read_axes, read_document, read_json

#: Defaults of keys that older files may lack.
DEFAULT_MARGIN = 0.1
DEFAULT_TS_S = 1e-3
#: Relative shortfall of a margin below the required one still accepted on reading: the design
#: places every gain a hair beyond its margin and JSON keeps every float exactly, so this only
#: absorbs the rounding of a file another program wrote.
MARGIN_TOLERANCE = 1e-9


def load_gains(path: str | Path, *, replay: bool = False) -> GainDesign:
    """Read and validate a gains.json file, Eq. 15 re-checked (see :func:`gains_from_dict`).

    Raises
    ------
    DataError
        Invalid JSON or content, or a violated inequality (see :func:`gains_from_dict`).
    OSError
        The file cannot be opened.
    """
    path = Path(path)
    return gains_from_dict(read_json(path), source=str(path), replay=replay)


def gains_from_dict(data: Any, *, source: str = "gains", replay: bool = False) -> GainDesign:
    """Build a :class:`GainDesign` from a parsed gains.json, validating schema and keys, then
    every inequality of Eq. 15 against the file's own box and envelope.

    Parameters
    ----------
    data : Any
        The parsed JSON.
    source : str
        The file's name, for messages.
    replay : bool
        The gains are replayed against the existence condition on purpose (a sweep of M1d or
        of the dead zone): each violation becomes a warning of the returned design
        (``"replayed against Eq. 15: ..."``) instead of an error.

    Raises
    ------
    DataError
        Wrong schema or convention, a missing key or a value out of range (names ``source``,
        the axis and the key); without ``replay``, the first violated inequality with its
        numbers.
    """
    doc = read_document(data, schema=SCHEMA, source=source)
    convention = doc.data.get("convention")
    doc.require(convention == CONVENTION, "convention", convention, repr(CONVENTION))
    axes = read_axes(doc, _axis_gains)
    warnings = doc.strings("warnings", default=())
    margin = doc.number("margin", default=DEFAULT_MARGIN)
    design = GainDesign(axes=axes, margin=margin, warnings=warnings)
    violations = existence_violations(design)
    if not violations:
        return design
    if not replay:
        more = f" ({len(violations) - 1} more)" if len(violations) > 1 else ""
        raise DataError(f"{source}: {violations[0]}{more}; refused: not a design smcid made")
    replayed = tuple(f"replayed against Eq. 15: {v}" for v in violations)
    return replace(design, warnings=(*design.warnings, *replayed))


def existence_violations(design: GainDesign) -> list[str]:
    """Every way the design breaks Eq. 15 or its own record (see the module docstring).

    Returns
    -------
    list of str
        One line per violation, naming the axis, the inequality and its numbers; empty for a
        file as ``smcid design`` writes it.
    """
    problems = []
    for axis in design.axes:
        problems += _axis_violations(axis, design.margin)
    return problems


def _axis_violations(axis: AxisGains, required: float) -> list[str]:
    where = f"axis {axis.name!r}"
    boxes = (*axis.J_range, *axis.B_range, *axis.J_design_range)
    if not all(math.isfinite(v) for v in boxes):
        return [f"{where}: no uncertainty_box recorded, so Eq. 15 cannot be re-checked"]
    problems = _nesting_problems(axis, where)
    if not axis.M2.pos <= 0.0 <= axis.M2.neg:
        problems.append(
            f"{where}: M2 must oppose s (M2 s_pos <= 0 <= s_neg) so that phi_f's growth with |e| "
            f"keeps Eq. 15's phi_f term negative; got s_pos={axis.M2.pos!r}, s_neg={axis.M2.neg!r}"
        )
    achieved = {}
    for row in axis.inequalities():
        key = f"{row.term}_{row.branch}"
        achieved[key] = row.margin
        direction = "<" if " < " in row.inequality else ">"
        need = 0.0 if row.term == "c" else required
        if not _holds(row.value, row.bound, direction, row.margin, need):
            problems.append(
                f"{where}: Eq. 15 {row.inequality} ({key}) fails over the file's J/B box and "
                f"envelope: {row.value:.6g} against the bound {row.bound:.6g}, margin "
                f"{_text(row.margin)} where {need:g} is required"
            )
    rest = axis.rest_margins()
    achieved |= rest
    for key, value, bound, direction in (
        ("M1d_s_pos", axis.M1d.pos, axis.F_rest_min / axis.k, "<"),
        ("M1d_s_neg", axis.M1d.neg, axis.F_rest_max / axis.k, ">"),
    ):
        # No at-rest load (bound 0): M1d = 0 holds it; there is nothing to hold with a margin.
        if not _holds(value, bound, direction, rest[key], required, strict=False):
            problems.append(
                f"{where}: M1d {direction} F_rest/k ({key}) fails: {value:.6g} against the "
                f"at-rest bound {bound:.6g}, margin {_text(rest[key])} where {required:g} is "
                f"required (the dead zone would not hold the axis at rest)"
            )
    return problems + _recorded_margin_problems(axis, achieved, required, where)


def _holds(
    value: float,
    bound: float,
    direction: str,
    margin: float | None,
    need: float,
    *,
    strict: bool = True,
) -> bool:
    """``value`` beyond ``bound`` in ``direction`` with at least the relative margin ``need``;
    where the bound is 0 (no relative margin) strictly beyond it, or at it if not ``strict``."""
    if margin is None:
        if direction == "<":
            return value < bound if strict else value <= bound
        return value > bound if strict else value >= bound
    if need == 0.0:
        return margin > 0.0
    return margin >= need * (1.0 - MARGIN_TOLERANCE)


def _nesting_problems(axis: AxisGains, where: str) -> list[str]:
    (j_lo, j_hi), (b_lo, b_hi) = axis.J_range, axis.B_range
    (dj_lo, dj_hi) = axis.J_design_range
    problems = []
    if not (dj_lo <= j_lo and j_hi <= dj_hi):
        problems.append(
            f"{where}: the J box [{j_lo:.6g}, {j_hi:.6g}] is not inside the design box "
            f"[{dj_lo:.6g}, {dj_hi:.6g}] the inequalities were placed over"
        )
    if not (axis.F_min <= axis.F_rest_min and axis.F_rest_max <= axis.F_max):
        problems.append(
            f"{where}: the at-rest part [{axis.F_rest_min:.6g}, {axis.F_rest_max:.6g}] is not "
            f"inside the disturbance bound [{axis.F_min:.6g}, {axis.F_max:.6g}]"
        )
    if axis.identified is not None:
        for name, value, low, high in (
            ("J", axis.identified.J, j_lo, j_hi),
            ("B", axis.identified.B, b_lo, b_hi),
        ):
            if not low <= value <= high:
                problems.append(
                    f"{where}: identified {name}={value:.6g} is outside the uncertainty box "
                    f"[{low:.6g}, {high:.6g}]"
                )
    return problems


def _recorded_margin_problems(
    axis: AxisGains, achieved: dict[str, float | None], required: float, where: str
) -> list[str]:
    """The file's ``margins`` must be what its gains give (a margin is not a claim)."""
    problems = []
    for key, recorded in axis.margins.items():
        if key == "required":
            if recorded is not None and recorded != required:
                problems.append(
                    f"{where}: margins: required={recorded!r} differs from the file's "
                    f"margin={required!r}"
                )
            continue
        if key not in achieved:
            continue
        actual = achieved[key]
        same = (recorded is None) == (actual is None) and (
            recorded is None or abs(recorded - actual) <= 1e-6 * max(1.0, abs(actual))
        )
        if not same:
            problems.append(
                f"{where}: margins: {key}={_text(recorded)} recorded, but the file's gains, "
                f"box and envelope give {_text(actual)}"
            )
    return problems


def _text(margin: float | None) -> str:
    return "none" if margin is None else f"{margin:.6g}"


def _axis_gains(entry: Fields) -> AxisGains:
    k = entry.number("k", POSITIVE)
    f_min, f_max = _force_range(entry.obj("disturbance_bound"))
    if "rest_bound" in entry:
        rest_min, rest_max = _force_range(entry.obj("rest_bound"))
    else:
        rest_min, rest_max = f_min, f_max
    j_range = b_range = (math.nan, math.nan)
    box = entry.obj("uncertainty_box", default=None)
    if box is not None:
        j_range, b_range = _range(box, "J"), _range(box, "B")
    design_box = entry.obj("design_box", default=None)
    j_design = j_range if design_box is None else _range(design_box, "J")
    return AxisGains(
        name=entry.data["name"],
        c=_slope(entry, b_range[0], j_design[1]),
        k=k,
        **_branches(entry),
        dead_zone_D=entry.number("dead_zone_D", NONNEGATIVE),
        continuous_dead_zone=_continuous_dead_zone(entry, 0.5 * (rest_min + rest_max) / k),
        eps=entry.number("eps", POSITIVE),
        kp_before_sliding=entry.number("kp_before_sliding", NONNEGATIVE),
        F_min=f_min,
        F_max=f_max,
        F_rest_min=rest_min,
        F_rest_max=rest_max,
        J_range=j_range,
        B_range=b_range,
        J_design_range=j_design,
        sampled_band=entry.number("sampled_band", default=0.0),
        ts_s=entry.number("ts_s", POSITIVE, default=DEFAULT_TS_S),
        margins=_margins(entry),
        identified=_identified(entry),
    )


def _branches(entry: Fields) -> dict[str, Branches]:
    """Every two-branch gain; the ``pos`` branch must not exceed the ``neg`` one (Eq. 15)."""
    out = {}
    for key, (pos_key, neg_key) in PAIR_KEYS.items():
        pair = entry.obj(key)
        pos, neg = pair.number(pos_key), pair.number(neg_key)
        rule = f"<= {neg_key}={neg!r} (Eq. 15: the positive branch lies below its bound)"
        pair.require(pos <= neg, pos_key, pos, rule)
        out[key] = Branches(pos=pos, neg=neg)
    return out


def _force_range(bound: Fields) -> tuple[float, float]:
    """``(F_min, F_max)`` of a bound object, ``F_max >= F_min``."""
    low, high = bound.number("F_min"), bound.number("F_max")
    bound.require(high >= low, "F_max", high, f">= F_min={low}")
    return low, high


def _range(box: Fields, key: str) -> tuple[float, float]:
    """(min, max) of ``key`` from ``box``'s ``<key>_min`` / ``<key>_max``: 0 < min <= max."""
    low = box.number(f"{key}_min", POSITIVE)
    high = box.number(f"{key}_max")
    box.require(high >= low, f"{key}_max", high, f">= {key}_min={low}")
    return low, high


def _slope(entry: Fields, b_min: float, j_max: float) -> float:
    """c > 0, and below the file's own box bound ``B_min/J_max`` when the file has a box."""
    c = entry.number("c", POSITIVE)
    if math.isfinite(b_min) and math.isfinite(j_max):
        # A slope no design could have produced (hand-edited or tampered).
        bound = b_min / j_max
        entry.require(c < bound, "c", c, f"< B_min/J_max={bound:.6g} (Eq. 15: c < B/J)")
    return c


def _continuous_dead_zone(entry: Fields, rest_center: float) -> ContinuousDeadZone:
    """MH >= ML >= 0, DH > DL >= 0; ``center`` defaults to the middle of the at-rest part."""
    zone = entry.obj("continuous_dead_zone")
    cdz = ContinuousDeadZone(
        MH=zone.number("MH"),
        ML=zone.number("ML", NONNEGATIVE),
        DH=zone.number("DH"),
        DL=zone.number("DL", NONNEGATIVE),
        center=zone.number("center", default=rest_center),
    )
    zone.require(cdz.DH > cdz.DL, "DH", cdz.DH, f"> DL={cdz.DL}")
    zone.require(cdz.MH >= cdz.ML, "MH", cdz.MH, f">= ML={cdz.ML}")
    return cdz


def _margins(entry: Fields) -> dict[str, float | None]:
    """The achieved margins: numbers or null, by inequality name."""
    margins = entry.obj("margins", default=None)
    if margins is None:
        return {}
    return {str(key): margins.number(key, nullable=True) for key in margins.data}


def _identified(entry: Fields) -> ParameterEstimate | None:
    """The optional ``"identified"`` object: J, B > 0 and standard errors >= 0 or null."""
    sub = entry.obj("identified", default=None)
    return None if sub is None else ParameterEstimate.from_fields(sub, names=IDENTIFIED_NAMES)
