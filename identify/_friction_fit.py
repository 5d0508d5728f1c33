"""Fit the friction families IDIM is asked for, on the rows of its Coulomb fit, and choose one.

:func:`fit_families` takes what the Coulomb fit built (its columns at the rows kept, the force,
the full-rate filtered velocity) and adds each family's columns
(:mod:`smcid.identify._friction_families`): ``|q'|`` for the asymmetric family, the Stribeck
shapes for the Stribeck family (vs by :mod:`smcid.identify._stribeck_fit`). With ``auto`` every
family is fitted and cross-validated (:mod:`smcid.identify._friction_selection`); the extra
columns at every row of the decimation grid go on to the sensitivity check.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._friction_columns import FrictionColumns
from ._friction_families import FAMILIES, FamilyFit, physical_violations
from ._friction_selection import (
    Candidate,
    GramFolds,
    Selection,
    block_sse,
    blocks_for,
    linear_predictor,
    select,
)
from ._leastsq import least_squares
from ._stribeck_fit import design, fit_stribeck, nonnegative_rises_gram

#: ``auto`` fits the Stribeck family only where the Coulomb level exceeds this many of its
#: standard errors.
SIGNIFICANT_LEVEL_SIGMAS = 3.0


@dataclass(frozen=True, eq=False)
class FamilyOutcome:
    """The families fitted on one log and the one kept.

    Attributes
    ----------
    fits : dict
        Family name -> :class:`FamilyFit` (the Coulomb fit included).
    extras : dict
        Family name -> its extra columns at every grid row, ``[(name, column), ...]``.
    chosen : str
        The family kept.
    selection : Selection or None
        The cross-validation (``auto`` only).
    search : dict or None
        The Stribeck fit's search over vs (JSON-safe), when it ran.
    notes : tuple of str
        Why a family asked for was not fitted.
    """

    fits: dict[str, FamilyFit]
    extras: dict[str, list[tuple[str, np.ndarray]]]
    chosen: str
    selection: Selection | None = None
    search: dict[str, Any] | None = None
    notes: tuple[str, ...] = field(default=())

    @property
    def fit(self) -> FamilyFit:
        """The chosen family's fit."""
        return self.fits[self.chosen]


def fit_families(
    mode: str,
    coulomb: FamilyFit,
    regressor: Sequence[np.ndarray],
    target: np.ndarray,
    index: np.ndarray,
    columns: FrictionColumns,
    *,
    threshold: float,
    guard: int,
    axis: str,
) -> FamilyOutcome:
    """Fit the families ``mode`` asks for (a family, or ``"auto"``: all, then choose).

    Parameters
    ----------
    mode : str
        ``"asymmetric"``, ``"stribeck"`` or ``"auto"``.
    coulomb : FamilyFit
        The Coulomb fit on these rows.
    regressor : sequence of numpy.ndarray
        Its columns at the rows (J, B, Fc, offset order of ``coulomb.names``).
    target : numpy.ndarray
        The filtered force at the rows.
    index : numpy.ndarray
        The rows as indices of the decimation grid.
    columns : FrictionColumns
        The log's nonlinear friction columns.
    threshold : float
        Zero-velocity threshold of the fit, rad/s (m/s).
    guard : int
        Grid rows a filtered column reaches (left out of a block's training).
    axis : str
        Axis name (messages).
    """
    names = list(coulomb.names)
    fits: dict[str, FamilyFit] = {"coulomb": coulomb}
    extras: dict[str, list[tuple[str, np.ndarray]]] = {"coulomb": []}
    notes: list[str] = []
    abs_all = columns.abs_velocity()
    asym_regressor = [*regressor, abs_all[index]]
    asym_names = [*names, "dB"]
    asym = least_squares(asym_regressor, target, asym_names, axis)
    fits["asymmetric"] = FamilyFit(
        "asymmetric", asym, violations=physical_violations("asymmetric", asym)
    )
    extras["asymmetric"] = [("dB", abs_all)]
    search = None
    level, level_error = asym.value("Fc"), asym.error("Fc")
    if mode == "auto" and not level > SIGNIFICANT_LEVEL_SIGMAS * level_error:
        # A rise above a Coulomb level the data do not show cannot be resolved.
        notes.append(
            f"stribeck not fitted: the Coulomb level ({level:.3g}, standard error "
            f"{level_error:.3g}) is not significant"
        )
    elif mode in ("stribeck", "auto"):
        stribeck, search = fit_stribeck(
            asym_regressor, asym_names, target, index, columns, threshold, axis
        )
        if stribeck is None:
            notes.append(f"stribeck not fitted: {search['note']}")
        else:
            fits["stribeck"] = stribeck
            extras["stribeck"] = _stribeck_extras(stribeck, abs_all, columns)
    if mode != "auto":
        chosen = mode if mode in fits else "asymmetric"
        if chosen != mode:
            notes.append(f"the {mode} family could not be fitted: the asymmetric one is used")
        return FamilyOutcome(fits, extras, chosen, None, search, tuple(notes))
    evaluated = (search or {}).get("evaluated", ())
    selection = _cross_validate(
        fits, regressor, asym_regressor, target, index, columns, evaluated, guard
    )
    return FamilyOutcome(fits, extras, selection.chosen, selection, search, tuple(notes))


