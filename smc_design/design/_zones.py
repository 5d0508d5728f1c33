"""The dead zones of Eq. 16 and Fig. 18 and what the other axes' relays excite in them.

Both zones are centred on the envelope's at-rest part (docs/method.md §9.5-§9.7): M1d holds it
with the full margin, the continuous zone's ML with the inner slack, DL holds ML's sampled limit
cycle and what the other axes' inner relays excite through the coupling, DH puts the ramp to MH
at ``layer_gain`` of the sampled-data stable gain, and the discrete zone's width D holds one
sample of its relay. ``smc-deadzone`` runs the discrete zone; the continuous one is the ``smc``
law of designs made before the boundary layer, and its width enters the hierarchy threshold.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from smcid.smc_design.design import _sampled as sampled
from smcid.smc_design.design._envelope import AxisEnvelope
from smcid.smc_design.design._existence import ROUNDING_GUARD
from smcid.smc_design.design._gains import Branches, ContinuousDeadZone
from smcid.smc_design.design._options import DesignOptions

#: DL (and D) are this many times the relay excursion they must hold, so the cycle stays inside.
RELAY_CONTAINMENT = 1.25


@dataclass(frozen=True)
class RelayCoupling:
    """The amplitude of s (rad/s or m/s) that the other axes' relays excite through M(q).

    ``inner``: from their continuous dead zones' inner relays (magnitude ML); DL holds it.
    ``zone``: from their discrete dead zones' relays (half their M1d jump); D holds it.

    Attributes
    ----------
    inner : float
        Amplitude of s the inner relays excite, rad/s (m/s).
    zone : float
        Amplitude of s the discrete dead zones' relays excite, rad/s (m/s).
    """

    inner: float = 0.0
    zone: float = 0.0


@dataclass(frozen=True)
class DeadZones:
    """The discrete zone's M1d and width D, and the continuous dead zone of Fig. 18."""

    M1d: Branches
    continuous: ContinuousDeadZone
    D: float


def dead_zones(
    k: float,
    c: float,
    envelope: AxisEnvelope,
    m1s: Branches,
    j_eff: float,
    b_range: tuple[float, float],
    options: DesignOptions,
    coupling: RelayCoupling,
) -> DeadZones:
    """M1d, the continuous dead zone and the zone width D (docs/method.md §9.6, §9.7).

    Both zones are centred on the at-rest load. M1d holds it with the full margin (phi_f's
    slack rule); ML with the inner slack, because beyond DL the ramp rises to MH, which keeps
    the full margin, and a load nearer ML's branch switches less. DL holds ML's own sampled
    limit cycle; between DL and DH the magnitude acts as a proportional gain on s, kept at
    ``layer_gain`` of the sampled-data stability limit. D holds one sample of the zone relay.
    """
    center = 0.5 * (envelope.F_rest_min + envelope.F_rest_max) / k
    m1d, ml = rest_relays(k, envelope, options)
    mh = max(center - m1s.pos, m1s.neg - center, ml)
    norm = math.sqrt(c * c + 1.0)
    own_relay = sampled.relay_amplitude(k, j_eff, b_range, options.ts_s) * ml
    dl = RELAY_CONTAINMENT * (own_relay + coupling.inner) / norm
    gain = options.layer_gain * sampled.stable_gain_limit(k, j_eff, b_range, options.ts_s)
    dh = dl + (mh - ml) / (gain * norm)
    zone_excursion = k * (m1d.neg - m1d.pos) * options.ts_s / j_eff
    width = max(dh, RELAY_CONTAINMENT * (zone_excursion + coupling.zone) / norm)
    return DeadZones(
        M1d=m1d, continuous=ContinuousDeadZone(MH=mh, ML=ml, DH=dh, DL=dl, center=center), D=width
    )


def rest_relays(k: float, envelope: AxisEnvelope, options: DesignOptions) -> tuple[Branches, float]:
    """M1d (the discrete zone's pair, V) and ML (the continuous zone's inner magnitude, V).

    M1d holds the at-rest part with the full margin (phi_f's slack rule), ML its half-range
    with the inner slack (docs/method.md §9.6, §9.7).
    """
    rest_lo, rest_hi = envelope.F_rest_min, envelope.F_rest_max
    rest_ref = max(abs(rest_lo), abs(rest_hi)) / k
    m1d = outside(rest_lo / k, rest_hi / k, options.margin, rest_ref)
    ml = 0.5 * (rest_hi - rest_lo) / k + options.ml_margin * rest_ref
    return m1d, ml


def dead_zone_warnings(name: str, steady_error: float, options: DesignOptions) -> tuple[str, ...]:
    """A warning when the dead zone allows a steady error above ``allowable_error``."""
    allowed = options.allowable_error
    if allowed is None or steady_error <= allowed:
        return ()
    return (
        f"{name}: the dead zone allows a steady error up to {steady_error:.3g} "
        f"> allowable_error={allowed:g} (sampled-data limit at ts={options.ts_s:g} s)",
    )


def relay_couplings(
    envelopes: Sequence[AxisEnvelope],
    levels: Sequence[tuple[Branches, float]],
    options: Sequence[DesignOptions],
) -> list[RelayCoupling]:
    """What every axis' at-rest relays (M1d, ML) excite on each other axis (half a sample)."""
    n = len(levels)
    inner = [ml for _, ml in levels]
    zone = [0.5 * (m1d.neg - m1d.pos) for m1d, _ in levels]
    couplings = []
    for i, env in enumerate(envelopes):
        row = env.input_coupling
        if row is None or len(row) != n:
            couplings.append(RelayCoupling())
            continue
        ts_s = options[i].ts_s
        excited = [
            0.5 * ts_s * sum(row[j] * level[j] for j in range(n) if j != i)
            for level in (inner, zone)
        ]
        couplings.append(RelayCoupling(*excited))
    return couplings


def outside(low: float, high: float, margin: float, reference: float) -> Branches:
    """A switching pair below ``low`` and above ``high`` by ``margin`` of ``reference``."""
    slack = margin * ROUNDING_GUARD * reference
    return Branches(pos=low - slack, neg=high + slack)
