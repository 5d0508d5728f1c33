"""Reading gains.json (schema ``smcid.gains/1``) back into a :class:`GainDesign`.

:meth:`GainDesign.to_dict` writes the file; this module validates what comes back. Beyond
types and finiteness it rejects what no design can produce and the law would run as nonsense:
branches in the wrong order (Eq. 15 puts every ``pos`` branch below its bound and the ``neg``
one above it), ``k, c, eps, ts_s <= 0``, negative widths or gains, inverted ranges, a slope
outside the file's own box (``c·J_max >= B_min + k·K``), a hierarchy that is not the design's
(``eps``, ``kp_before_sliding`` against their rule from the file's own D, c, band and box),
and a boundary layer or load estimate that could not run (``phi <= 0``, a start value outside
the clamp, ...). Every message names
the file, the axis and the key, and echoes the value.

**Which law.** ``"smc_law": "boundary-layer"`` requires every axis to carry
``boundary_layer`` and ``load_estimate``, and ``smc`` runs that law (docs/method.md §9.9). A file
without ``"smc_law"`` (one written before the layer existed), or with
``"continuous-dead-zone"``, is read as its own design: any layer keys in it are ignored and
``smc`` runs the continuous dead zone of Fig. 18, as it did when the file was written;
:attr:`GainDesign.law_notice` says so, for a warning. The term in s (``"s_gain"``, 0 when
absent) and the recorded rates (``"band_rates"``) are read in either case.

**Re-checked, not trusted.** Then every sufficient inequality of Eq. 15 is evaluated again
(:func:`existence_violations`) from what the file itself records: the J/B box
(``uncertainty_box``, ``design_box``), the disturbance envelope and its at-rest part, c, k and
the term in s (the s² row ``c·J_max < B_min + k·K``). Each must hold with the file's required
``margin`` (the slope only strictly: c and K are the user's choice), M1d must hold the at-rest
part with it, the recorded ``margins`` must be the ones the gains give, and the boxes must nest
(identified values inside the box, the box inside the design box, the at-rest part inside the
envelope). A boundary-layer file must also be the law that proof covers: outside ``|s| >= phi``
it is Eq. 13-14 only if ``slope·phi`` reaches the farthest disturbance branch from the clamp
(``max(w_max - P, N - w_min)``, docs/method.md §9.10); the clamp must lie inside the envelope
(``[w_min, w_max]`` within ``[F_min, F_max]/k``); the layer's slopes and K must stay within
``rho·G0`` at the box's lightest J (an upper bound of the budget the design spent); and
``continuous_dead_zone`` must be the layer written as a Fig. 18 zone. A file that fails was
edited by hand or tampered with, and its gains are not proven to reach the sliding mode: it is
refused, naming the inequality and its numbers, unless the caller replays it against the
condition on purpose (``replay=True``, e.g. a sweep of M1d), in which case every violation is
a warning of the returned design.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from pathlib import Path
from typing import Any

from smcid._common.errors import DataError
from smcid._common.jsonio import (
    NONNEGATIVE,
    POSITIVE,
    Fields,
    read_axes,
    read_document,
    read_json,
    save_json,
)
from smcid.identify._friction import FrictionCurve
from smcid.identify._logs import INPUT_UNITS
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.design import _sampled as sampled
from smcid.smc_design.design._gains import (
    CONVENTION,
    IDENTIFIED_NAMES,
    LAW_BOUNDARY_LAYER,
    LAW_CONTINUOUS_DEAD_ZONE,
    LAWS,
    PAIR_KEYS,
    SCHEMA,
    AxisGains,
    BandRates,
    BoundaryLayer,
    Branches,
    ContinuousDeadZone,
    GainDesign,
    LoadEstimate,
)
from smcid.smc_design.design._observer import VelocityObserver
from smcid.smc_design.design._resonance import ResonanceMargin
from smcid.smc_design.plant._instruments import known_keys, read_actuator, read_measurement

#: Defaults of keys that older files may lack.
DEFAULT_MARGIN = 0.1
DEFAULT_TS_S = 1e-3
#: Relative shortfall of a margin below the required one still accepted on reading: the design
#: places every gain a hair beyond its margin and JSON keeps every float exactly, so this only
#: absorbs the rounding of a file another program wrote.
MARGIN_TOLERANCE = 1e-9


def load_gains(path: str | Path, *, replay: bool = False) -> GainDesign:
    """Read and validate a gains.json file, Eq. 15 re-checked (see :func:`gains_from_dict`).

    Parameters
    ----------
    path : str or pathlib.Path
        The gains.json file.
    replay : bool
        Load gains that violate Eq. 15 (or break their own record) as they are, each violation
        a warning of the design, instead of refusing them: the entry point for gains run on
        purpose although the designer would not choose them (the paper's own tables, a
        hand-tuned M1d), as ``smcid sweep`` does.

    Returns
    -------
    GainDesign
        The switching gains of every axis, in hierarchy order.

    Raises
    ------
    DataError
        Invalid JSON or content, or a violated inequality (see :func:`gains_from_dict`).
    OSError
        The file cannot be opened.
    """
    path = Path(path)
    return gains_from_dict(read_json(path), source=str(path), replay=replay)


def save_gains(design: GainDesign, path: str | os.PathLike[str]) -> None:
    """Write ``design`` as gains.json (schema ``smcid.gains/1``), atomically.

    Parameters
    ----------
    design : GainDesign
        The switching gains of every axis.
    path : str or os.PathLike
        The file; ``"-"`` writes to standard output. :func:`load_gains` reads it back.
    """
    save_json(design.to_dict(), path)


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

    Returns
    -------
    GainDesign
        The gains of every axis in file (hierarchy) order; with ``replay``, each violated
        inequality added to its ``warnings``.

    Raises
    ------
    DataError
        Wrong schema or convention, a missing key or a value out of range (names ``source``,
        the axis and the key); without ``replay``, the first violated inequality with its
        numbers.

    Examples
    --------
    A design's own gains.json reads back; a gain moved past its Eq. 15 bound is refused, or
    with ``replay`` kept with the violation as a warning:

    >>> import copy, json, pathlib, tempfile
    >>> from smcid.identify import load_model
    >>> from smcid.smc_design import design_for_plant, gains_from_dict, plant_from_dict
    >>> axis = {"name": "slide", "method": "reference", "k": 20.0, "J": 5.5, "J_stderr": 0.1,
    ...         "B": 60.0, "B_stderr": 1.0, "Fc": 3.0, "Fc_stderr": None, "offset": 0.0,
    ...         "offset_stderr": None, "delay_s": 0.0, "fit_percent": None, "fs_hz": 1000.0,
    ...         "n_samples": 0, "units": {"J": "kg", "B": "N*s/m", "Fc": "N", "offset": "N"},
    ...         "warnings": []}
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "model.json"
    >>> _ = path.write_text(json.dumps({"schema": "smcid.model/1", "axes": [axis]}))
    >>> plant = plant_from_dict({"schema": "smcid.plant/1", "axes": [
    ...     {"name": "slide", "linear": True, "F_min": -9.0, "F_max": 9.0, "qd_max": 0.4,
    ...      "qdd_max": 2.0, "u_max": 10.0, "range": [0.0, 0.5], "force_unit": "N"}]})
    >>> data = design_for_plant(load_model(path), plant).design.to_dict()
    >>> gains_from_dict(data).axes[0].name
    'slide'
    >>> bad = copy.deepcopy(data)
    >>> bad["axes"][0]["beta"]["s_dqd_pos"] = 3.0  # past phi_beta < B_min/k = 57 / 20 = 2.85
    >>> try:
    ...     gains_from_dict(bad)
    ... except ValueError as exc:
    ...     print(exc)
    gains: axis 'slide': Eq. 15 phi_beta < B/k (beta_s_dqd_pos) fails over the file's J/B box ...
    >>> gains_from_dict(bad, replay=True).warnings[0].startswith("replayed against Eq. 15")
    True
    """
    doc = read_document(data, schema=SCHEMA, source=source)
    convention = doc.data.get("convention")
    doc.require(convention == CONVENTION, "convention", convention, repr(CONVENTION))
    law = doc.string("smc_law", choices=LAWS, default=LAW_CONTINUOUS_DEAD_ZONE)
    axes = read_axes(doc, lambda entry: _axis_gains(entry, layered=law == LAW_BOUNDARY_LAYER))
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
    problems += _layer_problems(axis, where)
    problems += _hierarchy_problems(axis, where)
    return problems + _recorded_margin_problems(axis, achieved, required, where)


