"""Does a model leave structure in its force residual beyond the measurement's noise?

The residual of an inverse-model force prediction is not white even for the true model: the
position noise (encoder quantization, step ``d``, variance ``d²/12``; electrical noise) reaches it
twice differentiated, so it is blue, and a drive's force disturbance is whatever colour it has. A
test of its autocorrelation against a white band therefore fails correct models, and a band
widened to pass them stops catching real errors (docs/identification.md, "compare").

This test asks instead in which *directions* the residual has structure that a model error would
put there: the residual ``r`` is regressed on the signals each model error adds to it (the
filtered acceleration for an inertia error, the filtered velocity and Coulomb indicators of each
direction for a viscous or Coulomb error or a missing asymmetry, a Stribeck shape of each
direction for a missing dip, the force's derivative for a delay or an unmodelled pole) and each
coefficient is an estimate of that error in the model's own units. Its standard error comes from
a heteroscedasticity-and-autocorrelation-consistent covariance (Newey & West 1987, Bartlett
weights over :data:`HAC_LAGS` rows): the noise colour is taken from the residual itself, whatever
it is, so a blue (or red) noise neither fails a correct model nor excuses a wrong one.

A term fails only when it is both **significant** (``|estimate| > Z_FAIL · stderr``) and
**material** (``|estimate| >`` its tolerance, :data:`TOLERANCES`): a long clean log does not fail
a 0.5 % inertia error, and a short noisy one does not fail a correct model by chance.

References
----------
W. K. Newey, K. D. West, "A simple, positive semi-definite, heteroskedasticity and autocorrelation
consistent covariance matrix", Econometrica 55 (1987) 703-708.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Bartlett lags of the HAC covariance, in decimated rows (the band's Nyquist rate).
HAC_LAGS = 25
#: A term is significant beyond this many standard errors (two-sided 0.27 %).
Z_FAIL = 3.0
#: Materiality: a term fails only past this share of the model's own value of it.
TOLERANCES = {
    "J": 0.02,  # inertia: 2 % of J
    "viscous": 0.05,  # each direction's Fv: 5 % of it
    "coulomb": 0.05,  # each direction's Coulomb level: 5 % of it
    "stribeck": 0.25,  # a Stribeck rise: 25 % of the direction's Coulomb level
}
#: ... and past this share of the force's RMS (the floor where a model term is 0).
FORCE_FLOOR = 0.005
#: Delay (or the time constant of an unmodelled pole): material from this many samples.
DELAY_SAMPLES = 1.5
#: Stribeck velocities tried, as quantiles of the moving rows' |q'|.
STRIBECK_QUANTILES = (0.05, 0.15, 0.35)
#: A direction's terms are tested only where it holds this share of the moving samples.
MIN_DIRECTION_SHARE = 0.05
#: A term is tested only when at least this share of its column's norm is left after
#: projecting it on the terms before it (else the log cannot tell it from them).
SEPARABLE = 0.1


@dataclass(frozen=True)
class TermTest:
    """One direction of the residual: the model error it estimates and the verdict.

    Attributes
    ----------
    name : str
        ``"J"``, ``"Fv_pos"``, ``"Fv_neg"``, ``"Fc_pos"``, ``"Fc_neg"``, ``"stribeck_pos"``,
        ``"stribeck_neg"`` or ``"delay_s"``.
    estimate : float
        The model error along it (truth minus model), in the parameter's unit (s for the delay).
    stderr : float
        Its HAC standard error, same unit.
    tolerance : float
        Materiality threshold, same unit.
    """

    name: str
    estimate: float
    stderr: float
    tolerance: float

    @property
    def tested(self) -> bool:
        """The log supports the term (its direction moves enough): a finite standard error."""
        return math.isfinite(self.stderr)

    @property
    def significant(self) -> bool:
        """``|estimate| > Z_FAIL · stderr``."""
        return self.tested and abs(self.estimate) > Z_FAIL * self.stderr

    @property
    def material(self) -> bool:
        """``|estimate| > tolerance``."""
        return abs(self.estimate) > self.tolerance

    @property
    def fails(self) -> bool:
        """Both significant and material."""
        return self.significant and self.material

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "tested": self.tested,
            "estimate": _finite(self.estimate) if self.tested else None,
            "stderr": _finite(self.stderr),
            "tolerance": _finite(self.tolerance),
            "significant": self.significant,
            "material": self.material,
        }


@dataclass(frozen=True)
class AdequacyTest:
    """The directed residual test of one model on one log.

    Attributes
    ----------
    terms : tuple of TermTest
    stribeck_velocity : float
        The Stribeck velocity of the reported Stribeck terms (the tried one that fits best),
        rad/s or m/s.
    n_rows : int
        Decimated rows the test used.
    """

    terms: tuple[TermTest, ...]
    stribeck_velocity: float
    n_rows: int

    @property
    def failed_terms(self) -> tuple[str, ...]:
        """Names of the terms that are significant and material."""
        return tuple(t.name for t in self.terms if t.fails)

    @property
    def passed(self) -> bool:
        """No term fails."""
        return not self.failed_terms

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict: ``{"passed", "failed_terms", "z", "stribeck_velocity", "n_rows",
        "terms": {name: {...}}}``."""
        return {
            "passed": self.passed,
            "failed_terms": list(self.failed_terms),
            "z": Z_FAIL,
            "stribeck_velocity": _finite(self.stribeck_velocity),
            "n_rows": int(self.n_rows),
            "terms": {t.name: t.to_dict() for t in self.terms},
        }


