"""Reading gains.json (schema ``smcid.gains/1``) back into a :class:`GainDesign`.

:meth:`GainDesign.to_dict` writes the file; this module validates what comes back. Beyond
types and finiteness it rejects what no design can produce and the law would run as nonsense:
branches in the wrong order (Eq. 15 puts every ``pos`` branch below its bound and the ``neg``
one above it), ``k, c, eps, ts_s <= 0``, negative widths or gains, inverted ranges, a slope
outside the file's own box (``c·J_max >= B_min + k·K``), and a boundary layer or load estimate
that could not run (``phi <= 0``, a start value outside the clamp, ...). Every message names
the file, the axis and the key, and echoes the value.

**Which law.** ``"smc_law": "boundary-layer"`` requires every axis to carry
``boundary_layer`` and ``load_estimate``, and ``smc`` runs that law (docs/method.md §9.9). A file
without ``"smc_law"`` (one written before the layer existed), or with
``"continuous-dead-zone"``, is read as its own design: any layer keys in it are ignored and
``smc`` runs the continuous dead zone of Fig. 18, as it did when the file was written;
:attr:`GainDesign.law_notice` says so, for a warning. The term in s (``"s_gain"``, 0 when
absent) and the recorded rates (``"band_rates"``) are read in either case.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from identify.parameters import ParameterEstimate
from smc_design.design.gains import (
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
from smcid_common.jsonio import NONNEGATIVE, POSITIVE, Fields, read_axes, read_document, read_json

#: Defaults of keys that older files may lack.
DEFAULT_MARGIN = 0.1
DEFAULT_TS_S = 1e-3


def load_gains(path: str | Path) -> GainDesign:
    """Read and validate a gains.json file.

    Raises
    ------
    DataError
        Invalid JSON or content (see :func:`gains_from_dict`).
    OSError
        The file cannot be opened.
    """
    path = Path(path)
    return gains_from_dict(read_json(path), source=str(path))


def gains_from_dict(data: Any, *, source: str = "gains") -> GainDesign:
    """Build a :class:`GainDesign` from a parsed gains.json, validating schema and keys.

    Raises
    ------
    DataError
        Wrong schema or convention, a missing key or a value out of range (names ``source``,
        the axis and the key).
    """
    doc = read_document(data, schema=SCHEMA, source=source)
    convention = doc.data.get("convention")
    doc.require(convention == CONVENTION, "convention", convention, repr(CONVENTION))
    law = doc.string("smc_law", choices=LAWS, default=LAW_CONTINUOUS_DEAD_ZONE)
    axes = read_axes(doc, lambda entry: _axis_gains(entry, layered=law == LAW_BOUNDARY_LAYER))
    warnings = doc.strings("warnings", default=())
    margin = doc.number("margin", default=DEFAULT_MARGIN)
    return GainDesign(axes=axes, margin=margin, warnings=warnings)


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
