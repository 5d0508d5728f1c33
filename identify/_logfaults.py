"""What a logger does wrong to a column: values too small to compute with, spikes, dropouts.

Each is an error (:class:`~smcid._common.errors.DataError`) that says what is wrong in the
data and where (file line and time), rather than the estimator's later complaint about too
few usable rows:

- **tiny values**: a column whose largest value is below :data:`TINY_PEAK` (subnormal
  floats); the squares of the least squares would underflow;
- **a spike**: an output sample beyond the column's 1-99 % percentile band by
  :data:`SPIKE_BANDS` times the band's width; no position or velocity jumps there and back
  in one sample, and at most one sample in a thousand may be so far out;
- **a dropout**: at least :data:`DROPOUT_ROWS` exact zeros that the output jumps into and out
  of by more than :data:`DROPOUT_JUMP` times its usual (90th percentile) step; a block of zeros
  at the very start is an axis at rest at its zero and is left alone.
- **an encoder reset** (or a wrap of a position): a position output that jumps, in one row and
  for good, by more than :data:`RESET_RANGE_SHARE` of its range and :data:`RESET_JUMP` times
  every step within :data:`RESET_WINDOW` rows of it (and the column's usual step), and by
  more than :data:`RESET_QUANTA` of its smallest step (an encoder count); a moving axis' steps
  change by a fraction from one row to the next, never by such factors.

The percentiles are taken on a strided subsample of long logs (:data:`SUBSAMPLE` values).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from smcid._common.errors import DataError

TINY_PEAK = 1e-100
SPIKE_BANDS = 3.0
DROPOUT_ROWS = 3
DROPOUT_JUMP = 50.0
SUBSAMPLE = 100_000
RESET_RANGE_SHARE = 0.02
RESET_JUMP = 50.0
RESET_WINDOW = 5
RESET_QUANTA = 100.0


def check_magnitude(path: Path, col: str, peak: float, role: str) -> None:
    """DataError when the column's largest value ``peak`` is below TINY_PEAK (its squares
    would underflow in the least squares)."""
    if peak < TINY_PEAK:
        raise DataError(
            f"{path}: {role} column {col!r}: values no larger than {peak:.3g} are too small to "
            f"compute with (below {TINY_PEAK:g}; subnormal floats); rescale the column (its unit)"
        )


def check_glitches(
    path: Path,
    col: str,
    y: np.ndarray,
    time_s: np.ndarray,
    place: Callable[[int], str],
    extremes: tuple[float, float] | None = None,
    *,
    axis: str | None = None,
    position: bool = False,
) -> None:
    """A spike (one sample far outside the rest), a dropout (a block of zeros the output
    jumps into and out of) or, for a ``position`` output, an encoder reset: a logger fault,
    named with the axis, its rows and times. ``place(row)`` says where data row ``row`` (from
    0) is in the file (``"line 12"``); ``extremes`` are the column's (min, max) when known (the
    reader has them), so that a column whose extremes are inside the spike limits is not
    scanned for spikes."""

    def where(row: int) -> str:
        return f"{place(row)} (t = {float(time_s[row]):.6g} s)"

    column = f"axis {axis!r}, output column {col!r}" if axis else f"output column {col!r}"

    stride = max(y.size // SUBSAMPLE, 1)
    low, high = np.percentile(y[::stride], [1.0, 99.0])
    with np.errstate(over="ignore"):  # values near the float limit: an infinite band holds all
        band = high - low
        smallest, largest = (float(y.min()), float(y.max())) if extremes is None else extremes
        inside = low - SPIKE_BANDS * band <= smallest and largest <= high + SPIKE_BANDS * band
    if band > 0 and not inside:
        far = np.flatnonzero((y < low - SPIKE_BANDS * band) | (y > high + SPIKE_BANDS * band))
        if far.size and far.size <= max(1, y.size // 1000):
            row = int(far[0])
            raise DataError(
                f"{path} {where(row)}, {column}: {y[row]:.6g} lies "
                f"far outside the rest of the column ([{low:.6g}, {high:.6g}]): a spike "
                f"({far.size} such row(s)); repair or remove the row(s)"
            )
    dropout = _dropout(y)
    if dropout is not None:
        start, stop, jump = dropout
        raise DataError(
            f"{path} {where(start)} to {where(stop - 1)}, {column}: {stop - start} rows of "
            f"exact zeros that the output jumps into and out of ({jump:.3g} times its usual "
            f"step): a logger dropout; cut the log there or repair the rows"
        )
    reset = _reset(y, smallest, largest) if position else None
    if reset is not None:
        row, jump, ratio = reset
        raise DataError(
            f"{path} {where(row)}, {column}: the position jumps by {jump:.6g} from the row "
            f"before and goes on from there ({ratio:.3g} times the steps around it): an "
            f"encoder reset or a wrap of the position; cut the log there, or unwrap it"
        )


def _dropout(y: np.ndarray) -> tuple[int, int, float] | None:
    """(start, stop, jump ratio) of the first zero block inside the log entered and left by a
    jump far above the usual step, else None."""
    zero = y == 0.0
    if not zero.any():
        return None
    edges = np.flatnonzero(zero[1:] != zero[:-1])
    if zero[0]:
        edges = np.r_[-1, edges]
    # Blocks [start, stop); one still open at the end has no stop and is dropped by zip.
    starts, stops = edges[::2] + 1, edges[1::2] + 1
    stride = max((y.size - 1) // SUBSAMPLE, 1)
    usual = float(np.percentile(np.abs(y[1::stride] - y[:-1:stride]), 90.0))
    if usual == 0.0:
        return None
    for start, stop in zip(starts, stops, strict=False):
        # A block at the very start is an axis at rest at its zero, not a dropout.
        if start == 0 or stop - start < DROPOUT_ROWS:
            continue
        jump = min(abs(float(y[start - 1])), abs(float(y[stop]))) / usual
        if jump > DROPOUT_JUMP:
            return int(start), int(stop), jump
    return None


def _reset(y: np.ndarray, smallest: float, largest: float) -> tuple[int, float, float] | None:
    """(row after the jump, jump, ratio to the nearby steps) of the largest one-row step of a
    position when it is a reset (see the module notes), else None. The largest step is found a
    block at a time; only a candidate (a step beyond the range share, rare) is looked at closer."""
    if y.size < 2 * RESET_WINDOW + 2:
        return None
    at, jump = _largest_step(y)
    if not jump > RESET_RANGE_SHARE * (largest - smallest):
        return None
    lo, hi = max(at - RESET_WINDOW, 0), min(at + 2 + RESET_WINDOW, y.size)
    around = np.abs(np.diff(y[lo:hi]))
    nearby = np.delete(around, at - lo)
    stride = max((y.size - 1) // SUBSAMPLE, 1)
    sample = np.abs(y[1::stride] - y[:-1:stride])
    usual = float(np.percentile(sample, 90.0))
    moving = sample[sample > 0]
    quantum = float(moving.min()) if moving.size else 0.0
    reference = max(float(nearby.max()) if nearby.size else 0.0, usual)
    if jump > RESET_JUMP * reference and jump > RESET_QUANTA * quantum:
        return at + 1, jump, jump / reference if reference > 0 else float("inf")
    return None


#: Samples per block of the largest-step pass (cache-sized temporaries).
_BLOCK = 1 << 16


def _largest_step(y: np.ndarray) -> tuple[int, float]:
    """Index i and size of the largest |y[i+1] - y[i]|, a block at a time."""
    best, where = -1.0, 0
    steps = np.empty(min(_BLOCK, y.size - 1))
    for start in range(0, y.size - 1, _BLOCK):
        stop = min(start + _BLOCK, y.size - 1)
        block = steps[: stop - start]
        np.subtract(y[start + 1 : stop + 1], y[start:stop], out=block)
        np.abs(block, out=block)
        i = int(np.argmax(block))
        if block[i] > best:
            best, where = float(block[i]), start + i
    return where, best