def directions(
    acceleration: np.ndarray,
    velocity: np.ndarray,
    moving: np.ndarray,
    *,
    J: float,
    slopes: tuple[float, float],
    fs_hz: float,
) -> tuple[dict[str, np.ndarray], dict[float, tuple[np.ndarray, np.ndarray]]]:
    """The sample-rate signals each model error adds to the residual (before the low-pass).

    Parameters
    ----------
    acceleration, velocity : numpy.ndarray
        The smoothed q'' and q' (rad/s², rad/s; m/s², m/s) at the samples.
    moving : numpy.ndarray of bool
        Samples where the axis slides (at rest friction balances any error).
    J : float
        The model's inertia.
    slopes : (float, float)
        The model's viscous slopes Fv+ and Fv-.
    fs_hz : float
        Sampling rate, Hz.

    Returns
    -------
    (dict, dict)
        The base directions by term name, and per tried Stribeck velocity the two Stribeck
        shapes (+ and - direction).
    """
    pos = moving & (velocity > 0)
    neg = moving & (velocity < 0)
    # A direction the axis hardly moves in (noise around a stop) says nothing of its terms.
    n_moving = max(int(np.count_nonzero(moving)), 1)
    if np.count_nonzero(pos) < MIN_DIRECTION_SHARE * n_moving:
        pos = np.zeros_like(pos)
    if np.count_nonzero(neg) < MIN_DIRECTION_SHARE * n_moving:
        neg = np.zeros_like(neg)
    smooth_force = J * acceleration + np.where(velocity > 0, slopes[0], slopes[1]) * velocity
    # In the order the separability check admits them (a later term that the log cannot tell
    # from earlier ones is not tested, rather than blamed for their sum).
    base = {
        "J": np.where(moving, acceleration, 0.0),
        "Fc_pos": pos.astype(float),
        "Fc_neg": -neg.astype(float),
        "Fv_pos": np.where(pos, velocity, 0.0),
        "Fv_neg": np.where(neg, velocity, 0.0),
        # A force that acts tau after it is logged, f(t) = p(t + tau) = p + tau p', leaves tau p'
        # in the measured-minus-predicted residual: the coefficient is tau (s). p is the
        # model's smooth force J q'' + Fv q' (not the logged force, in which a closed loop
        # reacts to a drive disturbance; not the friction levels, whose steps at a reversal
        # the low-passed velocity places only to within the filter's resolution).
        "delay_s": np.where(moving, np.gradient(smooth_force) * fs_hz, 0.0),
    }
    speeds = np.abs(velocity[pos | neg])
    shapes: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    if speeds.size:
        median = float(np.median(speeds))
        for quantile in STRIBECK_QUANTILES:
            vs = float(np.quantile(speeds, quantile))
            # A dip the log explores: well below its typical speed, with samples inside it
            # (at one constant speed a Stribeck shape is just another Coulomb level).
            explored = np.mean(speeds < 2.0 * vs) >= MIN_DIRECTION_SHARE
            if 0 < vs <= 0.5 * median and explored and vs not in shapes:
                shape = np.exp(-((velocity / vs) ** 2))
                shapes[vs] = (np.where(pos, shape, 0.0), np.where(neg, -shape, 0.0))
    return base, shapes


