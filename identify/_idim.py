"""Inverse-model least squares (Gautier's IDIM-LS) for arbitrary and closed-loop logs.

Model: ``J q'' + B q' + Fc sign(q') + offset = k u``. Steps (docs/method.md §6):

1. zero-phase Butterworth low-pass of the position (or velocity) at ``cutoff_hz``, which must be at
   least 5x the closed-loop bandwidth so the filter does not distort the motion;
2. central differences for q' and q'';
3. the regressor columns and the force k·u are low-passed by the *same* zero-phase (linear-phase
   FIR, centred) filter at ``cutoff_hz / 2`` and decimated together ("parallel filtering"),
   which keeps the linear model exact while discarding the band where differentiated noise
   dominates;
4. rows at the filter edges are dropped, and rows whose filter support contains a near-zero
   velocity are dropped too when friction is fitted: there the sign of q' is uncertain and a
   sticking axis does not obey ``Fc sign(q')`` at all;
5. ordinary least squares on column-scaled regressors; standard errors from the residual variance.

Steps 1-3 are linear and shift-invariant, so each regressor column is one zero-phase filter of
the output: ``|H|^2`` of the Butterworth (its forward-backward response) times the response of
the central difference and of the parallel FIR. :mod:`smcid.identify._filterbank` applies them by
overlap-save FFT (the output extended oddly beyond its ends, as filtfilt does), computing only
the decimated samples, and filters the sign(q') column from its changes of value (few in a
real log): the filtfilt-then-polyphase-FIR result to ~1e-12 at a fraction of the cost.
:mod:`smcid.identify._leastsq` solves the rows. Their heavy parts release the GIL, so the axes of a
log are identified in parallel threads, each with one BLAS thread
(:func:`smcid.identify._estimate.identify_logs`).

The residual is not white after filtering, and in closed loop the measurement noise feeds back
into u, so the least squares is biased by the loop: both are reported as warnings.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError, InsufficientExcitationError

from ._delay import DelayCheck, check_delay, delay_warnings, search_delays
from ._filterbank import (
    FilterBank,
    butterworth_power,
    butterworth_tail,
    lowpass_taps,
)
from ._friction_columns import FrictionColumns
from ._friction_families import FAMILIES, FamilyFit, friction_family, physical_violations
from ._friction_fit import fit_families
from ._friction_selection import Selection
from ._idim_rows import (
    MIN_SHARE_WARNED,
    SHARE_RATIO_LIMIT,
    FrictionRows,
    check_rows,
    coulomb_column,
    friction_rows,
)
from ._leastsq import LeastSquaresFit, least_squares, peak_of
from ._logs import AxisLog
from ._parameters import PARAMETER_NAMES, ParameterEstimate, ParameterView
from ._rest import rest_share
from ._sensitivity import (
    LADDER_STEPS,
    STICKING_LOG_SHARE,
    BandFit,
    FilteredRows,
    after_fallback,
    check_sensitivity,
    choose_band,
    ladder_fits,
)
from ._timing import TimingCheck, TimingEvidence, check_timing, timing_evidence
from ._tolerance import Tolerance

#: Half-length of the parallel (decimation) FIR filter, in periods of its cut-off.
FIR_LENGTH_PERIODS = 3.0
#: How the force at sample n is formed from the recorded input (docs/method.md §6.6):
#: "held" (u[n] held over [t_n, t_n+1), the force at t_n is (u[n-1] + u[n]) / 2) or
#: "sample" (the force at t_n is k u[n], the textbook IDIM).
INPUT_TIMINGS = ("held", "sample")


@dataclass(frozen=True)
class IdimResult(ParameterView):
    """IDIM-LS estimates of one axis (parameters in the units of k·u).

    Attributes
    ----------
    parameters : ParameterEstimate
        J, B, Fc and offset (Fc = offset = 0 without friction) with one-sigma standard errors
        from the residual variance (None when not fitted); read as ``result.J``, ...
    delay_s : float
        Input delay that fitted best, s (a whole number of samples).
    cutoff_hz : float
        Butterworth cut-off used on the position, Hz.
    decimation : int
        Decimation factor of the parallel filter.
    zero_velocity : float
        Velocity threshold below which rows were excluded (rad/s or m/s; 0 without friction).
    input_timing : str
        ``"held"`` or ``"sample"``: how the force at a sample was formed from u.
    n_rows : int
        Rows used in the least squares.
    excluded_rows : int
        Rows dropped for near-zero velocity.
    condition_number : float
        Condition number of the column-normalised regressor.
    relative_error_norm : float
        ``|k u - X theta| / |k u|`` over the rows used.
    fit_percent : float
        Force-prediction NRMSE fit, %: ``100 (1 - |f - f̂| / |f - mean(f)|)`` with f = k u.
    asymmetric : dict or None
        Asymmetric model fit (``Fv_pos``, ``Fv_neg``, ``C_pos``, ``C_neg`` and stderrs), where
        ``C_pos = Fc+ + offset`` and ``C_neg = offset - Fc-`` (offset and asymmetry are not
        separable).
    warnings : tuple of str
    sensitivity : dict or None
        The sensitivity check (:mod:`smcid.identify._sensitivity`), JSON-safe; None when not run.
    near_zero_share : float or None
        Share of the candidate rows whose parallel filter's main lobe holds a near-zero
        velocity at the threshold (dropped or not): how much of the log rests or reverses,
        for the rest check (:mod:`smcid.identify._rest`); None without friction.
    friction_negligible : bool or None
        Friction is too small to hold the axis
        (:func:`smcid.identify._sensitivity.friction_negligible`):
        rows near zero velocity and rest need no protection; None without friction.
    rest : tuple or None
        :func:`smcid.identify._rest.rest_share` of the log when the fit measured it (the fallback to
        every row does), for the quality check to reuse; not part of the diagnostics.
    """

    parameters: ParameterEstimate
    delay_s: float
    cutoff_hz: float
    decimation: int
    zero_velocity: float
    input_timing: str
    n_rows: int
    excluded_rows: int
    condition_number: float
    relative_error_norm: float
    fit_percent: float
    asymmetric: dict[str, float] | None
    warnings: tuple[str, ...]
    sensitivity: dict[str, Any] | None = None
    near_zero_share: float | None = None
    friction_negligible: bool | None = None
    rest: tuple[float, float, int] | None = None
    #: +1 or -1 when the velocity keeps that sign at every row (Fc then holds the lumped
    #: constant ``Fc + sign offset``, which may be negative); None when it reverses.
    velocity_sign: int | None = None
    delay_check: DelayCheck | None = None
    timing_check: TimingCheck | None = None
    family: FamilyFit | None = None
    selection: Selection | None = None
    stribeck_search: dict[str, Any] | None = None
    zero_velocity_samples_share: float | None = None
    zero_velocity_rows_share: float | None = None

    def friction(self) -> dict[str, Any] | None:
        """model.json ``friction``: the family, its parameters with standard errors, the
        curve and, with ``auto``, the selection; None without a friction fit."""
        if self.family is None:
            return None
        out = self.family.to_dict()
        try:
            out["curve"] = self.family.curve().to_dict()
        except ValueError:
            out["curve"] = None
        if self.family.family == "stribeck" and self.stribeck_search is not None:
            out["vs_search"] = dict(self.stribeck_search)
        if self.selection is not None:
            out["selection"] = self.selection.to_dict()
        return out

    def diagnostics(self) -> dict[str, Any]:
        """JSON-safe figures for model.json ``diagnostics``."""
        out: dict[str, Any] = {
            "fit_kind": "force_prediction",
            "cutoff_hz": self.cutoff_hz,
            "decimation": self.decimation,
            "zero_velocity": self.zero_velocity,
            "input_timing": self.input_timing,
            "n_rows": self.n_rows,
            "excluded_rows": self.excluded_rows,
            "zero_velocity_samples_share": self.zero_velocity_samples_share,
            "zero_velocity_rows_share": self.zero_velocity_rows_share,
            "condition_number": self.condition_number,
            "relative_error_norm": self.relative_error_norm,
        }
        if self.asymmetric is not None:
            out["asymmetric_friction"] = dict(self.asymmetric)
        if self.sensitivity is not None:
            out["sensitivity"] = self.sensitivity
        if self.velocity_sign is not None:
            out["velocity_sign"] = self.velocity_sign
        if self.delay_check is not None:
            out["delay_check"] = self.delay_check.to_dict()
        if self.timing_check is not None:
            out["timing_check"] = self.timing_check.to_dict()
        return out

    def to_dict(self) -> dict[str, Any]:
        """All estimates and diagnostics, JSON-safe (values first, then their errors)."""
        p = self.parameters
        out: dict[str, Any] = {"J": p.J, "B": p.B, "delay_s": self.delay_s}
        out.update(Fc=p.Fc, offset=p.offset)
        out.update((f"{name}_stderr", p.stderr(name)) for name in PARAMETER_NAMES)
        out.update(fit_percent=self.fit_percent, warnings=list(self.warnings))
        out.update(self.diagnostics())
        return out


@dataclass(frozen=True)
class _Filters:
    """The linear filters of one IDIM run (steps 1-3 of the module notes), at the log's rate.

    Central differences followed by the parallel filter are one FIR each (linear operations
    commute), evaluated only on the decimation grid: the full-rate derivatives are never built.
    """

    cutoff_hz: float
    decimation: int
    #: The parallel FIR, unit DC gain, centred.
    taps: np.ndarray
    #: Central first difference, per s.
    first: np.ndarray
    #: The FIRs of the output's two regressor columns: acceleration and velocity.
    derivative_taps: tuple[np.ndarray, np.ndarray]
    #: The FIR of the force column, k u averaged over the held sample and parallel-filtered.
    force_taps: np.ndarray
    #: The drive gain (the force FIRs include it).
    k: float
    bank: FilterBank
    #: Rows this close (samples) to either end of the log are dropped: the Butterworth
    #: transient (a few time constants) plus the FIR half-length.
    edge: int
    #: Half-width of the parallel FIR's main lobe (two of its cut-off periods), samples.
    main_lobe: int
    #: Corner of the parallel FIR: the band the least squares use, Hz.
    band_hz: float

    @property
    def half(self) -> int:
        """Half-length of the parallel FIR plus one, samples."""
        return (self.taps.size - 1) // 2 + 1


def identify_idim(
    log: AxisLog,
    *,
    k: float = 1.0,
    friction: bool | str = True,
    cutoff_hz: float | None = None,
    decimation: int | None = None,
    zero_velocity: float | None = None,
    asymmetric: bool = False,
    max_delay_samples: int = 0,
    closed_loop_warning: bool = True,
    input_timing: str = "held",
    sensitivity: bool = False,
    band_search: bool = False,
    tolerance: Tolerance | None = None,
) -> IdimResult:
    """Estimate J, B, Fc and offset from any log by inverse-model least squares.

    Parameters
    ----------
    log : AxisLog
        Validated log; position (rad or m) or velocity (rad/s or m/s) output.
    k : float
        Drive gain from u to force (N·m/V, ...); 1 for parameters per unit input.
    friction : bool or str
        The friction family (:mod:`smcid.identify._friction_families`): ``"coulomb"``,
        ``"asymmetric"``, ``"stribeck"``, ``"none"``, or ``"auto"`` (the one that predicts
        held-out blocks of the log best, :mod:`smcid.identify._friction_selection`); True is
        ``"coulomb"``, False ``"none"`` (Fc = offset = 0).
    cutoff_hz : float, optional
        Butterworth cut-off on the output, Hz; at least 5x the closed-loop bandwidth.
        Default fs/10 (:func:`smcid.identify._estimate.identify_axis` chooses one from the data).
    decimation : int, optional
        Decimation factor; default ``floor(0.8 fs / cutoff_hz)`` so that the parallel filter
        (at 0.4 fs / decimation) sits at about half the cut-off.
    zero_velocity : float, optional
        Rows with ``|q'|`` below this (rad/s or m/s) within the filter support are excluded when
        friction is fitted; 0 keeps every row. Default 5 % of the RMS velocity.
    asymmetric : bool
        Also fit the asymmetric model ``Fv± q' + C±`` per velocity sign (reported in
        ``asymmetric``).
    max_delay_samples : int
        Input delays 0..max_delay_samples (samples) are tried; the one with the smallest
        residual is kept and reported as ``delay_s``. Off (0) by default: in closed loop the
        noise fed back into u can make a wrong delay fit better (seen: +1 sample, B +5 %), so
        enable it only for open-loop logs or when the drive delay is known to matter.
    closed_loop_warning : bool
        Warn that closed-loop noise feedback biases the estimates (off for known open-loop logs).
    input_timing : str
        ``"held"`` (default): u[n] is held over [t_n, t_n+1), so the force at sample n is the
        mean of u[n-1] and u[n]; ``"sample"``: the force at t_n is k u[n] (textbook IDIM; on a
        held input it acts as a half-sample delay, J biased by about +B Ts/2).
    sensitivity : bool
        Refit with narrower bands and the zero-velocity rows toggled
        (:func:`smcid.identify._sensitivity.check_sensitivity`); a failed check adds warnings. With
        the default ``zero_velocity``, a log that would lose most rows to it is fitted on
        every row first (:func:`smcid.identify._sensitivity.after_fallback`).
    band_search : bool
        With ``sensitivity``: also narrow the band (on the decimated rows) until J and B stop
        moving (:func:`smcid.identify._sensitivity.choose_band`); the cut-off reported is then the
        equivalent one, ``cutoff_hz`` times the share of the band kept.
    tolerance : Tolerance, optional
        With ``sensitivity``: moves within it neither fail the check nor narrow the band
        (:class:`smcid.identify._tolerance.Tolerance`; default 1 % of J and B, and of the RMS
        force for Fc and offset).

    Returns
    -------
    IdimResult
        The estimates with their standard errors (in the units of k·u), the delay (s), the
        cut-off (Hz), decimation and zero-velocity threshold used, the rows used and excluded,
        the condition number, the fit (%), the friction family fitted, with ``sensitivity``
        the sensitivity check, and warnings where an estimate may be biased.

    Raises
    ------
    DataError
        Invalid options.
    InsufficientExcitationError
        Too few usable rows or a rank-deficient regressor.
    """
    try:
        mode = friction_family(friction)
    except ValueError as exc:
        raise DataError(str(exc)) from None
    fitted = mode != "none"
    filters = _design(
        log,
        k=k,
        cutoff_hz=cutoff_hz,
        decimation=decimation,
        delays=max_delay_samples,
        input_timing=input_timing,
    )
    _check_range(log, filters.derivative_taps[0], filters.force_taps)
    columns = _output_columns(log, filters, friction=fitted or sensitivity)
    kept, keep = _rows(log.n_samples, filters, max_delay_samples)
    candidates = keep
    rows = None
    rest = None
    missing = None
    if sensitivity and not fitted:
        # The sensitivity check asks whether a Coulomb term left out would matter.
        missing = _coulomb_at_every_row(columns.pop(), keep, filters)
    if fitted:
        rows = friction_rows(
            columns.pop(),
            kept,
            keep,
            filters.taps,
            filters.bank,
            filters.main_lobe,
            zero_velocity=zero_velocity,
            keep_velocity=asymmetric or mode in FAMILIES[1:] or mode == "auto",
            sensitivity=sensitivity,
        )
        keep = rows.keep
    names = ["J", "B", *(rows.names if rows is not None else ())]
    n_rows = check_rows(log.name, keep, len(names), rows)
    grid = _grid(keep)
    regressor = [column[grid] for column in columns]
    full_columns = columns if sensitivity else []
    del columns  # the full columns, when ``grid`` is an index array (it copies)
    if rows is not None and rows.one_sign:
        # One constant force (friction and offset) that acts while the axis moves: the
        # filtered |sign(q')|, 1 in motion, below 1 where the filter reaches a rest.
        regressor.append(np.abs(rows.coulomb))
    elif rows is not None:
        regressor.append(rows.coulomb)
        # The offset column is constant: the unit-gain filter leaves it unchanged away from
        # the dropped edges.
        regressor.append(np.ones(n_rows))
    delay, target, fit, force, delay_check, timing = _best_delay(
        log, filters, regressor, grid, names, max_delay_samples, input_timing
    )
    one_sign = rows is not None and rows.one_sign
    asym = None
    parallel = None
    if rows is not None and asymmetric and not one_sign:
        parallel = filters.bank.fir_response(filters.taps)
        asym = _asymmetric_fit(
            regressor[0], target, grid, rows.velocity, filters.bank, parallel, log.name
        )
    threshold = 0.0 if rows is None else rows.threshold
    excluded = 0 if rows is None else rows.excluded
    family = FamilyFit(
        "none" if rows is None else "coulomb",
        fit,
        violations=physical_violations("none" if rows is None else "coulomb", fit),
    )
    outcome = None
    family_notes: list[str] = []
    extra: list[tuple[str, np.ndarray]] = []
    if rows is not None and mode not in ("none", "coulomb"):
        if one_sign:
            if mode != "auto":  # (with auto the one-sign note says what is fitted)
                family_notes.append(
                    f"friction={mode!r}: the velocity keeps one sign, so no direction-dependent"
                    f" term is identifiable: the Coulomb model (one constant force) is fitted"
                )
        else:
            if parallel is None:
                parallel = filters.bank.fir_response(filters.taps)
            outcome = fit_families(
                mode,
                family,
                regressor,
                target,
                np.arange(grid.start, grid.stop) if isinstance(grid, slice) else grid,
                FrictionColumns(rows.velocity, filters.bank, parallel, kept),
                threshold=rows.threshold if rows.threshold > 0 else rows.check_threshold,
                guard=-(-filters.taps.size // filters.decimation),
                axis=log.name,
            )
            family_notes.extend(outcome.notes)
            family, extra = outcome.fit, outcome.extras[outcome.chosen]
            fit = family.fit
            regressor = [*regressor, *(column[grid] for _, column in extra)]
            names = [*names, *(name for name, _ in extra)]
    if rows is not None:
        rows = dataclasses.replace(rows, velocity=None)  # the families no longer need it
    band_ratio, notes, checked = 1.0, [], None
    negligible = None
    if sensitivity:
        friction_columns = (
            []
            if rows is None
            else [np.abs(rows.coulomb_all)]
            if one_sign
            else [rows.coulomb_all, None]
        )
        filtered = FilteredRows(
            columns=[*full_columns, *friction_columns, *(column for _, column in extra)],
            force=force,
            names=names,
            candidates=candidates,
            slow=None if rows is None else rows.check_slow,
            excluded=threshold > 0,
            zero_velocity=0.0 if rows is None else rows.check_threshold,
            wider=None if rows is None else rows.check_wide,
            stops=None if rows is None else rows.check_stops,
            band_hz=filters.band_hz,
            grid_hz=log.fs_hz / filters.decimation,
            missing_coulomb=missing,
        )
        first = BandFit(ratio=1.0, n_rows=n_rows, fit=fit)
        if rows is not None and rows.fallback:
            rest = rest_share(log)
            first, note = after_fallback(
                filtered,
                first,
                rest[0],
                log.name,
                rows.dropped,
                rows.near_zero_share,
                band_search=band_search,
                tolerance=tolerance,
            )
            notes.append(note)
            if first.n_rows != n_rows:
                filtered = dataclasses.replace(filtered, excluded=True)
                threshold, excluded = rows.check_threshold, rows.dropped
        ladder = ladder_fits(filtered, first, log.name, LADDER_STEPS if band_search else 2)
        chosen = choose_band(ladder) if band_search else first
        fit, n_rows, band_ratio = chosen.fit, chosen.n_rows, chosen.ratio
        checked = check_sensitivity(filtered, ladder, chosen, log.name, tolerance)
        negligible = checked.friction_negligible
        if (
            rows is not None
            and rows.fallback
            and "sticks" in notes[-1]
            and rest is not None
            and rest[0] > STICKING_LOG_SHARE
        ):
            # The rows near zero velocity could not be left out to check them, and the axis
            # rests over much of the log: fail. (Brief stops at reversals alone do not.)
            checked = dataclasses.replace(checked, causes=(*checked.causes, "zero_velocity"))
    if family.family != "none":
        family = dataclasses.replace(
            family, fit=fit, violations=physical_violations(family.family, fit)
        )
    parameters = _parameters(fit, rows)
    timing_check = None
    if timing is not None:
        stderr = _stderrs(parameters)
        timing_check = check_timing(
            timing,
            {"J": parameters.J, "B": parameters.B},
            stderr if checked is None else checked.total_stderr(stderr),
            tolerance,
        )
        if timing_check.supported != input_timing and delay_check is not None:
            # A delay of half a sample is the other input timing's: the timing check names
            # it, by its own materiality, with its remedy.
            if timing_check.supported != "either" and delay_check.failed:
                delay_check = dataclasses.replace(delay_check, failed=False)
    samples_share = rows_share = None
    if rows is not None and threshold > 0:
        samples_share = rows.samples_share
        rows_share = excluded / max(int(candidates.sum()), 1)
    position = log.output_kind == "position"
    warnings = (
        *notes,
        *family_notes,
        *_exclusion_warnings(samples_share, rows_share, threshold),
        *_warnings(
            fit,
            closed_loop=closed_loop_warning,
            one_sign=int(np.sign(rows.coulomb[0])) if one_sign else 0,
        ),
        *_family_warnings(family),
        *(() if checked is None else checked.warnings(log.name, position=position)),
        *delay_warnings(delay, delay_check),
        *_timing_warnings(timing_check),
    )
    return IdimResult(
        parameters=parameters,
        delay_s=delay / log.fs_hz,
        cutoff_hz=filters.cutoff_hz * band_ratio,
        decimation=filters.decimation,
        zero_velocity=threshold,
        input_timing=input_timing,
        n_rows=n_rows,
        excluded_rows=excluded,
        condition_number=fit.condition_number,
        relative_error_norm=fit.relative_error_norm,
        fit_percent=fit.fit_percent,
        asymmetric=asym,
        warnings=warnings,
        sensitivity=(
            None if checked is None else checked.to_dict(_stderrs(parameters), position=position)
        ),
        near_zero_share=None if rows is None else rows.reach_share,
        friction_negligible=negligible,
        rest=rest,
        velocity_sign=int(np.sign(rows.coulomb[0])) if one_sign else None,
        delay_check=delay_check,
        timing_check=timing_check,
        family=None if one_sign else family,
        selection=None if outcome is None else outcome.selection,
        stribeck_search=None if outcome is None else outcome.search,
        zero_velocity_samples_share=samples_share,
        zero_velocity_rows_share=rows_share,
    )


def _timing_warnings(check: TimingCheck | None) -> tuple[str, ...]:
    """The input-timing check's warning: a failed check, or a material move the log cannot
    decide (:mod:`smcid.identify._timing`)."""
    if check is None:
        return ()
    if check.failed:
        return (check.warning(),)
    undecided = check.undecided_warning()
    return () if undecided is None else (undecided,)


def _exclusion_warnings(
    samples_share: float | None, rows_share: float | None, threshold: float
) -> tuple[str, ...]:
    """A warning when the zero-velocity exclusion dropped a share of the rows unlike the share
    of samples near zero velocity (more than SHARE_RATIO_LIMIT times, either way), where the
    larger share is at least MIN_SHARE_WARNED (a few rows either way do not matter)."""
    if samples_share is None or rows_share is None:
        return ()
    low, high = sorted((samples_share, rows_share))
    if high <= SHARE_RATIO_LIMIT * low or high < MIN_SHARE_WARNED:
        return ()
    why = (
        "the axis stops (runs of samples near zero velocity), and a stop's force, which no "
        "friction curve describes, reaches the rows within the parallel filter's main lobe"
        if rows_share > samples_share
        else "the samples near zero velocity fall in few rows' cells"
    )
    return (
        f"the zero-velocity exclusion (|q'| <= {threshold:.3g}) dropped {100 * rows_share:.3g} % "
        f"of the rows for {100 * samples_share:.3g} % of the samples near zero velocity: {why}",
    )


def _family_warnings(family: FamilyFit) -> tuple[str, ...]:
    """What a family's fit reached: a physical limit broken, a Stribeck term at its bound."""
    out = []
    if family.violations:
        out.append(
            f"the {family.family} friction fit breaks a physical limit "
            f"({', '.join(family.violations)}): it is not a friction curve"
        )
    bounds = [b for b in family.at_bound if b.startswith("Fs_")]
    if bounds:
        sides = " and ".join("forward" if b == "Fs_pos" else "backward" for b in bounds)
        out.append(
            f"the Stribeck rise reached its bound (Fs = Fc) {sides}: the data show no "
            f"breakaway above the Coulomb level there"
        )
    if "vs" in family.at_bound:
        out.append(
            f"the Stribeck velocity vs = {family.vs:.3g} is at the edge of the speeds the log "
            f"resolves: it is not determined by the data"
        )
    return tuple(out)


