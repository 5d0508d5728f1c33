"""Did the axis stick? The check behind every fit through velocity reversals.

A zero-mean test signal on an axis held by its position loop, against Coulomb friction with
stiction, leaves the axis at rest for much of the log: it moves only in short bursts when the
drive force breaks away, and friction, not inertia and damping, shapes those bursts. Estimators
that fit ``Fc sign(q')`` through reversals (IDIM, the joint time-domain fit) must drop every row
near zero velocity (there the friction force is not ``Fc sign(q')``: the sign is uncertain, and
a stuck axis's friction balances whatever force acts), and what is left is a few bursts that
can put B tens of % off while the fit looks good (docs/protocol.md).

The check fails the result (exit 3) when

* with friction fitted: the fit had to drop more than :data:`EXCLUDED_SHARE_LIMIT` of its
  rows for near-zero velocity: the log is mostly at rest or reversing;
* without friction: more than :data:`REST_SHARE_LIMIT` of the log is at rest (a model without
  friction cannot explain an axis that stops under a varying drive).

The warning names the share of the log at rest, the friction level against the drive force, and
the remedy: the reciprocating protocol, which keeps the velocity one sign in every analysed
period. The share at rest: windows of ``L`` samples (20 ms, half overlapping) in which the
measured position spreads (max - min) less than the encoder resolves, 6 sigma of its noise
(sigma from the second differences in the quietest fifth of the log; at least one encoder count
on a noise-free quantized log). A dwell in a log of moves rests too, but its rows are few next
to the moves', so such a log passes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .logs import AxisLog

#: With friction fitted: above this share of rows dropped for near-zero velocity, the fit fails.
EXCLUDED_SHARE_LIMIT = 0.8
#: Without friction fitted: above this share of the log at rest, the fit fails.
REST_SHARE_LIMIT = 0.2
#: Window, s.
REST_WINDOW_S = 0.02
#: Noise sigmas the position's spread over a window may reach at rest.
REST_SIGMAS = 6.0
#: The encoder noise comes from the quietest blocks: this quantile of the blocks' RMS.
NOISE_QUANTILE = 0.2


@dataclass(frozen=True)
class RestCheck:
    """How much of a log the axis spent at rest, and the verdict.

    Attributes
    ----------
    rest_share : float
        Share of the log at rest (0..1).
    excluded_share : float or None
        Share of the fit's rows dropped for near-zero velocity (None without friction).
    resolution : float
        Position spread below which a window counts as at rest, rad (m).
    window_samples : int
        L, samples.
    """

    rest_share: float
    excluded_share: float | None
    resolution: float
    window_samples: int

    @property
    def failed(self) -> bool:
        """The log is mostly at rest or reversing (see the module notes)."""
        if self.excluded_share is not None:
            return self.excluded_share > EXCLUDED_SHARE_LIMIT
        return self.rest_share > REST_SHARE_LIMIT

    def warning(self, *, friction: float | None = None, drive_force: float | None = None) -> str:
        """The warning of a failed check: the cause and the remedy."""
        cause = f"the axis is at rest in {100 * self.rest_share:.0f} % of the log"
        if self.excluded_share is not None:
            cause += (
                f", and at rest or reversing in {100 * self.excluded_share:.0f} % of the rows "
                "the fit had to drop"
            )
        cause += ": it sticks, and friction rather than inertia and damping shapes its motion"
        if friction is not None and drive_force:
            cause += (
                f" (Coulomb level {abs(friction):.3g} against an RMS drive force {drive_force:.3g})"
            )
        return (
            f"{cause}; J and B are unreliable (stick-slip is absorbed into B): identify it with "
            "the reciprocating protocol (smcid excite --protocol reciprocating), which keeps the "
            "velocity one sign in every analysed period"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (``failed`` is what the quality check reads)."""
        return {
            "rest_share": self.rest_share,
            "excluded_share": self.excluded_share,
            "excluded_share_limit": EXCLUDED_SHARE_LIMIT,
            "rest_share_limit": REST_SHARE_LIMIT,
            "failed": self.failed,
            "resolution": self.resolution,
            "window_samples": self.window_samples,
        }


def rest_share(log: AxisLog) -> tuple[float, float, int]:
    """The share of ``log`` at rest, the resolution used (rad, m) and the window (samples)."""
    if log.output_kind == "velocity":
        q = np.concatenate([[0.0], np.cumsum(log.y[:-1])]) / log.fs_hz
    else:
        q = log.y
    window = max(round(REST_WINDOW_S * log.fs_hz), 2)
    blocks = (q.size - 2) // window
    if blocks < 1:
        return 0.0, 0.0, window
    # The noise from the quietest blocks' second differences: where the axis moves they hold
    # its motion too (a test signal reaches up to Nyquist), so a median would overstate it.
    d2 = np.diff(q, 2)[: blocks * window].reshape(blocks, window)
    block_rms = np.sqrt(np.mean(d2 * d2, axis=1))
    sigma = float(np.quantile(block_rms, NOISE_QUANTILE)) / math.sqrt(6.0)
    steps = np.abs(np.diff(q))
    positive = steps[steps > 0]
    count = float(positive.min()) if positive.size else 0.0
    resolution = max(REST_SIGMAS * sigma, count)
    windows = np.lib.stride_tricks.sliding_window_view(q, window + 1)[:: max(window // 2, 1)]
    spread = windows.max(axis=1) - windows.min(axis=1)
    return float(np.mean(spread <= resolution)), resolution, window


def rest_check(log: AxisLog, *, excluded_share: float | None) -> RestCheck:
    """Measure how much of ``log`` the axis spent at rest (see the module notes).

    Parameters
    ----------
    log : AxisLog
        Position (rad, m) or velocity (rad/s, m/s) log.
    excluded_share : float or None
        Share of the fit's rows dropped for near-zero velocity; None when friction was not
        fitted.
    """
    share, resolution, window = rest_share(log)
    return RestCheck(share, excluded_share, resolution, window)