#: Relative difference from the design's own rule accepted in ``eps`` and ``kp_before_sliding``
#: (the rounding of a file another program wrote).
HIERARCHY_TOLERANCE = 1e-6


def _hierarchy_problems(axis: AxisGains, where: str) -> list[str]:
    """``eps`` and ``kp_before_sliding`` against the design's rule from the file's own record
    (docs/method.md §9.8): ``eps = 1.5 max(D sqrt(c² + 1), sampled_band)`` (a file without
    ``sampled_band`` must still reach ``1.5 D sqrt(c² + 1)``) and ``kp = c B_min / (2 k)``.
    An eps far above it makes every axis count as sliding at once (no hierarchy); a kp far
    above it a P loop faster than the sliding line, saturating the drive."""
    problems = []
    zone = 1.5 * axis.dead_zone_D * math.sqrt(axis.c * axis.c + 1.0)
    eps = 1.5 * max(axis.dead_zone_D * math.sqrt(axis.c * axis.c + 1.0), axis.sampled_band)
    tol = HIERARCHY_TOLERANCE
    if axis.sampled_band > 0 and not abs(axis.eps - eps) <= tol * eps:
        problems.append(
            f"{where}: eps={axis.eps:.6g} is not the design's 1.5 max(D sqrt(c^2 + 1), "
            f"sampled_band) = {eps:.6g} (D={axis.dead_zone_D:.6g}, c={axis.c:.6g}, "
            f"sampled_band={axis.sampled_band:.6g})"
        )
    elif not axis.eps >= zone * (1 - tol):
        problems.append(
            f"{where}: eps={axis.eps:.6g} is below 1.5 D sqrt(c^2 + 1) = {zone:.6g}: an axis in "
            f"its dead zone would not count as sliding"
        )
    kp = 0.5 * axis.c * axis.B_range[0] / axis.k
    if not abs(axis.kp_before_sliding - kp) <= tol * abs(kp):
        problems.append(
            f"{where}: kp_before_sliding={axis.kp_before_sliding:.6g} is not the design's "
            f"c B_min / (2 k) = {kp:.6g} (c={axis.c:.6g}, B_min={axis.B_range[0]:.6g}, "
            f"k={axis.k:.6g})"
        )
    return problems


