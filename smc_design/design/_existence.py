"""The existence condition, Eq. 15: its sufficient inequalities, their margins and its terms.

With ``e = q - q_d``, ``s = c*e + de/dt``, the axis model ``J q'' + B q' + F = k u`` and the
law of Eq. 13 plus the term in s, ``u_s = -K·s``, ``s·ṡ`` splits into five terms, and each is
made negative on its own for every J, B of a box and every F of the disturbance envelope
(docs/method.md §8.2-§8.4, §8.10):

* ``c < (B + k·K)/J`` (``c < B/J`` without the term in s);
* ``phi_alpha < c(J·c - B)/k`` when ``s·e > 0``, ``> c(J·c - B)/k`` when ``s·e < 0``;
* ``phi_beta < B/k`` when ``s·dq_d > 0``, ``> B/k`` when ``s·dq_d < 0``;
* ``phi_gamma < J/k`` when ``s·ddq_d > 0``, ``> J/k`` when ``s·ddq_d < 0``;
* ``phi_f < F_min/k`` when ``s > 0``, ``> F_max/k`` when ``s < 0``.

The margin of an inequality is its slack relative to the bound: ``(bound - value)/|bound|`` for
"<" and ``(value - bound)/|bound|`` for ">" (§8.6).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from smcid.smc_design.design._gains import AxisGains

#: Slack is scaled up by this factor so that float rounding never leaves an achieved margin a
#: few ulps below the required one.
ROUNDING_GUARD = 1.0 + 1e-9


@dataclass(frozen=True)
class TermBounds:
    """Worst-case bounds of Eq. 15's inequalities over a J/B box, in the units of the gains.

    Each pair is (bound of the ``pos`` branch, bound of the ``neg`` branch): the ``pos`` value
    must lie below its bound, the ``neg`` value above its bound.

    Attributes
    ----------
    c : float
        ``(B_min + k·K)/J_max``, 1/s: the slope must stay below it (``B_min/J_max`` for K = 0).
    alpha : (float, float)
        ``c(J_min·c - B_max)/k`` and ``c(J_max·c - B_min)/k``, V/rad (V/m).
    beta : (float, float)
        ``B_min/k`` and ``B_max/k``, V·s/rad (V·s/m).
    gamma : (float, float)
        ``J_min/k`` and ``J_max/k``, V·s²/rad (V·s²/m).
    """

    c: float
    alpha: tuple[float, float]
    beta: tuple[float, float]
    gamma: tuple[float, float]


def term_bounds(
    c: float,
    k: float,
    J_range: tuple[float, float],
    B_range: tuple[float, float],
    *,
    s_gain: float = 0.0,
) -> TermBounds:
    """The bounds of Eq. 15's c, alpha, beta and gamma inequalities over a J/B box.

    Parameters
    ----------
    c : float
        Switching-line slope, 1/s.
    k : float
        Input gain (force units per V).
    J_range, B_range : (float, float)
        (min, max) of the inertia (kg·m² or kg) and the damping (N·m·s/rad or N·s/m).
    s_gain : float
        K of the term ``-K·s``, V per rad/s (m/s); it adds ``k·K`` to the damping of the s² term.

    Returns
    -------
    TermBounds
        The worst-case bounds of the c, alpha, beta and gamma inequalities over the box, in the
        units of the gains.
    """
    (j_min, j_max), (b_min, b_max) = J_range, B_range
    return TermBounds(
        c=(b_min + k * s_gain) / j_max,
        alpha=(c * (j_min * c - b_max) / k, c * (j_max * c - b_min) / k),
        beta=(b_min / k, b_max / k),
        gamma=(j_min / k, j_max / k),
    )


def below(bound: float, margin: float) -> float:
    """The value ``margin`` (relative) below ``bound``: a "<" inequality with that margin."""
    return bound - margin * ROUNDING_GUARD * abs(bound)


def above(bound: float, margin: float) -> float:
    """The value ``margin`` (relative) above ``bound``: a ">" inequality with that margin."""
    return bound + margin * ROUNDING_GUARD * abs(bound)


def relative_margin(bound: float, value: float, direction: str) -> float | None:
    """Slack of ``value < bound`` (direction "<") or ``value > bound`` (">") over ``|bound|``.

    None where the bound is 0 (no relative measure); negative when the inequality fails.
    """
    slack = bound - value if direction == "<" else value - bound
    return None if bound == 0 else slack / abs(bound)


@dataclass(frozen=True)
class ExistenceTerms:
    """The five terms of Eq. 15 times J (``J·s·ṡ`` split by term); each negative is sufficient.

    ``c`` is the s² term ``s²(c·J - B - k·K)`` with the term in s (docs/method.md §8.10).

    Units of k·u times those of s (N·m·rad/s, or V·rad/s per unit input). Arrays broadcast
    from the arguments of :func:`existence_terms`.

    Attributes
    ----------
    c, alpha, f, beta, gamma : numpy.ndarray
        The s² term, and the terms of the gains phi_alpha (in e), phi_f (the disturbance),
        phi_beta (in dq_d) and phi_gamma (in ddq_d).
    """

    c: np.ndarray
    alpha: np.ndarray
    f: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray

    def items(self) -> tuple[tuple[str, np.ndarray], ...]:
        """(name, term) pairs in Eq. 15's order."""
        return tuple((f.name, getattr(self, f.name)) for f in fields(self))

    def total(self) -> np.ndarray:
        """``J·s·ṡ``: the sum of the five terms."""
        return self.c + self.alpha + self.f + self.beta + self.gamma


