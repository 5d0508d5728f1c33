"""Open or closed loop: does the logged input follow the measured output?

In open loop the input is made without looking at the output, and the output's present
sample is a function of its own past and of the input's past (the drive holds u over a sample:
y[n] depends on u up to n-1) plus its measurement noise. In a position (or velocity) loop the
controller reads the output at sample n, or a sample or two before, and its output u[n] moves
with that reading's noise at once. So, with u[n] regressed on the past of u and on the output
up to :data:`LEADING_SAMPLES` samples back, adding the output's :data:`LEADING_SAMPLES` latest
samples explains nothing in open loop and much in closed loop. The share of u's residual
variance they explain is the loop's **feedback share** (Granger's causality test, applied to
the instant the feedback acts).

The loop is called closed when the share is at least :data:`CLOSED_SHARE`: the loop feeds so
much of the measurement noise into u that the least squares of IDIM-LS are biased by it (the
warning's subject). A loop whose feedback of the noise is smaller (an axis held by a gentle
loop while a test signal drives it) is reported with its share, and IDIM-LS's loop bias there
is negligible. Measured on simulated logs (tests/identify/test_loop.py, 10 seeds each): open-loop
logs (band-limited noise, a velocity-biased TSP, torque steps from rest, with friction and
quantization) give shares below 5e-4; PD tracking loops with an encoder's quantization or noise
above 0.99, a noise-free one about 0.8.

A reference column or a controller given, or ``--loop`` said, settle the question without the
test (its figures are then not computed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError

from ._logs import AxisLog

LOOPS = ("auto", "open", "closed")
#: Lags of u and of the output in the regression, samples.
LAGS = 8
#: The output's latest samples whose effect on u is tested: a controller acting on the same
#: sample, or one or two samples late.
LEADING_SAMPLES = 3
#: Feedback share above which the loop is closed (see the module notes).
CLOSED_SHARE = 0.01
#: The test reads at most this many samples (from the log's start).
MAX_ROWS = 1 << 16


@dataclass(frozen=True)
class LoopEvidence:
    """Whether a log was recorded in closed loop, and why.

    Attributes
    ----------
    loop : str
        ``"open"`` or ``"closed"``.
    source : str
        ``"given"`` (``--loop``), ``"reference"`` (a reference column or a controller was
        given) or ``"detected"``.
    feedback_share : float or None
        Share of u's residual variance the output's latest samples explain (detected only).
    threshold : float or None
        :data:`CLOSED_SHARE` when detected.
    """

    loop: str
    source: str
    feedback_share: float | None = None
    threshold: float | None = None

    @property
    def closed(self) -> bool:
        return self.loop == "closed"

    def reason(self) -> str:
        """One phrase saying how the loop was decided."""
        if self.source == "given":
            return f"{self.loop} loop (--loop {self.loop})"
        if self.source == "reference":
            return "closed loop (a reference or controller is given)"
        share = 100.0 * (self.feedback_share or 0.0)
        if self.closed:
            return (
                f"closed loop detected: the output's latest samples explain {share:.3g} % of "
                f"the input's unpredictable part (threshold {100 * CLOSED_SHARE:g} %)"
            )
        return (
            f"open loop: the input does not follow the output's latest samples ({share:.2g} % "
            f"of its unpredictable part, below {100 * CLOSED_SHARE:g} %)"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "loop": self.loop,
            "source": self.source,
            "feedback_share": self.feedback_share,
            "threshold": self.threshold,
        }


def loop_evidence(
    log: AxisLog, loop: str = "auto", *, reference_given: bool = False
) -> LoopEvidence:
    """Decide the loop of ``log``: as given, closed with a reference, else detected.

    Parameters
    ----------
    log : AxisLog
        The axis log (its input u and output y are read for the detection).
    loop : {"auto", "open", "closed"}
        The loop as the user gave it; ``"auto"`` detects it.
    reference_given : bool
        Whether a reference column (or a controller) was given: the loop is then closed.

    Returns
    -------
    LoopEvidence
        The loop, how it was decided (``"given"``, ``"reference"`` or ``"detected"``) and,
        when detected, the share of the input explained by output feedback.

    Raises
    ------
    DataError
        ``loop`` not one of :data:`LOOPS`, or ``"open"`` with a reference given.
    """
    if loop not in LOOPS:
        raise DataError(f"loop={loop!r} must be one of {', '.join(LOOPS)}")
    if loop == "open" and reference_given:
        raise DataError(
            f"axis {log.name!r}: loop='open' contradicts the reference (or controller) given: "
            f"a reference is what a closed loop tracks"
        )
    if loop != "auto":
        return LoopEvidence(loop=loop, source="given")
    if reference_given:
        return LoopEvidence(loop="closed", source="reference")
    share = feedback_share(log.u, log.y)
    return LoopEvidence(
        loop="closed" if share >= CLOSED_SHARE else "open",
        source="detected",
        feedback_share=share,
        threshold=CLOSED_SHARE,
    )


def feedback_share(u: np.ndarray, y: np.ndarray) -> float:
    """The share of u's residual variance, given the past of u and of the output up to
    :data:`LEADING_SAMPLES` samples back, that the output's latest samples explain (0..1).

    The output enters as its level :data:`LAGS` samples back and its differences since (the
    same span as its levels, better conditioned on a position that drifts).
    """
    n = min(u.size, y.size, MAX_ROWS)
    rows = n - LAGS
    if rows <= 4 * (2 * LAGS + 2):
        return 0.0
    u = _standard(u[:n])
    y = _standard(y[:n])
    dy = np.diff(y)  # dy[m] = y[m+1] - y[m]

    def lagged(x: np.ndarray, lag: int, offset: int = 0) -> np.ndarray:
        start = LAGS - lag - offset
        return x[start : start + rows]

    target = lagged(u, 0)
    past = [np.ones(rows), lagged(y, LAGS)]
    past += [lagged(u, k) for k in range(1, LAGS + 1)]
    # y[n-k] - y[n-k-1] = dy[n-k-1]
    past += [lagged(dy, k, 1) for k in range(LEADING_SAMPLES, LAGS)]
    latest = [lagged(dy, k, 1) for k in range(LEADING_SAMPLES)]
    x = np.stack([*past, *latest, target], axis=1)
    scale = np.linalg.norm(x, axis=0)
    scale[scale == 0] = 1.0
    # One QR of [past, latest, target]: the target's residual on the past alone is the norm
    # of its last column below the past's rows of R, on every column the last entry.
    r = np.linalg.qr(x / scale, mode="r")
    without = float(np.sum(r[len(past) :, -1] ** 2))
    if without <= 0.0:
        return 0.0
    share = 1.0 - float(r[-1, -1] ** 2) / without
    return float(min(max(share, 0.0), 1.0))


def _standard(x: np.ndarray) -> np.ndarray:
    """Zero mean, unit spread; scaled by the peak first, so that values near the float range
    do not overflow (the range check comes later, in the estimator)."""
    peak = float(np.max(np.abs(x))) if x.size else 0.0
    x = x / peak if peak > 0 else np.array(x, dtype=float)
    spread = float(np.std(x))
    return (x - float(np.mean(x))) / (spread if spread > 0 else 1.0)