def adequacy_test(
    residual: np.ndarray,
    base: dict[str, np.ndarray],
    shapes: dict[float, tuple[np.ndarray, np.ndarray]],
    tolerances: dict[str, float],
) -> AdequacyTest:
    """Regress the residual on the (filtered, decimated) directions and judge each term.

    Parameters
    ----------
    residual : numpy.ndarray
        Measured minus predicted force on the decimated rows, shape (n,).
    base, shapes : dict
        :func:`directions`' columns, filtered and decimated like the residual.
    tolerances : dict
        Materiality of each term (its unit), keys of ``base`` plus ``"stribeck_pos"``,
        ``"stribeck_neg"``.
    """
    names = list(base)
    x = np.column_stack([base[name] for name in names])
    best: tuple[float, float, np.ndarray, np.ndarray] | None = None
    for vs, (shape_pos, shape_neg) in shapes.items():
        beta, cov = _hac_fit(np.column_stack([x, shape_pos, shape_neg]), residual)
        t = np.abs(beta[-2:]) / np.sqrt(np.maximum(np.diag(cov)[-2:], 1e-300))
        score = float(np.max(t))
        if best is None or score > best[0]:
            best = (score, vs, beta, cov)
    if best is None:
        beta, cov = _hac_fit(x, residual)
        vs = math.nan
        all_names = names
    else:
        _, vs, beta, cov = best
        all_names = [*names, "stribeck_pos", "stribeck_neg"]
    stderr = np.sqrt(np.maximum(np.diag(cov), 0.0))
    terms = tuple(
        TermTest(name, float(beta[i]), float(stderr[i]), float(tolerances[name]))
        for i, name in enumerate(all_names)
    )
    return AdequacyTest(terms=terms, stribeck_velocity=vs, n_rows=int(residual.size))


def _hac_fit(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares coefficients and their Newey-West covariance (Bartlett, HAC_LAGS)."""
    keep = _separable(x)
    beta = np.zeros(x.shape[1])
    cov = np.full((x.shape[1], x.shape[1]), np.inf)
    if not np.any(keep):
        return beta, cov
    xk = x[:, keep]
    scale = np.sqrt(np.sum(xk * xk, axis=0))
    xs = xk / scale
    solution, *_ = np.linalg.lstsq(xs, y, rcond=None)
    e = y - xs @ solution
    score = xs * e[:, None]
    meat = score.T @ score
    for lag in range(1, min(HAC_LAGS, y.size - 1) + 1):
        weight = 1.0 - lag / (HAC_LAGS + 1.0)
        gamma = score[lag:].T @ score[:-lag]
        meat += weight * (gamma + gamma.T)
    bread = np.linalg.pinv(xs.T @ xs)
    cov_s = bread @ meat @ bread
    beta[keep] = solution / scale
    sub = cov_s / np.outer(scale, scale)
    cov[np.ix_(keep, keep)] = sub
    return beta, cov


def _separable(x: np.ndarray) -> np.ndarray:
    """Columns, in order, that keep :data:`SEPARABLE` of their norm after projection on the
    columns kept before them (nonzero ones only)."""
    keep = np.zeros(x.shape[1], dtype=bool)
    basis = np.empty((x.shape[0], 0))
    for j in range(x.shape[1]):
        column = x[:, j]
        norm = float(np.linalg.norm(column))
        if norm == 0.0:
            continue
        rest = column - basis @ (basis.T @ column)
        left = float(np.linalg.norm(rest))
        if left >= SEPARABLE * norm:
            keep[j] = True
            basis = np.column_stack([basis, rest / left])
    return keep


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None