def existence_terms(
    gains: AxisGains,
    *,
    J: Any,
    B: Any,
    e: Any,
    de: Any,
    dqd: Any,
    ddqd: Any,
    F: Any,
    M1: Any = None,
) -> ExistenceTerms:
    """The five terms of Eq. 15 under the designed law of one axis (Eq. 13-14 and ``-K·s``).

    Parameters
    ----------
    gains : AxisGains
        The designed gains of the axis.
    J, B : array_like
        Inertia and damping of the plant (units of the gains' model).
    e, de : array_like
        Position error (rad or m) and its rate (rad/s or m/s).
    dqd, ddqd : array_like
        Desired velocity and acceleration.
    F : array_like
        Disturbance of Eq. 6 (units of k·u).
    M1 : array_like, optional
        Overrides the Eq. 14 constant (e.g. to test M1d); by default M1L when ``s·e > 0`` and
        M1S otherwise. All arguments broadcast together.

    Returns
    -------
    ExistenceTerms
        The terms ``c``, ``alpha``, ``f``, ``beta`` and ``gamma`` of ``J·s·ṡ``, broadcast
        together; each negative is sufficient for the existence condition.
    """
    J, B = np.asarray(J, dtype=float), np.asarray(B, dtype=float)
    e, de = np.asarray(e, dtype=float), np.asarray(de, dtype=float)
    dqd, ddqd, F = (np.asarray(x, dtype=float) for x in (dqd, ddqd, F))
    c, k = gains.c, gains.k
    s = c * e + de
    pos = s > 0
    phi_alpha = np.where(s * e > 0, gains.alpha.pos, gains.alpha.neg)
    phi_beta = np.where(s * dqd > 0, gains.beta.pos, gains.beta.neg)
    phi_gamma = np.where(s * ddqd > 0, gains.gamma.pos, gains.gamma.neg)
    if M1 is None:
        large = np.where(pos, gains.M1L.pos, gains.M1L.neg)
        small = np.where(pos, gains.M1S.pos, gains.M1S.neg)
        M1 = np.where(s * e > 0, large, small)
    phi_f = M1 + np.where(pos, gains.M2.pos, gains.M2.neg) * np.abs(e)
    return ExistenceTerms(
        c=s * s * (c * J - B - k * gains.s_gain),
        alpha=s * e * (B * c - c * c * J + k * phi_alpha),
        f=s * (k * phi_f - F),
        beta=s * dqd * (k * phi_beta - B),
        gamma=s * ddqd * (k * phi_gamma - J),
    )