def lowest_cutoff_hz(n_samples: int, fs_hz: float) -> float:
    """The lowest IDIM cut-off, Hz, whose filters leave rows in a log of ``n_samples``.

    Both filter edges, each about ``(2 FIR_LENGTH_PERIODS + 4) fs / cutoff`` samples, must
    leave rows to fit.
    """
    return (4.0 * FIR_LENGTH_PERIODS + 8.0) * fs_hz / n_samples


def _design(
    log: AxisLog,
    *,
    k: float,
    cutoff_hz: float | None,
    decimation: int | None,
    delays: int,
    input_timing: str,
) -> _Filters:
    """Check the options and design the filters for ``log`` (``delays``: longest input delay
    tried, samples)."""
    fs = log.fs_hz
    cutoff = fs / 10.0 if cutoff_hz is None else float(cutoff_hz)
    if not 0 < cutoff < 0.5 * fs:
        raise DataError(f"cutoff_hz={cutoff} must be in (0, fs/2 = {0.5 * fs:g}) Hz")
    # Checked before a filter that long is even allocated.
    if cutoff < lowest_cutoff_hz(log.n_samples, fs):
        if cutoff_hz is None:
            raise InsufficientExcitationError(
                f"axis {log.name!r}: {log.n_samples} samples are too short for IDIM at the "
                f"default cut-off {cutoff:g} Hz: the filters' edges would take the whole log; "
                f"use a log of at least {math.ceil(lowest_cutoff_hz(1, fs) / cutoff)} samples"
            )
        raise DataError(
            f"cutoff_hz={cutoff:g} is too low for {log.n_samples} samples at {fs:g} Hz: the "
            f"filters' edges would take the whole log; use cutoff_hz >= "
            f"{lowest_cutoff_hz(log.n_samples, fs):.3g} Hz or a longer log"
        )
    nd = max(1, math.floor(0.8 * fs / cutoff)) if decimation is None else int(decimation)
    if nd < 1:
        raise DataError(f"decimation={decimation} must be >= 1")
    if not 0 <= delays <= 100:
        raise DataError(f"max_delay_samples={delays} must be in [0, 100]")
    if not math.isfinite(k) or k == 0:
        raise DataError(f"gain k={k} must be finite and nonzero")
    if input_timing not in INPUT_TIMINGS:
        raise DataError(f"input_timing={input_timing!r} must be one of {', '.join(INPUT_TIMINGS)}")
    ts = 1.0 / fs
    parallel_hz = min(0.4 * fs / nd, 0.5 * cutoff)
    taps = lowpass_taps(2 * math.ceil(FIR_LENGTH_PERIODS * fs / parallel_hz) + 1, parallel_hz / fs)
    half = (taps.size - 1) // 2 + 1
    first = np.array([1.0, 0.0, -1.0]) / (2.0 * ts)
    second = np.array([1.0, -2.0, 1.0]) / ts**2
    if log.output_kind == "position":
        derivative_taps = (np.convolve(taps, second), np.convolve(taps, first))
    else:
        derivative_taps = (np.convolve(taps, first), taps)
    # u[n] is held over [n Ts, (n+1) Ts): at the sample instant, where the central differences
    # are centred, the held input is best represented by the mean of u[n-1] and u[n].
    # Regressing on u[n] itself would act as a half-sample delay (J biased by +B Ts/2). The mean
    # is folded into the parallel filter of the force, so no centred copy is made; both force
    # FIRs have the same centre tap (the mean's second tap is u[n-1]).
    force_taps = k * (np.convolve(taps, [0.5, 0.5]) if input_timing == "held" else taps)
    return _Filters(
        cutoff_hz=cutoff,
        decimation=nd,
        taps=taps,
        first=first,
        derivative_taps=derivative_taps,
        force_taps=force_taps,
        k=k,
        bank=FilterBank.for_filters(nd, overlap=half + 1 + delays + butterworth_tail(cutoff / fs)),
        edge=half + math.ceil(4.0 * fs / cutoff),
        main_lobe=math.ceil(2.0 * fs / parallel_hz),
        band_hz=parallel_hz,
    )