def _layer_problems(axis: AxisGains, where: str) -> list[str]:
    """A boundary-layer axis must be the law Eq. 15's proof covers (docs/method.md §9.9-§9.11).

    Outside ``|s| >= phi`` the law is Eq. 13-14 only when ``slope·phi`` reaches the farthest
    disturbance branch from the clamp; the clamp lies inside the envelope; the slopes and K
    stay within ``rho·G0`` at the box's lightest J (the design spent at most that, at the
    lighter J_eff); the Fig. 18 description is the layer's own.
    """
    layer, estimate = axis.boundary_layer, axis.load_estimate
    if layer is None or estimate is None:
        return []
    problems = []
    low = min(axis.M1L.pos, axis.M1S.pos)
    high = max(axis.M1L.neg, axis.M1S.neg)
    f_half = max(estimate.w_max - low, high - estimate.w_min)
    reach = layer.slope * layer.phi
    if reach < f_half * (1.0 - MARGIN_TOLERANCE):
        problems.append(
            f"{where}: boundary_layer slope*phi={reach:.6g} does not reach the farthest "
            f"disturbance branch from the clamp, max(w_max - P, N - w_min)={f_half:.6g}: "
            "outside the layer the law would not be Eq. 13-14, and Eq. 15 would not hold there"
        )
    w_low, w_high = axis.F_min / axis.k, axis.F_max / axis.k
    slack = MARGIN_TOLERANCE * max(abs(w_low), abs(w_high))
    if estimate.w_min < w_low - slack or estimate.w_max > w_high + slack:
        problems.append(
            f"{where}: load_estimate clamp [{estimate.w_min:.6g}, {estimate.w_max:.6g}] "
            f"{axis.input_unit} is not inside the disturbance bound [F_min, F_max]/k = "
            f"[{w_low:.6g}, {w_high:.6g}] {axis.input_unit}"
        )
    budget = layer.rho * sampled.deadbeat_gain(
        axis.k, axis.J_design_range[0], axis.B_range, axis.ts_s
    )
    if layer.slope + axis.s_gain > budget * (1.0 + MARGIN_TOLERANCE):
        problems.append(
            f"{where}: boundary_layer slope + s_gain = {layer.slope + axis.s_gain:.6g} exceeds "
            f"rho*G0={budget:.6g} at J_min={axis.J_design_range[0]:.6g}: the sampled loop "
            "inside the layer would alternate sign from sample to sample"
        )
    problems += _zone_problems(axis, layer, estimate.w0, where)
    return problems


