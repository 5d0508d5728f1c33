"""The Stribeck family's separable fit: vs by a one-dimensional search, the rest by least squares.

At a given Stribeck velocity vs the model is linear in its other parameters (J, B, dB, Fc,
offset and the rises S±), so the fit is separable (Golub & Pereyra 1973): the residual sum of
squares, minimised over the linear parameters, is a function of vs alone (the profile). It is
evaluated on a geometric grid of vs between the speeds the log holds (``FrictionColumns.
speed_range``), then refined by parabolic steps in ``log vs`` around the best grid point. The
rises are held >= 0 (Fs >= Fc): a rise that comes out negative is dropped from the fit (held at
its bound, Fs = Fc in that direction) and the fit refitted.

The standard errors of every parameter, vs included, are those of the fit linearised at the
optimum (the Gauss-Newton covariance ``sigma^2 (J^T J)^-1``, J the Jacobian): the least squares
on the linear columns plus the column ``d model / d vs``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ._friction_columns import FrictionColumns
from ._friction_families import FamilyFit, physical_violations
from ._leastsq import least_squares

#: Points of the geometric grid of vs.
GRID_POINTS = 7
#: Parabolic refinement steps after the grid.
REFINE_STEPS = 2
#: The grid spans the speeds the log holds: from the larger of this many zero-velocity
#: thresholds and the 5th percentile of |q'| ...
LOW_THRESHOLDS = 1.0
#: ... to this share of the 90th percentile (above it the shape is nearly flat over the data
#: and trades with Fc and the slopes).
HIGH_SHARE = 0.5
#: Below this ratio of the grid's ends the log does not resolve a Stribeck velocity.
MIN_SPAN = 4.0


def vs_grid(columns: FrictionColumns, threshold: float) -> np.ndarray | None:
    """The grid of vs (rad/s, m/s) searched, or None when the log's speeds span too little."""
    low, high = columns.speed_range()
    low = max(low, LOW_THRESHOLDS * threshold, 1e-300)
    high = HIGH_SHARE * high
    if not (math.isfinite(high) and high > MIN_SPAN * low):
        return None
    return np.geomspace(low, high, GRID_POINTS)


@dataclass(frozen=True)
class StribeckDesign:
    """The linear columns of the Stribeck family at one vs, on a set of rows.

    ``matrix`` is (rows, base columns + 2): the base family's columns, then e+ and e-.
    """

    vs: float
    matrix: np.ndarray


def design(
    base: Sequence[np.ndarray], index: np.ndarray, columns: FrictionColumns, vs: float
) -> StribeckDesign:
    """The Stribeck family's columns at vs on the rows ``index`` (grid rows), the base ones
    (given at those rows) first."""
    pos, neg = columns.stribeck(vs)
    return StribeckDesign(vs, np.column_stack([*base, pos[index], neg[index]]))