def _output_columns(log: AxisLog, filters: _Filters, *, friction: bool) -> list[np.ndarray]:
    """The acceleration and velocity columns on the decimation grid, in one pass over the
    output; with ``friction`` also the full-rate velocity, last.

    The zero-phase Butterworth on the output is ``|H|``^2 on the FFT grid, applied together with
    each column's FIR; the output is extended oddly beyond its ends, as filtfilt does.
    """
    bank, nd = filters.bank, filters.decimation
    smoothing = butterworth_power(bank.n_fft, filters.cutoff_hz / log.fs_hz)
    output_filters = [(smoothing * bank.fir_response(taps), nd) for taps in filters.derivative_taps]
    if friction:
        gradient = bank.fir_response(filters.first, 1) if log.output_kind == "position" else 1.0
        output_filters.append((smoothing * gradient, 1))
    return bank.filter(log.y, output_filters, odd_extension=True)


def _rows(n_samples: int, filters: _Filters, delays: int) -> tuple[slice, np.ndarray]:
    """The samples away from the filter edges, and the rows (samples 0, nd, 2 nd, ...) in them.

    At either end the longest input delay tried (``delays``, either way) is dropped too, so
    that no delayed force reaches beyond the log.
    """
    nd = filters.decimation
    kept = slice(filters.edge + delays, n_samples - filters.edge - delays)
    keep = np.zeros(-(-n_samples // nd), dtype=bool)
    keep[-(-kept.start // nd) : -(-kept.stop // nd)] = True
    return kept, keep


def _grid(keep: np.ndarray) -> np.ndarray | slice:
    """The indices of the kept rows; a slice (no copy when indexing) when they are one run,
    as they are without friction."""
    grid = np.flatnonzero(keep)
    if grid.size and grid[-1] - grid[0] + 1 == grid.size:
        return slice(int(grid[0]), int(grid[-1]) + 1)
    return grid


def _best_delay(
    log: AxisLog,
    filters: _Filters,
    regressor: list[np.ndarray],
    grid: np.ndarray | slice,
    names: list[str],
    delays: int,
    input_timing: str,
) -> tuple[int, np.ndarray, LeastSquaresFit, np.ndarray, DelayCheck | None, TimingEvidence | None]:
    """The input delay (samples, -delays..delays: :func:`smcid.identify._delay.search_delays`)
    whose force the regressor explains best, that force at the rows, its least-squares fit,
    that force at every grid row, and (no delay searched) the check for one
    (:func:`smcid.identify._delay.check_delay`) and the other input timing's residual
    comparison (:func:`smcid.identify._timing.timing_evidence`).

    All the delayed forces come from one pass over u. The force goes through the output's
    zero-phase Butterworth too, so that the linear model holds exactly: the Butterworth bends
    the top of the band (0.4 % at half its cut-off), enough to bias J in a closed loop whose
    acceleration sits there.
    """
    bank, half, nd = filters.bank, filters.half, filters.decimation
    smoothing = butterworth_power(bank.n_fft, filters.cutoff_hz / log.fs_hz)
    shifts = range(-delays, delays + 1)
    force_filters = [
        (smoothing * bank.fir_response(filters.force_taps, half - 1 - d), nd) for d in shifts
    ]
    if delays == 0:
        derivative_taps = np.convolve(filters.force_taps, filters.first)
        force_filters.append((smoothing * bank.fir_response(derivative_taps, half), nd))
        # The other input timing's force (both force FIRs share their centre tap).
        other_taps = filters.k * (
            np.convolve(filters.taps, [0.5, 0.5]) if input_timing == "sample" else filters.taps
        )
        force_filters.append((smoothing * bank.fir_response(other_taps, half - 1), nd))
    forces = bank.filter(log.u, force_filters)
    other = forces.pop() if delays == 0 else None
    derivative = forces.pop() if delays == 0 else None
    delay, target, fit, force = search_delays(
        log, list(zip(shifts, forces, strict=True)), regressor, grid, names
    )
    check = timing = None
    if derivative is not None and other is not None:
        check = check_delay(log, derivative[grid], regressor, target, names, fit)
        timing = timing_evidence(
            input_timing, regressor, target, other[grid], names, fit, check.delay_samples, log.name
        )
    return delay, target, fit, force, check, timing


def _coulomb_at_every_row(velocity: np.ndarray, keep: np.ndarray, filters: _Filters) -> np.ndarray:
    """The parallel-filtered sign(q') at every grid row (0 beyond the candidates)."""
    out = np.zeros(keep.size)
    out[keep] = coulomb_column(
        np.sign(velocity), filters.taps, np.flatnonzero(keep), filters.decimation, filters.bank
    )
    return out


def _parameters(fit: LeastSquaresFit, rows: FrictionRows | None) -> ParameterEstimate:
    """The estimate from the fitted columns (``rows``: the friction columns, None without).

    With one velocity sign the constant force is reported as Fc (of that sign), offset 0.
    """
    values = {
        "J": fit.value("J"),
        "B": fit.value("B"),
        "J_stderr": fit.error("J"),
        "B_stderr": fit.error("B"),
    }
    if rows is None:
        return ParameterEstimate(**values)
    if rows.one_sign:
        sign = float(np.sign(rows.coulomb[0]))
        return ParameterEstimate(
            **values, Fc=sign * fit.value("constant"), Fc_stderr=fit.error("constant")
        )
    return ParameterEstimate(
        **values,
        Fc=fit.value("Fc"),
        offset=fit.value("offset"),
        Fc_stderr=fit.error("Fc"),
        offset_stderr=fit.error("offset"),
    )


def _warnings(fit: LeastSquaresFit, *, closed_loop: bool, one_sign: int) -> tuple[str, ...]:
    """What the user should know about this fit: the loop's bias, poor excitation, one sign."""
    warnings = []
    if closed_loop:
        warnings.append(
            "IDIM assumes the output noise is uncorrelated with u; in a closed-loop log it is "
            "not, so the estimates carry a loop-dependent bias (small when the noise is small)"
        )
    if fit.condition_number > 1e4:
        warnings.append(
            f"regressor condition number {fit.condition_number:.3g} > 1e4: "
            f"the log excites the parameters poorly"
        )
    if one_sign:
        warnings.append(one_sign_note(one_sign))
    return tuple(warnings)


def one_sign_note(sign: int) -> str:
    """What Fc means on a log whose velocity keeps the sign ``sign`` (+1 or -1)."""
    direction, op = ("positive", "+") if sign > 0 else ("negative", "-")
    return (
        f"velocity keeps one sign ({direction}): Coulomb friction and the offset act as one "
        f"constant force, reported as Fc = Fc {op} offset (offset 0); it is negative where the "
        f"offset (gravity, a cable, the drive's offset) pushes the axis along its motion, "
        f"which a log of one direction cannot tell from friction"
    )


def _stderrs(parameters: ParameterEstimate) -> dict[str, float | None]:
    """The standard errors of J, B, Fc and offset by name."""
    return {name: parameters.stderr(name) for name in PARAMETER_NAMES}


def _check_range(log: AxisLog, acceleration_taps: np.ndarray, force_taps: np.ndarray) -> None:
    """DataError when the filtered columns could leave the float range (they would be inf/NaN).

    Each filtered value is bounded by the peak of its input times the l1 norm of its filter
    (the zero-phase Butterworth adds at most a factor 2); a margin of 1e-8 below the largest
    float leaves room for the sums of the least squares.
    """
    limit = 1e-8 * np.finfo(float).max
    for role, values, gain in (
        ("output", log.y, 2.0 * float(np.sum(np.abs(acceleration_taps)))),
        ("input", log.u, float(np.sum(np.abs(force_taps)))),
    ):
        peak = peak_of(values)
        if peak * gain > limit:
            what = "its derivatives" if role == "output" else "the force k*u"
            raise DataError(
                f"axis {log.name!r}: {role} values up to {peak:.3g} make {what} overflow "
                f"(filter gain {gain:.3g}); rescale the {role} column (its unit)"
            )


def _asymmetric_fit(
    acceleration: np.ndarray,
    target: np.ndarray,
    grid: np.ndarray | slice,
    velocity: np.ndarray,
    bank: FilterBank,
    parallel: np.ndarray,
    axis: str,
) -> dict[str, float]:
    """Refit with separate viscous and Coulomb terms per velocity sign."""
    positive = (velocity > 0).astype(float)
    negative = 1.0 - positive
    extra = [
        bank.filter(c, [(parallel, bank.nd)])[0][grid]
        for c in (velocity * positive, velocity * negative, positive, negative)
    ]
    names = ["J", "Fv_pos", "Fv_neg", "C_pos", "C_neg"]
    fit = least_squares([acceleration, *extra], target, names, axis)
    out = {}
    for name in names[1:]:
        out[name] = fit.value(name)
        out[f"{name}_stderr"] = fit.error(name)
    out["J"] = fit.value("J")
    return out


@dataclass(frozen=True)
class FilteredColumns:
    """IDIM's filtered columns at its rows: what the inverse model sees of a log.

    The acceleration and velocity columns are the zero-phase low-passed output differentiated
    (steps 1-2 of the module notes) and parallel-filtered, the force column ``k·u`` through
    the same parallel filter (step 3), on the decimated rows away from the filter edges; so
    ``force - J·acceleration - B·velocity`` is everything the model ``J q'' + B q'`` leaves out,
    filtered alike (docs/method.md §6).

    Attributes
    ----------
    t_s : numpy.ndarray
        Time of each row from the log's first sample, s.
    acceleration, velocity : numpy.ndarray
        q'' (rad/s², m/s²) and q' (rad/s, m/s) at the rows.
    force : numpy.ndarray
        k·u at the rows (units of k·u).
    cutoff_hz : float
        Butterworth cut-off on the output, Hz.
    decimation : int
        Decimation factor of the rows.
    """

    t_s: np.ndarray
    acceleration: np.ndarray
    velocity: np.ndarray
    force: np.ndarray
    cutoff_hz: float
    decimation: int


def filtered_columns(
    log: AxisLog,
    *,
    k: float = 1.0,
    cutoff_hz: float | None = None,
    decimation: int | None = None,
    input_timing: str = "held",
) -> FilteredColumns:
    """The filtered acceleration, velocity and force of ``log`` at IDIM's rows.

    Parameters as :func:`identify_idim` (no zero-velocity exclusion: every row away from the
    edges is kept); ``input_timing`` should be the one the model was identified with, so the
    force is regressed on the same instant as J and B were.

    Raises
    ------
    DataError
        Invalid options, or a log too short for the filters (no row left).
    """
    filters = _design(
        log,
        k=k,
        cutoff_hz=cutoff_hz,
        decimation=decimation,
        delays=0,
        input_timing=input_timing,
    )
    _check_range(log, filters.derivative_taps[0], filters.force_taps)
    acceleration, velocity = _output_columns(log, filters, friction=False)
    _, keep = _rows(log.n_samples, filters, 0)
    grid = np.flatnonzero(keep)
    if grid.size == 0:
        raise DataError(
            f"axis {log.name!r}: {log.n_samples} samples leave no row after the filter edges "
            f"({filters.edge} samples at each end); use a longer log"
        )
    bank = filters.bank
    force_filter = (bank.fir_response(filters.force_taps, filters.half - 1), filters.decimation)
    (force,) = bank.filter(log.u, [force_filter])
    return FilteredColumns(
        t_s=grid * filters.decimation / log.fs_hz,
        acceleration=acceleration[grid],
        velocity=velocity[grid],
        force=force[grid],
        cutoff_hz=filters.cutoff_hz,
        decimation=filters.decimation,
    )
