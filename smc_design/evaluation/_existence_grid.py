"""The discrete existence condition over a dense grid of states (docs/method.md §9.2, §10.6).

A simulation visits the states its moves and disturbances lead to; the grid visits every
state of a box around the switching line, for every corner of what the design holds over.
Per axis and law variant, one sample of the held law is mapped exactly (ZOH) from each

* state ``(e, s)``: e on a linear grid over ``[-e_max, e_max]``, s on a geometric grid from the
  sampled band to ``s_max`` (dense near the band, where a sample is most likely to overshoot),
  both signs;
* plant: J and B at the four corners of the design box (``J_design_range`` x ``B_range``);
* disturbance: F at both ends of the plant's ``[F_min, F_max]`` (the extremes of Eq. 15's F term);
* reference: desired velocity and acceleration at every combination of ``{-qd_max, 0,
  qd_max}`` and ``{-qdd_max, 0, qdd_max}`` (the desired acceleration held over the sample);

through ``J q'' + B q' + F = k u`` with u saturated at ``u_max``::

    a = exp(-B Ts/J),  v_ss = (k u - F)/B,
    q' -> v_ss + (q' - v_ss) a,   q -> q + v_ss Ts + (q' - v_ss)(J/B)(1 - a)

and counted as a violation where ``|s[0]|`` exceeds the band the law claims
(:func:`~smcid.smc_design.control._smc.claimed_band`: the sampled band of the relay laws, at least
the layer's width for the boundary-layer law) and ``|s[1]| >= |s[0]|``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid.smc_design.control._smc import SlidingModeController, claimed_band
from smcid.smc_design.design._gains import AxisGains, GainDesign
from smcid.smc_design.plant._description import PlantAxis

#: The law variants the grid checks by default: Eq. 13-14 as designed (what Eq. 15 speaks
#: about) and the recommended continuous dead zone.
GRID_VARIANTS = ("smc-plain", "smc")


@dataclass(frozen=True)
class GridCheck:
    """The discrete existence condition of one axis and law over the grid.

    Attributes
    ----------
    axis, variant : str
        Axis name and law variant.
    e_max, s_max : float
        The grid's half-widths in e (rad, m) and s (rad/s, m/s).
    band : float
        The band of ``|s|`` the law claims, outside which a sample must decrease ``|s|``.
    n_states : int
        Grid states outside the band (each state times every plant, F and reference corner).
    n_violations : int
        Of those, the ones where one sample does not decrease ``|s|``.
    worst : dict or None
        The violation with the largest growth ``|s[1]| / |s[0]|``: its e, s, J, B, F, q̇_d,
        q̈_d and that ratio; None without violations.
    """

    axis: str
    variant: str
    e_max: float
    s_max: float
    band: float
    n_states: int
    n_violations: int
    worst: dict[str, float] | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (keys as the attributes)."""
        return {
            "axis": self.axis,
            "variant": self.variant,
            "e_max": float(self.e_max),
            "s_max": float(self.s_max),
            "band": float(self.band),
            "n_states": int(self.n_states),
            "n_violations": int(self.n_violations),
            "worst": self.worst,
        }


def existence_grid(
    gains: GainDesign,
    plant_axes: Sequence[PlantAxis],
    *,
    e_max: Sequence[float],
    s_max: Sequence[float],
    n_points: int = 41,
    variants: Sequence[str] = GRID_VARIANTS,
) -> tuple[GridCheck, ...]:
    """Check the discrete existence condition of every axis over its grid (module notes).

    Parameters
    ----------
    gains : GainDesign
        The design; each axis with its identified k, c, band, box and envelope.
    plant_axes : sequence of PlantAxis
        The described axes, in the gains' order (rates, drive limit).
    e_max, s_max : sequence of float
        Per axis, the grid's half-widths in e (rad, m) and s (rad/s, m/s).
    n_points : int
        Points of the e grid and of each sign of the s grid.
    variants : sequence of str
        Law variants to check (``"smc-plain"``, ``"smc-deadzone"``, ``"smc"``).

    Returns
    -------
    tuple of GridCheck
        Per axis, then per variant.
    """
    checks = []
    for axis, plant_axis, e_half, s_half in zip(gains.axes, plant_axes, e_max, s_max, strict=True):
        states = _GridStates.of(axis, plant_axis, float(e_half), float(s_half), n_points)
        for variant in variants:
            checks.append(states.check(GainDesign((axis,), gains.margin), variant))
    return tuple(checks)