def _zone_problems(axis: AxisGains, layer: BoundaryLayer, w0: float, where: str) -> list[str]:
    """``continuous_dead_zone`` of a layered axis: ML = DL = 0, DH = phi/sqrt(c² + 1),
    MH = slope·phi, center = w0 (what a program running Fig. 18 alone would run)."""
    cdz = axis.continuous_dead_zone
    expected = {
        "ML": 0.0,
        "DL": 0.0,
        "DH": layer.phi / math.sqrt(axis.c * axis.c + 1.0),
        "MH": layer.slope * layer.phi,
        "center": w0,
    }
    problems = []
    for key, want in expected.items():
        got = getattr(cdz, key)
        if abs(got - want) > MARGIN_TOLERANCE * max(abs(want), abs(got), 1e-300):
            problems.append(
                f"{where}: continuous_dead_zone {key}={got!r} is not the boundary layer's "
                f"{want!r} (a program running Fig. 18 would run another law)"
            )
    return problems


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


def _axis_gains(entry: Fields, *, layered: bool) -> AxisGains:
    k = entry.number("k", POSITIVE)
    s_gain = entry.number("s_gain", NONNEGATIVE, default=0.0)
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
        c=_slope(entry, b_range[0], j_design[1], k * s_gain),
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
        s_gain=s_gain,
        boundary_layer=_boundary_layer(entry) if layered else None,
        load_estimate=_load_estimate(entry) if layered else None,
        band_rates=_band_rates(entry),
        # Files written before the key existed were designed for a drive commanded in V.
        input_unit=entry.string("input_unit", choices=INPUT_UNITS, default="V"),
        **_instruments(entry),
    )


def _instruments(entry: Fields) -> dict[str, Any]:
    """The optional ``position_unit``, ``friction``, ``measurement`` and ``actuator`` of a
    described plant's axis (absent in files of the built-in robot and older ones)."""
    friction = entry.obj("friction", default=None)
    curve = None
    if friction is not None:
        try:
            curve = FrictionCurve.from_dict(friction.data)
        except (TypeError, ValueError) as exc:
            raise DataError(f"{friction.where}: {exc}") from None
    out: dict[str, Any] = {
        "position_unit": entry.string("position_unit", choices=("m", "rad"), default=None),
        "friction": curve,
    }
    for key, read in (("measurement", read_measurement), ("actuator", read_actuator)):
        out[key] = read(entry) if key in entry else None
    out["velocity_observer"] = _velocity_observer(entry)
    out["resonance"] = _resonance(entry)
    return out