def nonnegative_rises(matrix: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least squares of ``target`` on ``matrix`` with its last two coefficients (the rises)
    >= 0: the coefficients (0 for a rise held at its bound) and which rises are free."""
    gram = _products(matrix, matrix)
    return nonnegative_rises_gram(gram, _products(matrix, target))


def nonnegative_rises_gram(gram: np.ndarray, moment: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`nonnegative_rises` from the normal equations ``gram theta = moment`` (columns
    scaled by the diagonal, so that the solve does not depend on the units)."""
    n_base = gram.shape[0] - 2
    scale = np.sqrt(np.diag(gram))
    scale[scale == 0] = 1.0
    normal = gram / np.outer(scale, scale)
    right = moment / scale
    free = np.ones(2, dtype=bool)
    while True:
        use = np.concatenate([np.ones(n_base, dtype=bool), free])
        theta = np.zeros(gram.shape[0])
        try:
            theta[use] = np.linalg.solve(normal[np.ix_(use, use)], right[use])
        except np.linalg.LinAlgError:
            theta[use] = np.linalg.lstsq(normal[np.ix_(use, use)], right[use], rcond=None)[0]
        theta /= scale
        rises = theta[n_base:]
        if not np.any(free & (rises < 0)):
            return theta, free
        worst = int(np.argmin(np.where(free, rises, np.inf)))
        free[worst] = False


def _products(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a^T b`` by einsum (no BLAS threads, see :mod:`smcid.identify._leastsq`)."""
    return np.einsum("ij,i...->j...", a, b)


def profile(design_: StribeckDesign, target: np.ndarray) -> float:
    """The residual sum of squares at this vs, rises held >= 0."""
    theta, _ = nonnegative_rises(design_.matrix, target)
    residual = target - design_.matrix @ theta
    return float(residual @ residual)


def fit_stribeck(
    base: Sequence[np.ndarray],
    base_names: Sequence[str],
    target: np.ndarray,
    index: np.ndarray,
    columns: FrictionColumns,
    threshold: float,
    axis: str,
) -> tuple[FamilyFit | None, dict]:
    """The Stribeck family fitted on the rows ``index`` (grid rows).

    Parameters
    ----------
    base : sequence of numpy.ndarray
        The asymmetric family's columns at the rows (J, B, Fc, offset, dB order of
        ``base_names``).
    target : numpy.ndarray
        The filtered force at the rows.
    index : numpy.ndarray
        The rows, as indices of the decimation grid.
    columns : FrictionColumns
        The log's nonlinear columns.
    threshold : float
        The zero-velocity threshold of the fit (rad/s, m/s).

    Returns
    -------
    FamilyFit or None
        None when the log's speeds do not resolve a Stribeck velocity.
    dict
        The search: ``{"grid": [...], "profile": [...], "vs": ..., "evaluated": [...]}``
        (the grid's residual sums of squares, the vs chosen and every vs evaluated; JSON-safe).
    """
    grid = vs_grid(columns, threshold)
    if grid is None:
        low, high = columns.speed_range()
        return None, {"note": f"the speeds in the log ({low:.3g} to {high:.3g}) do not resolve a "
                              "Stribeck velocity"}  # fmt: skip
    scores = {float(vs): profile(design(base, index, columns, vs), target) for vs in grid}
    best = min(scores, key=scores.get)
    at_edge = best in (float(grid[0]), float(grid[-1]))
    if not at_edge:
        best = _refine(scores, base, index, columns, target, grid)
    final = design(base, index, columns, best)
    _, free = nonnegative_rises(final.matrix, target)
    rise_names = [name for name, keep in zip(("S_pos", "S_neg"), free, strict=True) if keep]
    names = [*base_names, *rise_names]
    kept_columns = [final.matrix[:, i] for i in range(len(base_names))]
    kept_columns += [final.matrix[:, len(base_names) + i] for i in range(2) if free[i]]
    fit = least_squares(kept_columns, target, names, axis)
    at_bound = tuple(f"Fs_{side}" for side, keep in zip(("pos", "neg"), free, strict=True)
                     if not keep)  # fmt: skip
    if at_edge:
        at_bound = (*at_bound, "vs")
    vs_stderr, covariance = None, fit.covariance
    if rise_names and not at_edge:
        s_pos = fit.value("S_pos") if "S_pos" in names else 0.0
        s_neg = fit.value("S_neg") if "S_neg" in names else 0.0
        slope = columns.stribeck_slope(best, s_pos, s_neg)[index]
        if np.any(slope):
            try:
                linear = least_squares([*kept_columns, slope], target, [*names, "vs"], axis)
            except (ValueError, ArithmeticError):
                linear = None
            if linear is not None:
                vs_stderr, covariance = linear.error("vs"), linear.covariance
                # The linearised fit's errors hold for every parameter (Gauss-Newton).
                fit = _with_errors(fit, linear)
    search = {"grid": [float(v) for v in grid], "profile": [scores[float(v)] for v in grid]}
    search.update(vs=float(best), evaluated=sorted(scores))
    result = FamilyFit(
        family="stribeck",
        fit=fit,
        vs=float(best),
        vs_stderr=vs_stderr,
        at_bound=at_bound,
        violations=physical_violations("stribeck", fit),
        covariance=covariance,
    )
    return result, search


def _refine(
    scores: dict[float, float],
    base: Sequence[np.ndarray],
    index: np.ndarray,
    columns: FrictionColumns,
    target: np.ndarray,
    grid: np.ndarray,
) -> float:
    """Parabolic steps in log vs from the best grid point, within the grid."""
    for _ in range(REFINE_STEPS):
        ordered = sorted(scores)
        best = min(scores, key=scores.get)
        at = ordered.index(best)
        if at in (0, len(ordered) - 1):
            return best
        x = np.log([ordered[at - 1], best, ordered[at + 1]])
        y = np.array([scores[ordered[at - 1]], scores[best], scores[ordered[at + 1]]])
        denominator = (x[1] - x[0]) * (y[1] - y[2]) - (x[1] - x[2]) * (y[1] - y[0])
        if denominator == 0:
            return best
        step = (
            x[1]
            - 0.5
            * ((x[1] - x[0]) ** 2 * (y[1] - y[2]) - (x[1] - x[2]) ** 2 * (y[1] - y[0]))
            / denominator
        )
        candidate = float(np.exp(np.clip(step, x[0], x[2])))
        if any(abs(math.log(candidate / v)) < 1e-3 for v in scores):
            return best
        scores[candidate] = profile(design(base, index, columns, candidate), target)
    return min(scores, key=scores.get)


def _with_errors(fit, linear):
    """``fit`` with the standard errors and covariance of the linearised fit (vs left out)."""
    import dataclasses

    n = len(fit.names)
    return dataclasses.replace(
        fit, stderr=linear.stderr[:n].copy(), covariance=linear.covariance[:n, :n].copy()
    )