def _stribeck_extras(
    fit: FamilyFit, abs_all: np.ndarray, columns: FrictionColumns
) -> list[tuple[str, np.ndarray]]:
    """The Stribeck family's extra columns at every grid row, at its vs."""
    pos, neg = columns.stribeck(fit.vs)
    out = [("dB", abs_all)]
    if "S_pos" in fit.names:
        out.append(("S_pos", pos))
    if "S_neg" in fit.names:
        out.append(("S_neg", neg))
    return out


def _cross_validate(
    fits: dict[str, FamilyFit],
    regressor: Sequence[np.ndarray],
    asym_regressor: Sequence[np.ndarray],
    target: np.ndarray,
    index: np.ndarray,
    columns: FrictionColumns,
    evaluated: Sequence[float],
    guard: int,
) -> Selection:
    """Block cross-validation of the families fitted, and the rule's choice."""
    n = target.size
    most = max(fit.n_parameters for fit in fits.values())
    blocks = blocks_for(n, most)
    predictors = {
        "coulomb": linear_predictor(np.column_stack(regressor), target),
        "asymmetric": linear_predictor(np.column_stack(asym_regressor), target),
    }
    if "stribeck" in fits:
        predictors["stribeck"] = _stribeck_predictor(
            asym_regressor, target, index, columns, evaluated
        )
    candidates = []
    for family in FAMILIES:
        fit = fits.get(family)
        if fit is None:
            continue
        residual = fit.fit.residual_variance * max(n - len(fit.names), 1) / n
        sse = block_sse(predictors[family], index, blocks, guard) if blocks else np.array([])
        why = ""
        if fit.violations:
            why = f"not physical ({', '.join(fit.violations)})"
        elif family == "stribeck" and {"Fs_pos", "Fs_neg"} <= set(fit.at_bound):
            why = "both Stribeck rises at their bound (Fs = Fc): the asymmetric family"
        elif family == "stribeck" and "vs" in fit.at_bound:
            why = "vs at the edge of the speeds the log resolves"
        candidates.append(
            Candidate(
                family=family,
                n_parameters=fit.n_parameters,
                fit_rms=math.sqrt(residual),
                cv_rms=math.sqrt(float(np.sum(sse)) / n) if sse.size else None,
                block_sse=tuple(float(v) for v in sse),
                eligible=family == "coulomb" or not why,
                why_not=why,
                at_bound=fit.at_bound,
            )
        )
    return select(candidates)


def _stribeck_predictor(
    asym_regressor: Sequence[np.ndarray],
    target: np.ndarray,
    index: np.ndarray,
    columns: FrictionColumns,
    evaluated: Sequence[float],
):
    """Per fold: the vs, among those the search evaluated (its grid and refinements, whose
    columns are at hand), that fits the training rows best, then the prediction."""
    folds = [
        GramFolds(design(asym_regressor, index, columns, vs).matrix, target) for vs in evaluated
    ]

    def predict(left_out: slice, test: slice) -> np.ndarray:
        best, best_rss = None, math.inf
        for fold in folds:
            gram, moment, energy = fold.training(left_out)
            theta, _ = nonnegative_rises_gram(gram, moment)
            rss = energy - 2.0 * float(theta @ moment) + float(theta @ gram @ theta)
            if rss < best_rss:
                best, best_rss = (fold, theta), rss
        fold, theta = best
        return fold.test_errors(theta, test)

    return predict