def _resonance(entry: Fields) -> ResonanceMargin | None:
    """The optional ``resonance`` of a flexible axis (docs/quiet_law.md "A flexible axis"): its
    five numbers > 0 and the optional damping ratios > 0; ``margin`` is derived from them and
    must agree (1e-6)."""
    sub = entry.obj("resonance", default=None)
    if sub is None:
        return None
    known_keys(sub, (*ResonanceMargin.KEYS, *ResonanceMargin.DAMPING_KEYS, "margin"))
    value = ResonanceMargin(
        **{key: sub.number(key, POSITIVE) for key in ResonanceMargin.KEYS},
        **{key: sub.number(key, POSITIVE, default=None) for key in ResonanceMargin.DAMPING_KEYS},
    )
    if "margin" in sub:
        margin = sub.number("margin")
        rule = f"= 1 - loop_bandwidth_hz/(share*f_ar_hz) = {value.margin:.6g}"
        sub.require(abs(margin - value.margin) <= 1e-6, "margin", margin, rule)
    return value


def _velocity_observer(entry: Fields) -> VelocityObserver | None:
    """The optional ``velocity_observer`` (docs/method.md §9.15): every key of
    :class:`VelocityObserver`, ``bandwidth_hz``, ``J``, ``B`` and ``s_error`` > 0 (the error
    bound widens the band the law claims, so a file cannot shrink it to 0)."""
    sub = entry.obj("velocity_observer", default=None)
    if sub is None:
        return None
    known_keys(sub, (*VelocityObserver.KEYS, "u_limit"))
    positive = ("bandwidth_hz", "J", "B", "s_error")
    values = {
        key: sub.number(key, POSITIVE if key in positive else None) for key in VelocityObserver.KEYS
    }
    values["u_limit"] = sub.number("u_limit", POSITIVE, nullable=True)
    return VelocityObserver(**values)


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


def _slope(entry: Fields, b_min: float, j_max: float, k_s_gain: float) -> float:
    """c > 0, and ``c·J_max < B_min + k·K`` over the file's own box when it has one."""
    c = entry.number("c", POSITIVE)
    if math.isfinite(b_min) and math.isfinite(j_max):
        # A slope no design could have produced (hand-edited or tampered).
        bound = (b_min + k_s_gain) / j_max
        if k_s_gain == 0:
            rule = f"< B_min/J_max={bound:.6g} (Eq. 15: c < B/J)"
        else:
            rule = f"< (B_min + k*s_gain)/J_max={bound:.6g} (Eq. 15: c < (B + k K)/J)"
        entry.require(c < bound, "c", c, rule)
    return c


def _boundary_layer(entry: Fields) -> BoundaryLayer:
    """``phi > 0``, ``slope >= 0``, ``0 < rho < 1``."""
    sub = entry.obj("boundary_layer")
    layer = BoundaryLayer(
        phi=sub.number("phi", POSITIVE),
        slope=sub.number("slope", NONNEGATIVE),
        rho=sub.number("rho", POSITIVE),
    )
    sub.require(layer.rho < 1.0, "rho", layer.rho, "< 1")
    return layer


def _load_estimate(entry: Fields) -> LoadEstimate:
    """``ki >= 0``, ``w_min <= w0 <= w_max``, ``resolution >= 0``."""
    sub = entry.obj("load_estimate")
    estimate = LoadEstimate(
        ki=sub.number("ki", NONNEGATIVE),
        w_min=sub.number("w_min"),
        w_max=sub.number("w_max"),
        w0=sub.number("w0"),
        resolution=sub.number("resolution", NONNEGATIVE, default=0.0),
    )
    low, high = estimate.w_min, estimate.w_max
    sub.require(high >= low, "w_max", high, f">= w_min={low}")
    sub.require(low <= estimate.w0 <= high, "w0", estimate.w0, f"in [w_min, w_max]=[{low}, {high}]")
    return estimate


def _band_rates(entry: Fields) -> BandRates | None:
    """The optional recorded rates: ``dqd_max, ddqd_max, e_max >= 0`` and the move names."""
    sub = entry.obj("band_rates", default=None)
    if sub is None:
        return None
    return BandRates(
        dqd_max=sub.number("dqd_max", NONNEGATIVE),
        ddqd_max=sub.number("ddqd_max", NONNEGATIVE),
        e_max=sub.number("e_max", NONNEGATIVE),
        trajectories=sub.strings("trajectories", default=()),
    )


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
