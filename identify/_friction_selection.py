"""``--friction auto``: the friction family chosen by block cross-validation.

In-sample, a richer family always fits at least as well, so the choice is made on how well each
family *predicts* rows it was not fitted on (docs/identification.md, "Friction families"):

1. the fit's rows, in time order, are cut into :data:`BLOCKS` contiguous blocks; each block is
   predicted by the family fitted on the other blocks (without the rows within the filters'
   reach of it, whose filtered columns overlap its own), and the squared errors of the
   predicted force are summed per block (a Stribeck fit chooses its vs on the training rows);
2. the families are taken in order of richness (coulomb, asymmetric, stribeck): a richer one
   replaces the current choice only when it predicts **significantly** better, a one-sided
   paired t-test of the blocks' log error ratios at :data:`SIGNIFICANCE` (the blocks are close
   to independent: each is many filter lengths long), **and materially** better, by at least
   :data:`MIN_GAIN` of the current choice's prediction error, and only when its fit keeps
   every physical limit (Fv± >= 0, Fc >= 0; a Stribeck fit whose rises both sit at their bound
   is the asymmetric family, and is not taken);
3. the sensitivity check then runs on the family chosen; where its rows near zero velocity
   move the estimates (friction at low speed not described) and a richer eligible family that
   predicts no worse passes it, that family is taken instead
   (:func:`smcid.identify._idim.identify_idim`).

The figures of every candidate are recorded in model.json ``friction.selection``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Contiguous blocks of the cross-validation.
BLOCKS = 40
#: One-sided significance level of the paired test.
SIGNIFICANCE = 0.01
#: One-sided 99 % points of Student's t distribution by degrees of freedom (BLOCKS - 1 and
#: fewer, for logs with fewer blocks).
T_99 = {
    3: 4.541, 4: 3.747, 5: 3.365, 6: 3.143, 7: 2.998, 8: 2.896, 9: 2.821, 10: 2.764, 11: 2.718,
    12: 2.681, 13: 2.650, 14: 2.624, 15: 2.602, 16: 2.583, 17: 2.567, 18: 2.552, 19: 2.539,
    20: 2.528, 21: 2.518, 22: 2.508, 23: 2.500, 24: 2.492, 25: 2.485, 26: 2.479, 27: 2.473,
    28: 2.467, 29: 2.462, 30: 2.457, 31: 2.453, 32: 2.449, 33: 2.445, 34: 2.441, 35: 2.438,
    36: 2.434, 37: 2.431, 38: 2.429, 39: 2.426,
}  # fmt: skip
#: A richer family must lower the prediction error's sum of squares by at least this share.
MIN_GAIN = 0.01
#: Fewest rows per block and fitted parameter.
MIN_ROWS_PER_PARAMETER = 3

#: A predictor, ``predict(left_out, test)``: the squared errors at the rows ``test`` of a fit
#: to all rows but those ``left_out`` (a slice of rows holding ``test``).
Predictor = Callable[[slice, slice], np.ndarray]


@dataclass(frozen=True)
class Candidate:
    """One family's figures in the selection."""

    family: str
    n_parameters: int
    fit_rms: float
    cv_rms: float | None
    block_sse: tuple[float, ...] = ()
    eligible: bool = True
    why_not: str = ""
    at_bound: tuple[str, ...] = ()
    compared_with: str | None = None
    gain: float | None = None
    t: float | None = None
    taken: bool = False
    sensitivity_failed: bool | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "family": self.family,
            "n_parameters": self.n_parameters,
            "fit_rms": self.fit_rms,
            "cv_rms": self.cv_rms,
            "eligible": self.eligible,
            "why_not": self.why_not,
            "at_bound": list(self.at_bound),
            "compared_with": self.compared_with,
            "gain": self.gain,
            "t": self.t,
            "taken": self.taken,
            "sensitivity_failed": self.sensitivity_failed,
        }


