"""IDIM's rows near zero velocity and its friction columns (step 4 of :mod:`smcid.identify._idim`).

Where the velocity is near zero the friction force is not ``Fc sign(q')``: its sign is
uncertain, and a sticking axis's friction balances whatever force acts. A row stands for the
samples of its decimation cell (half a decimation step either side): it is dropped where the
velocity is near zero there, and near a stop (:func:`near_zero_rows`), so that at reversals
the share of rows dropped is about the share of samples near zero velocity. The sign(q')
column is the parallel-filtered sign at the rows kept (:func:`coulomb_column`). A log that
would lose most of its rows is fitted on all of them first, for the sensitivity check to judge
(:func:`smcid.identify._sensitivity.after_fallback`); one with too few rows left is refused,
saying whether the axis sticks (:func:`check_rows`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smcid._common.errors import DataError, InsufficientExcitationError

from ._filterbank import FilterBank, piecewise_constant_fir, value_changes
from ._leastsq import rms_of

#: Default zero-velocity threshold as a share of the RMS velocity.
ZERO_VELOCITY_SHARE = 0.05
#: Fewest rows the least squares need per fitted parameter.
MIN_ROWS_PER_PARAMETER = 10
#: Above this share of the candidate rows dropped for near-zero velocity, a log with too few
#: rows left is said to stick (the remedy is a velocity bias, not a lower threshold).
STICKING_SHARE = 0.5
#: Above this share of the rows dropped by the default zero-velocity threshold, every row is
#: fitted first (see :func:`smcid.identify._sensitivity.after_fallback`).
MAX_EXCLUDED_SHARE = 0.5
#: The sensitivity check refits a fit that dropped the rows near zero velocity with this many
#: times its threshold: estimates that then move depend on the friction at low speed.
WIDER_THRESHOLD = 2.0
#: Above this ratio of the share of rows dropped to the share of samples near zero velocity
#: (or below its inverse), a warning says the exclusion removes what it does not say.
SHARE_RATIO_LIMIT = 2.0
#: ... where the larger of the two shares is at least this.
MIN_SHARE_WARNED = 0.05


@dataclass(frozen=True)
class FrictionRows:
    """What fitting friction adds: the rows kept and the sign(q') column at them."""

    #: Rows (decimation grid) still used after the zero-velocity exclusion.
    keep: np.ndarray
    #: Names of the friction columns: ``("Fc", "offset")``, or ``("constant",)`` when sign(q')
    #: is the same at every row (Coulomb friction and offset are then one constant force).
    names: tuple[str, ...]
    threshold: float
    excluded: int
    coulomb: np.ndarray
    #: The full-rate velocity, kept only for the friction families' columns.
    velocity: np.ndarray | None
    #: For the sensitivity check: the rows near zero velocity at ``check_threshold`` (the
    #: default threshold when every row is used), and the sign(q') column at every candidate
    #: row (0 beyond the edges); None without the check.
    check_slow: np.ndarray | None = None
    check_threshold: float = 0.0
    coulomb_all: np.ndarray | None = None
    #: The rows near zero velocity at :data:`WIDER_THRESHOLD` times the threshold, for the
    #: sensitivity check of a fit that dropped rows; None otherwise.
    check_wide: np.ndarray | None = None
    #: The rows whose cell holds part of a stop (more than nd samples near zero velocity) at
    #: the check's threshold, around which a narrower band's refit drops more rows.
    check_stops: np.ndarray | None = None
    #: Share of the samples (away from the edges) with ``|q'| <= threshold``.
    samples_share: float = 0.0
    #: Share of the candidate rows whose parallel filter's main lobe holds such a sample (0
    #: with the threshold 0): the rows a rest or a reversal reaches, which the rest check
    #: reads (:mod:`smcid.identify._rest`).
    reach_share: float = 0.0
    #: Every row is fitted although the default threshold would drop most (``dropped``).
    fallback: bool = False
    dropped: int = 0
    #: Share of the samples near zero velocity, measured when few rows may remain.
    near_zero_share: float = 0.0

    @property
    def one_sign(self) -> bool:
        """sign(q') is the same all over the rows' filter supports."""
        return self.names == ("constant",)


def friction_rows(
    velocity: np.ndarray,
    kept: slice,
    keep: np.ndarray,
    taps: np.ndarray,
    bank: FilterBank,
    main_lobe: int,
    *,
    zero_velocity: float | None,
    keep_velocity: bool,
    sensitivity: bool = False,
) -> FrictionRows:
    """Drop the rows near zero velocity (step 4) and build the sign(q') column at the others.

    ``velocity`` is the full-rate filtered velocity; unless ``keep_velocity`` (the friction
    families' columns need it), it is overwritten by its sign (one full-length array less).
    ``zero_velocity = 0`` keeps every row. With ``sensitivity`` (and the default threshold), a
    log that would lose most of its rows keeps them all for a first fit (see
    :func:`smcid.identify._sensitivity.after_fallback`).
    """
    rms = rms_of(velocity[kept])
    default = ZERO_VELOCITY_SHARE * rms
    threshold = default if zero_velocity is None else float(zero_velocity)
    if threshold < 0 or not math.isfinite(threshold):
        raise DataError(f"zero_velocity={zero_velocity} must be a finite number >= 0")
    nd = bank.nd
    # A row stands for the samples of its decimation cell: it is dropped where the velocity
    # is near zero there (not wherever the filter's support reaches such a sample), and
    # within the main lobe of the parallel filter around a stop (see near_zero_rows).
    cell = nd // 2

    def near_zero(level: float, stops_out: list | None = None) -> np.ndarray:
        return near_zero_rows(velocity, level, cell, nd, stop_width=main_lobe, stops_out=stops_out)

    stops: list = []
    # The refits' exclusion at the same threshold is this one (with its stops).
    slow = near_zero(threshold, stops if sensitivity else None) if threshold > 0 else None
    slow = np.zeros_like(keep) if slow is None else slow
    candidates = keep
    excluded = int(np.count_nonzero(keep & slow))
    samples_share = 0.0
    if threshold > 0:
        near = np.abs(velocity[kept]) <= threshold
        samples_share = float(np.count_nonzero(near)) / max(near.size, 1)
    reach_share = 0.0
    if threshold > 0:
        reached = near_zero_rows(velocity, threshold, main_lobe, nd)
        reach_share = float(np.count_nonzero(keep & reached)) / max(int(keep.sum()), 1)
    # Also where too few rows would remain for the richest family (8 parameters).
    few = keep.sum() - excluded < 8 * MIN_ROWS_PER_PARAMETER
    fallback = (
        sensitivity
        and zero_velocity is None
        and (excluded > MAX_EXCLUDED_SHARE * keep.sum() or few)
    )
    # A log that never reverses (a torque step from rest): its rows near zero velocity are the
    # axis at rest, never part of the model, so there is nothing to fall back to while enough
    # rows remain for its one constant force.
    one_direction = threshold > 0 and _one_direction(velocity[kept], threshold)
    enough = keep.sum() - excluded >= 4 * MIN_ROWS_PER_PARAMETER
    fallback = fallback and not (one_direction and enough)
    near_zero_share = 0.0
    if fallback or keep.sum() - excluded < 4 * MIN_ROWS_PER_PARAMETER:
        # How much of the log is near zero velocity says why rows are missing.
        near_zero_share = samples_share
    check_slow = check_wide = None
    if sensitivity:
        # The refits change the exclusion: where the fit used every row they need the rows
        # at the default threshold; where it dropped some, those at a wider threshold (also
        # after a fallback to every row, which the fallback's own check may undo).
        check_slow = slow if threshold > 0 else near_zero(default, stops)
        if threshold > 0:
            check_wide = near_zero(WIDER_THRESHOLD * threshold)
    keep = candidates if fallback else keep & ~slow
    at_rest = np.abs(velocity) <= threshold if one_direction else None
    sign = np.sign(velocity, out=None if keep_velocity else velocity)
    if at_rest is not None:
        # The constant force of a log of one direction acts while the axis moves; at rest the
        # filtered velocity is noise of either sign.
        sign[at_rest] = 0.0
    coulomb_all = None
    if sensitivity:
        # At every candidate row (0 beyond the edges, where no refit reaches).
        coulomb_all = np.zeros(keep.size)
        coulomb_all[candidates] = coulomb_column(sign, taps, np.flatnonzero(candidates), nd, bank)
        coulomb = coulomb_all[keep]
    else:
        coulomb = coulomb_column(sign, taps, np.flatnonzero(keep), nd, bank)
    # One velocity sign at every row kept: the filtered sign of q' keeps one sign there (near
    # the excluded start from rest it is below 1, the FIR's tails reaching the rest): Coulomb
    # friction and the offset are then one constant force, not separable.
    one_sign = coulomb.size > 0 and bool(np.all(coulomb > 0) or np.all(coulomb < 0))
    return FrictionRows(
        keep=keep,
        names=("constant",) if one_sign else ("Fc", "offset"),
        threshold=0.0 if fallback else threshold,
        excluded=0 if fallback else excluded,
        coulomb=coulomb,
        velocity=velocity if keep_velocity else None,
        check_slow=check_slow,
        check_wide=check_wide,
        check_stops=stops[0] if stops else None,
        check_threshold=threshold if threshold > 0 else default,
        samples_share=samples_share,
        reach_share=reach_share,
        coulomb_all=coulomb_all,
        fallback=fallback,
        dropped=excluded,
        near_zero_share=near_zero_share,
    )


def _one_direction(velocity: np.ndarray, threshold: float) -> bool:
    """The velocity leaves ``[-threshold, threshold]`` on one side only: the axis moves one
    way, and rests (within the threshold's noise) otherwise."""
    if velocity.size == 0:
        return False
    low, high = float(velocity.min()), float(velocity.max())
    return (low >= -threshold and high > threshold) or (high <= threshold and low < -threshold)


def check_rows(axis: str, keep: np.ndarray, n_par: int, rows: FrictionRows | None) -> int:
    """The number of rows kept; InsufficientExcitationError when too few for ``n_par``.

    When the zero-velocity exclusion dropped most of them, the axis sticks: the message says
    how much of the log is near zero velocity, and that a velocity bias is the remedy.
    """
    n_rows = int(np.count_nonzero(keep))
    need = MIN_ROWS_PER_PARAMETER * n_par
    if (
        n_rows < need
        and rows is not None
        and rows.excluded > STICKING_SHARE * (n_rows + rows.excluded)
    ):
        raise InsufficientExcitationError(
            f"axis {axis!r}: the axis sticks: {100 * rows.near_zero_share:.0f} % of the log "
            f"is near zero velocity (|q'| <= {rows.threshold:.3g}), so {rows.excluded} of "
            f"{n_rows + rows.excluded} rows were dropped and only {n_rows} remain (need "
            f"{need}); Coulomb friction holds it where the input reverses: add a velocity bias "
            f"(smcid excite --bias) so that it keeps moving one way"
        )
    if n_rows < need:
        raise InsufficientExcitationError(
            f"axis {axis!r}: only {n_rows} usable rows after filtering, edges and "
            f"zero-velocity exclusion (need {MIN_ROWS_PER_PARAMETER * n_par}); use a longer log "
            f"or a lower zero_velocity"
        )
    return n_rows


def near_zero_rows(
    velocity: np.ndarray,
    threshold: float,
    half_width: int,
    nd: int,
    *,
    stop_width: int = 0,
    stops_out: list | None = None,
) -> np.ndarray:
    """For each row j (sample j nd): is ``|velocity| <= threshold`` within ``half_width``
    samples of it? With ``stop_width``, also: is a *stop* within ``stop_width`` samples of it,
    a run of more than nd samples near zero velocity (an axis at rest, not a reversal)?
    ``stops_out``, a list, receives the rows with a stop within ``half_width`` of them.

    A stop's force is held by friction at whatever level balances it, which no friction curve
    describes; the parallel filter carries it into the rows its main lobe reaches. A reversal
    crosses zero in a few samples, and what it carries is small.
    """
    n_rows = -(-velocity.size // nd)
    near = np.zeros(n_rows * nd, dtype=bool)
    np.less_equal(velocity, threshold, out=near[: velocity.size])
    near[: velocity.size] &= np.greater_equal(velocity, -threshold)
    rows = _rows_near(near, half_width, nd)
    if stop_width:
        edges = np.diff(near, prepend=False, append=False)
        starts, ends = np.flatnonzero(edges)[::2], np.flatnonzero(edges)[1::2]
        long = ends - starts > nd
        if np.any(long):
            # The runs are disjoint (a False sample between two), so the running sum of
            # their +1/-1 edges is 0 or 1: int8 holds it, and the sum stays in int8 (an int64
            # accumulator over the full rate costs some 50 times more).
            marks = np.zeros(near.size + 1, dtype=np.int8)
            marks[starts[long]] = 1
            marks[ends[long]] = -1
            resting = np.cumsum(marks[:-1], dtype=np.int8).view(bool)
            rows |= _rows_near(resting, stop_width, nd)
            if stops_out is not None:
                stops_out.append(_rows_near(resting, half_width, nd))
    if stops_out is not None and not stops_out:
        stops_out.append(np.zeros(n_rows, dtype=bool))
    return rows


def _rows_near(near: np.ndarray, half_width: int, nd: int) -> np.ndarray:
    """For each row j: does ``near`` (a mask of n_rows nd samples) hold a True within
    ``half_width`` samples of sample j nd?

    With ``half_width = whole nd + part``, row j's window ``[j nd - w, j nd + w]`` is made of
    the whole blocks j-whole .. j+whole-1 (block b = samples b nd .. b nd + nd-1), the last
    ``part`` samples of block j-whole-1 and the first part+1 samples of block j+whole. So
    three per-block flags (a flagged sample in the block, in its head, in its tail) and one
    running count over blocks answer every row, without a full-rate dilated mask.
    """
    n_rows = near.size // nd
    blocks = near.reshape(n_rows, nd)

    def any_of(columns: range) -> np.ndarray:
        flags = np.zeros(n_rows, dtype=bool)
        for column in columns:
            flags |= blocks[:, column]
        return flags

    whole, part = divmod(half_width, nd)
    head = any_of(range(part + 1))
    rows = np.zeros(n_rows, dtype=bool)
    if whole < n_rows:
        rows[: n_rows - whole] |= head[whole:]
    if part and whole + 1 < n_rows:
        rows[whole + 1 :] |= any_of(range(nd - part, nd))[: n_rows - whole - 1]
    if whole:
        in_block = head | any_of(range(part + 1, nd))
        # count[i] = flagged blocks before block i - whole, clipped to the log.
        count = np.zeros(n_rows + 1 + 2 * whole, dtype=np.int64)
        np.cumsum(in_block, out=count[whole + 1 : whole + 1 + n_rows])
        count[whole + 1 + n_rows :] = count[whole + n_rows]
        rows |= count[2 * whole : 2 * whole + n_rows] > count[:n_rows]
    return rows


#: Above this many (change of sign, row) pairs per sample, the sign(q') column goes through the
#: FFT filter bank, whose cost is about that of 0.25 pairs per sample (measured): a velocity
#: chattering around zero (an axis at rest) could otherwise make tens of millions of pairs.
MAX_SIGN_PAIRS_PER_SAMPLE = 0.25


def coulomb_column(
    sign: np.ndarray, taps: np.ndarray, rows: np.ndarray, nd: int, bank: FilterBank
) -> np.ndarray:
    """The parallel-filtered sign(q') at the rows: from its changes when they are few."""
    changes = value_changes(sign)
    pairs_per_change = -(-(taps.size - 1) // nd)
    if changes.size * pairs_per_change <= MAX_SIGN_PAIRS_PER_SAMPLE * sign.size:
        return piecewise_constant_fir(sign, taps, rows, nd, changes=changes)
    return bank.filter(sign, [(bank.fir_response(taps), nd)])[0][rows]
