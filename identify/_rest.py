"""Did the axis stick? The check behind every fit through velocity reversals.

A zero-mean test signal on an axis held by its position loop, against Coulomb friction with
stiction, leaves the axis at rest for much of the log: it moves only in short bursts when the
drive force breaks away, and friction, not inertia and damping, shapes those bursts. Estimators
that fit ``Fc sign(q')`` through reversals (IDIM, the joint time-domain fit) must drop every row
near zero velocity (there the friction force is not ``Fc sign(q')``: the sign is uncertain, and
a stuck axis's friction balances whatever force acts), and what is left is a few bursts that
can put B tens of % off while the fit looks good (docs/protocol.md).

The check fails the result (exit 3) when

* with friction fitted: more than :data:`EXCLUDED_SHARE_LIMIT` of the fit's rows are reached
  by a near-zero velocity (within the parallel filter's main lobe) and more than
  :data:`REST_SHARE_LIMIT` of the log is at rest: the log is mostly at rest, unless the fit shows
  friction negligible (:func:`smcid.identify._sensitivity.friction_negligible`: the Coulomb level
  and the unexplained force both below 1 % of the drive force). An axis with no friction to
  hold it does not stick: a frictionless axis held by its loop "rests" only in that it moves
  less than the encoder resolves, and the linear model explains it there too;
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

from ._logs import AxisLog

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
    friction_negligible : bool or None
        The fit shows friction negligible (None without friction, or not known).
    """

    rest_share: float
    excluded_share: float | None
    resolution: float
    window_samples: int
    friction_negligible: bool | None = None

    @property
    def failed(self) -> bool:
        """The log is mostly at rest or reversing, and friction may hold it (see the module
        notes)."""
        if self.excluded_share is not None:
            # Reversing often is not sticking: the log must also be at rest (the figure the
            # warning names), or a log of quick reversals would be said to stick at 0 % rest.
            return (
                self.excluded_share > EXCLUDED_SHARE_LIMIT
                and self.rest_share > REST_SHARE_LIMIT
                and not self.friction_negligible
            )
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
            "friction_negligible": self.friction_negligible,
            "resolution": self.resolution,
            "window_samples": self.window_samples,
        }


#: Windows per chunk of the rest measurement.
CHUNK_WINDOWS = 2048


def rest_share(log: AxisLog) -> tuple[float, float, int]:
    """The share of ``log`` at rest, the resolution used (rad, m) and the window (samples).

    Computed in chunks of :data:`CHUNK_WINDOWS` windows, so that every pass over the data stays
    in the CPU's cache.
    """
    if log.output_kind == "velocity":
        q = np.concatenate([[0.0], np.cumsum(log.y[:-1])]) / log.fs_hz
    else:
        q = log.y
    window = max(round(REST_WINDOW_S * log.fs_hz), 2)
    blocks = (q.size - 2) // window
    if blocks < 1:
        return 0.0, 0.0, window
    # Windows of window + 1 samples start every hop samples; a chunk holds whole noise blocks
    # (window samples of second differences) and whole hops.
    hop = max(window // 2, 1)
    span = window * hop // math.gcd(window, hop) * CHUNK_WINDOWS
    block_rms, spreads, count = [], [], math.inf
    for start in range(0, q.size - window, span):
        segment = q[start : start + span + window]
        steps = np.diff(segment)
        # The noise from the quietest blocks' second differences: where the axis moves they
        # hold its motion too (a test signal reaches up to Nyquist), so a median would
        # overstate it.
        second = np.diff(steps)
        n_blocks = min(blocks - start // window, span // window)
        block = second[: n_blocks * window].reshape(n_blocks, window)
        block_rms.append(np.sqrt(np.einsum("ij,ij->i", block, block) / window))
        np.abs(steps, out=steps)
        moving = steps[steps > 0]
        if moving.size:
            count = min(count, float(moving.min()))
        spreads.append(_window_spreads(segment, window, hop, min(span, q.size - window - start)))
    sigma = float(np.quantile(np.concatenate(block_rms), NOISE_QUANTILE)) / math.sqrt(6.0)
    resolution = max(REST_SIGMAS * sigma, 0.0 if math.isinf(count) else count)
    return float(np.mean(np.concatenate(spreads) <= resolution)), resolution, window


def _window_spreads(q: np.ndarray, window: int, hop: int, starts: int) -> np.ndarray:
    """max - min of ``q`` over the windows ``q[s : s + window + 1]``, ``s = 0, hop, ...`` below
    ``starts``: from the extremes of hop-sample blocks (two per window, and the window's last
    ``window + 1 - 2 hop`` samples), one strided pass per column (numpy reduces short rows
    slowly)."""
    m = -(-starts // hop)
    blocks = q[: (m + 1) * hop].reshape(m + 1, hop)
    high, low = blocks[:, 0].copy(), blocks[:, 0].copy()
    for j in range(1, hop):
        np.maximum(high, blocks[:, j], out=high)
        np.minimum(low, blocks[:, j], out=low)
    high, low = np.maximum(high[:-1], high[1:]), np.minimum(low[:-1], low[1:])
    for k in range(window + 1 - 2 * hop):
        column = q[2 * hop + k :: hop][:m]
        np.maximum(high, column, out=high)
        np.minimum(low, column, out=low)
    return high - low


def rest_check(
    log: AxisLog,
    *,
    excluded_share: float | None,
    friction_negligible: bool | None = None,
    measured: tuple[float, float, int] | None = None,
) -> RestCheck:
    """Measure how much of ``log`` the axis spent at rest (see the module notes).

    Parameters
    ----------
    log : AxisLog
        Position (rad, m) or velocity (rad/s, m/s) log.
    excluded_share : float or None
        Share of the fit's rows dropped for near-zero velocity; None when friction was not
        fitted.
    friction_negligible : bool, optional
        The fit shows friction negligible (:func:`smcid.identify._sensitivity.friction_negligible`).
    measured : tuple, optional
        :func:`rest_share` of ``log`` when the fit measured it already.

    Returns
    -------
    RestCheck
        The share of the log at rest, the share of rows excluded, the position resolution and
        window it was measured with; its ``failed`` gives the verdict.
    """
    share, resolution, window = rest_share(log) if measured is None else measured
    return RestCheck(share, excluded_share, resolution, window, friction_negligible)