@dataclass(frozen=True)
class Selection:
    """The outcome of ``--friction auto``.

    Attributes
    ----------
    chosen : str
        The family chosen.
    candidates : tuple of Candidate
        Every family considered, in order of richness.
    blocks : int
        Blocks of the cross-validation (0 when the log was too short for it).
    reason : str
        Why this family, in words.
    """

    chosen: str
    candidates: tuple[Candidate, ...]
    blocks: int
    reason: str
    notes: tuple[str, ...] = field(default=())

    def candidate(self, family: str) -> Candidate | None:
        return next((c for c in self.candidates if c.family == family), None)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe: model.json ``friction.selection``."""
        return {
            "rule": (
                f"block cross-validation over {self.blocks} contiguous blocks: a richer family "
                f"is taken when it predicts the held-out force better by at least "
                f"{100 * MIN_GAIN:g} % (sum of squares) and a one-sided paired t-test over the "
                f"blocks is significant at {100 * SIGNIFICANCE:g} %, and its fit is physical"
            ),
            "blocks": self.blocks,
            "chosen": self.chosen,
            "reason": self.reason,
            "candidates": [c.to_dict() for c in self.candidates],
            "notes": list(self.notes),
        }


def blocks_for(n_rows: int, n_parameters: int) -> int:
    """How many blocks a fit of ``n_rows`` rows supports (0: too few for cross-validation)."""
    for blocks in range(BLOCKS, 3, -1):
        if n_rows // blocks >= MIN_ROWS_PER_PARAMETER * n_parameters:
            return blocks
    return 0


def block_sse(predict: Predictor, positions: np.ndarray, blocks: int, guard: int) -> np.ndarray:
    """Sum of squared prediction errors per held-out block.

    ``positions`` are the rows' places on the decimation grid (ascending); the rows within
    ``guard`` grid rows of a held-out block are left out of its training. As the positions
    ascend, the rows left out are one run of rows: slices, not masks over every row.
    """
    n = positions.size
    edges = np.linspace(0, n, blocks + 1).round().astype(int)
    out = np.empty(blocks)
    for b in range(blocks):
        low, high = positions[edges[b]], positions[edges[b + 1] - 1]
        first = int(np.searchsorted(positions, low - guard, side="left"))
        last = int(np.searchsorted(positions, high + guard, side="right"))
        out[b] = float(np.sum(predict(slice(first, last), slice(edges[b], edges[b + 1]))))
    return out


class GramFolds:
    """The normal equations of a design on every fold's training rows, from sums.

    The training rows of a fold are all rows but a held-out block and its guard, so their
    products ``X^T X``, ``X^T y`` are the totals less those of the few rows left out: a fold
    costs a small solve, not a least squares over the rows.
    """

    def __init__(self, matrix: np.ndarray, target: np.ndarray) -> None:
        scale = np.linalg.norm(matrix, axis=0)
        scale[scale == 0] = 1.0
        self.matrix = matrix / scale
        self.target = target
        self.gram = np.einsum("ij,ik->jk", self.matrix, self.matrix)
        self.moment = np.einsum("ij,i->j", self.matrix, target)
        self.energy = float(target @ target)

    def training(self, left_out: slice) -> tuple[np.ndarray, np.ndarray, float]:
        """``(X^T X, X^T y, y^T y)`` over every row but those ``left_out``."""
        x, y = self.matrix[left_out], self.target[left_out]
        gram = self.gram - np.einsum("ij,ik->jk", x, x)
        return gram, self.moment - np.einsum("ij,i->j", x, y), self.energy - float(y @ y)

    def test_errors(self, theta: np.ndarray, test: slice) -> np.ndarray:
        """Squared errors of the prediction ``X theta`` at the rows ``test``."""
        return (self.target[test] - self.matrix[test] @ theta) ** 2


def linear_predictor(matrix: np.ndarray, target: np.ndarray) -> Predictor:
    """Least squares on the training rows of ``matrix`` predicting ``target`` on the test
    rows (columns scaled to unit norm)."""
    folds = GramFolds(matrix, target)

    def predict(left_out: slice, test: slice) -> np.ndarray:
        gram, moment, _ = folds.training(left_out)
        theta = np.linalg.lstsq(gram, moment, rcond=None)[0]
        return folds.test_errors(theta, test)

    return predict


def paired_gain(simple: np.ndarray, rich: np.ndarray) -> tuple[float, float]:
    """The relative lowering of the prediction error, ``1 - sum(rich) / sum(simple)``, and the
    paired t statistic of the blocks' log ratios ``log(simple / rich)`` (inf when they all
    agree).

    The log ratio, not the difference: a friction term a family adds matters in the blocks
    that hold its speeds (the reversals, the slow passages), so the blocks' differences spread
    with their content, while the relative gain in each is steadier.
    """
    total = float(np.sum(simple))
    gain = 1.0 - float(np.sum(rich)) / total if total > 0 else 0.0
    tiny = np.finfo(float).tiny
    ratios = np.log(np.maximum(simple, tiny) / np.maximum(rich, tiny))
    spread = float(np.std(ratios, ddof=1)) if ratios.size > 1 else 0.0
    mean = float(np.mean(ratios))
    if spread == 0.0:
        return gain, math.copysign(math.inf, mean) if mean else 0.0
    return gain, mean / (spread / math.sqrt(ratios.size))


def select(candidates: Sequence[Candidate]) -> Selection:
    """Apply the rule (module notes, step 2) to candidates in order of richness, the first
    (coulomb) always eligible; returns the selection with each candidate's comparison."""
    chosen = candidates[0]
    out = [chosen]
    blocks = len(chosen.block_sse)
    reason = (
        f"{chosen.family}: no richer family predicts the held-out blocks significantly and "
        f"materially better"
    )
    for candidate in candidates[1:]:
        if not candidate.eligible or not candidate.block_sse or not chosen.block_sse:
            out.append(candidate)
            continue
        gain, t = paired_gain(np.array(chosen.block_sse), np.array(candidate.block_sse))
        critical = T_99.get(len(candidate.block_sse) - 1, math.inf)
        taken = gain >= MIN_GAIN and t > critical
        judged = dataclasses.replace(
            candidate,
            compared_with=chosen.family,
            gain=gain,
            t=t if math.isfinite(t) else None,
            taken=taken,
        )
        out.append(judged)
        if taken:
            reason = (
                f"{judged.family}: predicts the held-out blocks {100 * gain:.1f} % better "
                f"than {chosen.family} (paired t = {t:.2f} > {critical:g})"
            )
            chosen = judged
    final = [dataclasses.replace(c, taken=c.family == chosen.family) for c in out]
    return Selection(chosen=chosen.family, candidates=tuple(final), blocks=blocks, reason=reason)
