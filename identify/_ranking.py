"""Several models of one axis ranked on one log, each difference with a paired test.

Two models scored on the same samples make paired errors: the difference of their squared errors
``d_t = e_A(t)² - e_B(t)²`` has mean zero when neither explains the log better. The errors of a
simulation (or a filtered residual) are strongly autocorrelated, so a t-test on the samples would
be far too confident; the test here is on the means of :data:`PAIRED_BLOCKS` contiguous blocks
(the method of batch means: blocks much longer than the errors' correlation are nearly
independent), a Student t with ``PAIRED_BLOCKS - 1`` degrees of freedom. A difference is
significant below :data:`PAIRED_ALPHA` (two-sided).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Contiguous blocks of the paired test.
PAIRED_BLOCKS = 10
#: Two-sided level of the paired test.
PAIRED_ALPHA = 0.05


@dataclass(frozen=True)
class PairedTest:
    """Model ``a`` against model ``b`` (a ranked above b) on the same samples.

    Attributes
    ----------
    a, b : str
        The models' names.
    mean_difference : float
        Mean of ``e_b² - e_a²`` (> 0: a explains the log better), the metric's unit squared.
    p_value : float
        Two-sided p-value of the batch-means t-test.
    """

    a: str
    b: str
    mean_difference: float
    p_value: float

    @property
    def significant(self) -> bool:
        """``p_value < PAIRED_ALPHA``."""
        return self.p_value < PAIRED_ALPHA

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "a": self.a,
            "b": self.b,
            "mean_difference": float(self.mean_difference),
            "p_value": float(self.p_value),
            "significant": self.significant,
        }


@dataclass(frozen=True)
class AxisRanking:
    """The models of one axis ordered by their error, best first.

    Attributes
    ----------
    axis : str
    metric : str
        ``"force"`` (RMS of the force residual) or ``"simulation"`` (of the open-loop
        simulation).
    order : tuple of str
        Model names, lowest error first.
    values : tuple of float
        Their RMS errors, same order (the metric's unit).
    pairs : tuple of PairedTest
        Every pair, the better-ranked model first.
    """

    axis: str
    metric: str
    order: tuple[str, ...]
    values: tuple[float, ...]
    pairs: tuple[PairedTest, ...]

    def describe(self) -> str:
        """One line: the order with each RMS error, and whether each step down is significant."""
        parts = [f"{self.order[0]} ({self.values[0]:.4g})"]
        for i in range(1, len(self.order)):
            pair = next(
                (p for p in self.pairs if p.a == self.order[i - 1] and p.b == self.order[i]), None
            )
            verdict = (
                "not tested"
                if pair is None
                else (
                    f"p={pair.p_value:.2g}, "
                    + ("significant" if pair.significant else "not significant")
                )
            )
            parts.append(f"{self.order[i]} ({self.values[i]:.4g}; {verdict})")
        return f"{self.metric} RMS error, best first: " + " < ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict: ``{"axis", "metric", "order": [{"source", "rmse", "rank"}],
        "pairs": [...], "alpha", "blocks"}``."""
        return {
            "axis": self.axis,
            "metric": self.metric,
            "order": [
                {"source": s, "rmse": _finite(v), "rank": i + 1}
                for i, (s, v) in enumerate(zip(self.order, self.values, strict=True))
            ],
            "pairs": [p.to_dict() for p in self.pairs],
            "alpha": PAIRED_ALPHA,
            "blocks": PAIRED_BLOCKS,
        }


def paired_test(errors_a: np.ndarray, errors_b: np.ndarray, *, a: str, b: str) -> PairedTest:
    """Batch-means t-test of ``e_b² - e_a²`` on the same samples (see the module notes).

    Parameters
    ----------
    errors_a, errors_b : numpy.ndarray
        The two models' errors on the same samples, same unit, shape (n,), n >= PAIRED_BLOCKS.
    a, b : str
        Their names.

    Raises
    ------
    ValueError
        Different shapes, or fewer samples than blocks.
    """
    from scipy import stats

    ea, eb = np.asarray(errors_a, dtype=float), np.asarray(errors_b, dtype=float)
    if ea.shape != eb.shape or ea.ndim != 1 or ea.size < PAIRED_BLOCKS:
        raise ValueError(
            f"paired errors must be two series of one shape with >= {PAIRED_BLOCKS} samples, "
            f"got {ea.shape} and {eb.shape}"
        )
    d = eb**2 - ea**2
    means = np.array([block.mean() for block in np.array_split(d, PAIRED_BLOCKS)])
    spread = float(np.std(means, ddof=1))
    mean = float(d.mean())
    if spread == 0.0:
        p = 1.0 if mean == 0.0 else 0.0
    else:
        t = mean / (spread / math.sqrt(PAIRED_BLOCKS))
        p = float(2.0 * stats.t.sf(abs(t), PAIRED_BLOCKS - 1))
    return PairedTest(a=a, b=b, mean_difference=mean, p_value=p)


def rank_axis(
    axis: str, sources: Sequence[str], comparisons: Sequence[Any], *, metric: str
) -> AxisRanking:
    """Rank the comparisons of one axis (one per model, same log) by the metric's RMS error.

    Parameters
    ----------
    axis : str
    sources : sequence of str
        The models' names, one per comparison.
    comparisons : sequence of AxisComparison
        The same log's comparison with each model.
    metric : str
        ``"force"`` or ``"simulation"``; a model whose simulation failed ranks last.
    """
    errors = [_errors(c, metric) for c in comparisons]
    values = [
        math.inf if e is None or not np.all(np.isfinite(e)) else float(np.sqrt(np.mean(e**2)))
        for e in errors
    ]
    order = sorted(range(len(sources)), key=lambda i: values[i])
    pairs = []
    for i, first in enumerate(order):
        for second in order[i + 1 :]:
            ea, eb = errors[first], errors[second]
            if ea is None or eb is None or not (math.isfinite(values[first] + values[second])):
                continue
            pairs.append(paired_test(ea, eb, a=sources[first], b=sources[second]))
    return AxisRanking(
        axis=axis,
        metric=metric,
        order=tuple(sources[i] for i in order),
        values=tuple(values[i] for i in order),
        pairs=tuple(pairs),
    )


def _errors(comparison: Any, metric: str) -> np.ndarray | None:
    if metric == "force":
        return comparison.force - comparison.predicted
    run = comparison.simulation
    return None if run is None else run.measured - run.simulated


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None