@dataclass(frozen=True, eq=False)
class _GridStates:
    """Every combination of state, plant corner, F end and reference corner, flattened."""

    axis: AxisGains
    u_max: float
    e_max: float
    s_max: float
    columns: dict[str, np.ndarray]

    @classmethod
    def of(
        cls, axis: AxisGains, plant_axis: PlantAxis, e_max: float, s_max: float, n_points: int
    ) -> _GridStates:
        band = axis.sampled_band
        e = np.linspace(-e_max, e_max, n_points)
        top = max(s_max, 2.0 * band)
        magnitude = np.geomspace(band * (1.0 + 1e-6), top, n_points)
        s = np.concatenate([-magnitude[::-1], magnitude])
        corners = {
            "J": axis.J_design_range,
            "B": axis.B_range,
            # The plant's range, not the design's: gains validated on another plant than
            # their own meet that plant's disturbance.
            "F": (plant_axis.F_min, plant_axis.F_max),
            "dqd": (-plant_axis.qd_max, 0.0, plant_axis.qd_max),
            "ddqd": (-plant_axis.qdd_max, 0.0, plant_axis.qdd_max),
        }
        axes = [e, s, *(np.asarray(v, dtype=float) for v in corners.values())]
        grids = np.meshgrid(*axes, indexing="ij")
        columns = dict(zip(("e", "s", *corners), (g.ravel() for g in grids), strict=True))
        u_max = np.inf if plant_axis.u_max is None else plant_axis.u_max
        return cls(axis, float(u_max), e_max, s_max, columns)

    def check(self, gains: GainDesign, variant: str) -> GridCheck:
        col, axis = self.columns, self.axis
        e, s0 = col["e"], col["s"]
        de = s0 - axis.c * e
        law = SlidingModeController(gains, variant=variant, hierarchy=False)
        law.reset(e.size)
        u = law(0.0, e[:, None], (col["dqd"] + de)[:, None], 0.0 * e[:, None],
                col["dqd"][:, None], col["ddqd"][:, None])[:, 0]  # fmt: skip
        u = np.clip(u, -self.u_max, self.u_max)
        s1 = _one_sample(axis, e, de, u, col)
        a0, a1 = np.abs(s0), np.abs(s1)
        # Each law is held to the band it claims: the boundary layer's is at least phi.
        band = claimed_band(gains, variant)[0]
        outside = a0 > band
        bad = outside & (a1 >= a0)
        worst = None
        if np.any(bad):
            index = int(np.argmax(np.where(bad, a1 / a0, -np.inf)))
            worst = {key: float(values[index]) for key, values in col.items()}
            worst["growth"] = float(a1[index] / a0[index])
        return GridCheck(
            axis=axis.name,
            variant=variant,
            e_max=self.e_max,
            s_max=self.s_max,
            band=float(band),
            n_states=int(np.count_nonzero(outside)),
            n_violations=int(np.count_nonzero(bad)),
            worst=worst,
        )


def _one_sample(
    axis: AxisGains, e: np.ndarray, de: np.ndarray, u: np.ndarray, col: dict[str, np.ndarray]
) -> np.ndarray:
    """s after one held sample, exactly, with the reference at 0 and its rates ``col``'s."""
    J, B, F, dqd, ddqd = col["J"], col["B"], col["F"], col["dqd"], col["ddqd"]
    ts = axis.ts_s
    decay = np.exp(-B * ts / J)
    v0 = dqd + de
    v_ss = (axis.k * u - F) / B
    v1 = v_ss + (v0 - v_ss) * decay
    q1 = e + v_ss * ts + (v0 - v_ss) * (J / B) * (1.0 - decay)
    qd1 = dqd * ts + 0.5 * ddqd * ts**2
    dqd1 = dqd + ddqd * ts
    return axis.c * (q1 - qd1) + (v1 - dqd1)
