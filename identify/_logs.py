"""Reading and validating logs of robot axes (one file, one or more axes): CSV through
:mod:`smcid.identify._csvtable`, MATLAB ``.mat`` or Parquet through :mod:`smcid.identify._formats`
(by suffix), all validated alike here.

Outputs are converted to SI at this edge: positions to rad or m, velocities to rad/s or m/s.
Inputs keep their unit (V, A, N·m or N): it is only a label for the parameters' units.

Every problem found is raised as a one-line :class:`~smcid._common.errors.DataError` naming the
file, column and row (in a CSV its file line, the header being line 1), and echoing the offending
value. A row with fewer fields than the header, or a blank line, shows up as an empty
(non-finite) cell.

The file is size-checked before it is read (:data:`MAX_LOG_BYTES`), and a log that is not a
regular file (a pipe such as ``<(cat log.csv)``, a FIFO, ``/dev/stdin``) is read once into a
buffer that the header sniff and the parser both read from the start, so no row is lost
(:func:`smcid._common.inputs.open_input`).

Beyond single cells, the data are checked for what a logger does wrong: a time step outside
:data:`FS_RANGE_HZ` (a time column in another unit), and (:mod:`smcid.identify._logfaults`) values
too small to compute with, a spike and a dropout; each is an error naming the column, the
rows and their times.

Clipped input (a drive at its limit) is a *warning*, not an error: the recorded input is still
what the drive was asked for, the model is wrong only while clipped, and closed-loop logs often
touch the limit briefly. The warning says how much of the log sits at the limit.
"""

from __future__ import annotations

import functools
import math
import os
import re
from collections.abc import Collection, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from smcid._common.errors import DataError, InsufficientExcitationError
from smcid._common.inputs import is_stream, open_input

from ._csvtable import read_csv_columns
from ._formats import read_columns, table_kind
from ._logfaults import check_glitches, check_magnitude

#: Output units: factor to SI, kind, and whether the axis is linear (m) rather than rotary (rad).
OUTPUT_UNITS: dict[str, tuple[float, str, bool]] = {
    "rad": (1.0, "position", False),
    "deg": (math.pi / 180.0, "position", False),
    "m": (1.0, "position", True),
    "mm": (1e-3, "position", True),
    "rad/s": (1.0, "velocity", False),
    "rpm": (2.0 * math.pi / 60.0, "velocity", False),
    "m/s": (1.0, "velocity", True),
    "counts": (1.0, "position", False),
}
#: Units that ``counts`` can be scaled to with ``counts_per_unit``.
COUNTS_UNITS = ("rad", "deg", "m", "mm")
#: Encoder resolutions accepted, counts per unit: from a coarse scale to the finest encoders.
COUNTS_PER_UNIT_RANGE = (1e-6, 1e12)
INPUT_UNITS = ("V", "A", "N*m", "N")
#: The input unit of a log read without one (and of a model file without ``input_unit``).
DEFAULT_INPUT_UNIT = "V"
TIME_UNITS: dict[str, float] = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
OUTPUT_KINDS = ("position", "velocity")
#: Share of samples at the input's extreme value (in runs) above which the input counts as clipped.
CLIP_FRACTION = 0.01
CLIP_RUN = 3
MEDIAN_SAMPLES = 100_000
#: Largest log read, bytes (about 10^8 rows of four columns); checked before reading.
MAX_LOG_BYTES = 4 * 1024**3
#: Sampling rates accepted, Hz: outside, the time column is in another unit than --time-unit
#: says (or the derivatives leave the float range).
FS_RANGE_HZ = (1e-3, 1e7)
#: Above this jitter (largest step deviation, as a fraction of the median step) a log's
#: input and output are resampled onto the uniform grid of its mean step, by linear
#: interpolation in the logged times: the estimators' derivatives assume uniform steps, and
#: steps scattering by a few percent put that scatter into q'' (an errors-in-variables bias
#: of J). Linear interpolation, well below the Nyquist rate and before the IDIM low-pass,
#: costs far less than it removes (docs/identification.md).
RESAMPLE_JITTER = 5e-3


@dataclass(frozen=True)
class AxisColumns:
    """Which CSV columns hold one axis' input and output.

    Attributes
    ----------
    name : str
        Axis name used in the model (e.g. ``"axis1"``).
    input_col, output_col : str
        Column names of the input u and the measured output y.
    output : OutputScale, optional
        This axis' output unit, where the axes of one log differ (a SCARA's rotary joints in
        deg beside its vertical axis in mm, or encoders of different resolutions); None takes
        the ``output`` given to :func:`read_log`.
    reference_col : str, optional
        Column of the position reference the axis' loop tracked (a closed-loop log), in the
        output's unit; read into :attr:`AxisLog.reference`.
    """

    name: str
    input_col: str
    output_col: str
    output: OutputScale | None = None
    reference_col: str | None = None


@dataclass(frozen=True)
class AxisLog:
    """One axis of a validated log, in SI units, uniformly sampled.

    Attributes
    ----------
    name : str
        Axis name.
    u : numpy.ndarray
        Input, shape (n,), in ``input_unit`` (V, A, N·m or N).
    y : numpy.ndarray
        Output, shape (n,): position (rad or m) or velocity (rad/s or m/s), per ``output_kind``.
    output_kind : str
        ``"position"`` or ``"velocity"``.
    linear : bool
        True for a prismatic axis (m), False for a rotary one (rad).
    input_unit : str
        Unit label of u.
    fs_hz : float
        Sampling rate, Hz (from the mean time step).
    t0_s : float
        Time of the first sample, s.
    warnings : tuple of str
        Data-quality warnings (clipped input, jitter within tolerance, ...).
    jitter : float
        Largest deviation of a time step from the median step, as a fraction of that step.
    reference : numpy.ndarray or None
        The position reference the axis' loop tracked, shape (n,), rad or m (converted like
        the output); None when not logged.
    doubts : tuple of str
        What makes the log's figures implausible (an input in V beyond any drive's command):
        each fails the identification's quality check (exit 3), as a warning would not.
    """

    name: str
    u: np.ndarray
    y: np.ndarray
    output_kind: str
    linear: bool
    input_unit: str
    fs_hz: float
    t0_s: float
    warnings: tuple[str, ...]
    jitter: float
    reference: np.ndarray | None = None
    doubts: tuple[str, ...] = ()

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.u.shape[-1])

    @property
    def ts_s(self) -> float:
        """Sampling period, s."""
        return 1.0 / self.fs_hz


@dataclass(frozen=True)
class OutputScale:
    """How the recorded output converts to SI.

    Attributes
    ----------
    unit : str
        One of :data:`OUTPUT_UNITS`.
    counts_per_unit : float or None
        Encoder counts per ``counts_unit`` (only for ``unit="counts"``).
    counts_unit : str
        Unit the counts scale to: rad, deg, m or mm.
    """

    unit: str = "rad"
    counts_per_unit: float | None = None
    counts_unit: str = "rad"

    def factor_kind_linear(self) -> tuple[float, str, bool]:
        """Factor to SI, output kind and linearity; DataError for an invalid combination."""
        if self.unit not in OUTPUT_UNITS:
            valid = ", ".join(OUTPUT_UNITS)
            raise DataError(f"output_unit={self.unit!r} must be one of {valid}")
        factor, kind, linear = OUTPUT_UNITS[self.unit]
        if self.unit != "counts":
            if self.counts_per_unit is not None:
                raise DataError(
                    f"counts_per_unit={self.counts_per_unit} needs output_unit='counts', "
                    f"got {self.unit!r}"
                )
            return factor, kind, linear
        if self.counts_per_unit is None:
            raise DataError(
                "output_unit='counts' needs counts_per_unit (counts per rad, deg, m or mm)"
            )
        cpu = self.counts_per_unit
        if not math.isfinite(cpu) or cpu <= 0:
            raise DataError(f"counts_per_unit={cpu} must be a finite number > 0")
        low, high = COUNTS_PER_UNIT_RANGE
        if not low <= cpu <= high:
            raise DataError(f"counts_per_unit={cpu} must be in [{low:g}, {high:g}]")
        if self.counts_unit not in COUNTS_UNITS:
            valid = ", ".join(COUNTS_UNITS)
            raise DataError(f"counts_unit={self.counts_unit!r} must be one of {valid}")
        unit_factor, _, linear = OUTPUT_UNITS[self.counts_unit]
        return unit_factor / cpu, "position", linear


def read_log(
    path: str | Path,
    axes: Sequence[AxisColumns],
    *,
    time_col: str = "time_s",
    time_unit: str = "s",
    output: OutputScale | None = None,
    output_kind: str | None = None,
    input_unit: str = "V",
    min_samples: int = 16,
    jitter_tol: float = 0.05,
    fs_hz: float | None = None,
) -> tuple[AxisLog, ...]:
    """Read a log once and return each requested axis, validated and in SI units.

    Parameters
    ----------
    path : str or Path
        CSV file with a header line, or a ``.mat`` / ``.parquet`` file whose variables or
        columns are named by ``time_col`` and ``axes``.
    axes : sequence of AxisColumns
        Axes to extract (names must be unique).
    time_col : str
        Column with the sample time, in ``time_unit``.
    time_unit : str
        ``"s"``, ``"ms"`` or ``"us"``.
    output : OutputScale, optional
        Unit of the output columns (default rad), for the axes without their own
        (:attr:`AxisColumns.output`).
    output_kind : str, optional
        ``"position"`` or ``"velocity"``; must agree with every axis' unit when given.
    input_unit : str
        Unit label of the inputs: V, A, N*m or N.
    min_samples : int
        Fewest samples accepted (the estimator sets it).
    jitter_tol : float
        Largest accepted deviation of a time step from the median step, as a fraction of it.
    fs_hz : float, optional
        Sampling rate, Hz, of a log without a time column: sample n is at n / fs_hz s, and
        ``time_col`` is not read.

    Returns
    -------
    tuple of AxisLog

    Raises
    ------
    DataError
        Any problem with the file or options, in one line naming column, line and value.
    InsufficientExcitationError
        A constant input or output.
    """
    path = Path(path)
    _check_options(axes, output_kind, input_unit, time_unit, jitter_tol)
    scales = _output_scales(axes, output or OutputScale(), output_kind)
    if fs_hz is not None and not (math.isfinite(fs_hz) and fs_hz > 0):
        raise DataError(f"fs_hz={fs_hz} must be a finite number > 0 (the sampling rate, Hz)")
    columns = _columns_needed(None if fs_hz is not None else time_col, axes)
    if table_kind(path) is not None and is_stream(path):
        raise DataError(
            f"{path}: a {path.suffix} log is read by seeking: give a regular file, not a pipe"
        )
    with open_input(path, max_bytes=MAX_LOG_BYTES, what="log") as source:
        data = _read_columns(path, source, columns, inputs={spec.input_col for spec in axes})
    if fs_hz is not None:
        rows = next(iter(data.values())).values.shape[0]
        time_s = np.arange(rows) / fs_hz
        recorded, time_col = (time_s, "s"), f"(rows at {fs_hz:g} Hz)"
    else:
        time_s = _scaled(data[time_col].values, TIME_UNITS[time_unit])
        recorded = (data[time_col].values, time_unit)
    fs_hz, jitter, time_warnings = _check_time(
        path, time_col, time_s, jitter_tol, recorded=recorded
    )
    if time_s.shape[0] < min_samples:
        raise InsufficientExcitationError(
            f"{path}: {time_s.shape[0]} data rows, at least {min_samples} needed for this method"
        )
    grid = None
    if jitter > RESAMPLE_JITTER:
        grid = time_s[0] + np.arange(time_s.shape[0]) / fs_hz
    return tuple(
        _axis_log(
            path,
            spec,
            data,
            scale=scale,
            input_unit=input_unit,
            fs_hz=fs_hz,
            time_s=time_s,
            jitter=jitter,
            warnings=time_warnings,
            grid=grid,
        )
        for spec, scale in zip(axes, scales, strict=True)
    )


def _output_scales(
    axes: Sequence[AxisColumns], default: OutputScale, output_kind: str | None
) -> list[tuple[float, str, bool]]:
    """Each axis' (factor to SI, kind, linear), its own scale or ``default``; an invalid scale
    or one that contradicts ``output_kind`` is an error (naming the axis when they differ)."""
    own = any(spec.output is not None for spec in axes)
    scales = []
    for spec in axes:
        scale = spec.output or default
        where = f"axis {spec.name!r}: " if own else ""
        try:
            factor, kind, linear = scale.factor_kind_linear()
        except DataError as exc:
            raise DataError(f"{where}{exc}") from None
        if output_kind is not None and output_kind != kind:
            raise DataError(
                f"{where}output_kind={output_kind!r} contradicts output_unit={scale.unit!r} "
                f"({kind})"
            )
        scales.append((factor, kind, linear))
    return scales


def _axis_log(
    path: Path,
    spec: AxisColumns,
    data: dict[str, _Column],
    *,
    scale: tuple[float, str, bool],
    input_unit: str,
    fs_hz: float,
    time_s: np.ndarray,
    jitter: float,
    warnings: list[str],
    grid: np.ndarray | None = None,
) -> AxisLog:
    """One axis of the columns read: the output in SI (``scale`` from
    :meth:`OutputScale.factor_kind_linear`), checked to vary and for a logger's glitches, with
    the clipping warnings; resampled onto ``grid`` (s) when given (irregular sampling)."""
    factor, kind, linear = scale
    if spec.reference_col is not None and kind != "position":
        raise DataError(
            f"axis {spec.name!r}: the reference column {spec.reference_col!r} is a position "
            f"reference, but the output is a {kind} (--output-kind, --output-unit)"
        )
    for col, role in ((spec.input_col, "input"), (spec.output_col, "output")):
        _check_varies(path, col, data[col], role)
        check_magnitude(path, col, max(abs(data[col].low), abs(data[col].high)), role)
    place = functools.partial(_row, path)
    output = data[spec.output_col]
    check_glitches(
        path,
        spec.output_col,
        output.values,
        time_s,
        place,
        (output.low, output.high),
        axis=spec.name,
        position=kind == "position",
    )
    doubts = _input_doubts(spec.input_col, data[spec.input_col], input_unit)
    u, y = data[spec.input_col].values, data[spec.output_col].values
    if grid is not None:
        u, y = np.interp(grid, time_s, u), np.interp(grid, time_s, y)
    return AxisLog(
        name=spec.name,
        u=u,
        y=_scaled(y, factor),
        output_kind=kind,
        linear=linear,
        input_unit=input_unit,
        fs_hz=fs_hz,
        t0_s=float(time_s[0]),
        warnings=(*warnings, *_clip_warnings(spec.input_col, data[spec.input_col]), *doubts),
        jitter=jitter,
        reference=None
        if spec.reference_col is None
        else _scaled(data[spec.reference_col].values, factor),
        doubts=tuple(doubts),
    )


def check_shared_outputs(axes: Sequence[AxisColumns]) -> None:
    """DataError when two axes read one output column: a measured output belongs to one axis,
    and two axes "identified" from it are one axis counted twice (a copied column name). Axes
    may share an input column (one drive command, two encoders)."""
    first: dict[str, str] = {}
    for spec in axes:
        if spec.output_col in first:
            same = " and input" if _input_of(axes, first[spec.output_col]) == spec.input_col else ""
            raise DataError(
                f"axes {first[spec.output_col]!r} and {spec.name!r} both read output{same} "
                f"column {spec.output_col!r}: each axis needs its own output column"
            )
        first[spec.output_col] = spec.name


def _input_of(axes: Sequence[AxisColumns], name: str) -> str:
    return next(spec.input_col for spec in axes if spec.name == name)


def _check_options(axes, output_kind, input_unit, time_unit, jitter_tol) -> None:
    if not axes:
        raise DataError("no axis given: need at least one input/output column pair")
    names = [a.name for a in axes]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise DataError(f"axis name(s) {', '.join(duplicates)} given more than once")
    check_shared_outputs(axes)
    if output_kind is not None and output_kind not in OUTPUT_KINDS:
        raise DataError(f"output_kind={output_kind!r} must be one of {', '.join(OUTPUT_KINDS)}")
    if input_unit not in INPUT_UNITS:
        raise DataError(f"input_unit={input_unit!r} must be one of {', '.join(INPUT_UNITS)}")
    if time_unit not in TIME_UNITS:
        raise DataError(f"time_unit={time_unit!r} must be one of {', '.join(TIME_UNITS)}")
    if not 0 < jitter_tol < 0.5:
        raise DataError(f"jitter_tol={jitter_tol} must be in (0, 0.5)")


def _columns_needed(time_col: str | None, axes: Sequence[AxisColumns]) -> list[str]:
    columns = [] if time_col is None else [time_col]
    for spec in axes:
        for col in (spec.input_col, spec.output_col, spec.reference_col):
            if col is not None and col not in columns:
                columns.append(col)
    return columns


@dataclass(frozen=True)
class _Column:
    """One column as read (float64, all finite) with its extreme values.

    ``at_low`` and ``at_high`` count the samples equal to ``low`` and ``high`` (for inputs,
    whose clipping is checked; else None).
    """

    values: np.ndarray
    low: float
    high: float
    at_low: int | None = None
    at_high: int | None = None


def _statistics(values: np.ndarray, count: bool) -> tuple[float, float, int | None, int | None]:
    """min, max and (when asked and finite) how many samples equal each."""
    low, high = float(values.min()), float(values.max())
    if not (count and math.isfinite(low) and math.isfinite(high)):
        return low, high, None, None
    return low, high, _count_equal(values, low), _count_equal(values, high)


def _read_columns(
    path: Path, source: BinaryIO, columns: list[str], inputs: Collection[str] = ()
) -> dict[str, _Column]:
    """The requested columns as finite float64 arrays; errors name the column and file line.

    ``source`` is the opened log (:func:`~smcid._common.inputs.open_input`): every pass reads it
    from its start. The columns' statistics (extremes, and for ``inputs`` the counts at them)
    are computed in a thread per CPU: numpy's reductions release the GIL.
    """
    if table_kind(path) is not None:
        arrays = read_columns(path, columns)
    else:
        arrays = read_csv_columns(path, source, columns)
    return _validated(path, arrays, inputs)


def _validated(
    path: Path, arrays: dict[str, np.ndarray], inputs: Collection[str]
) -> dict[str, _Column]:
    """The columns with their statistics; DataError at the first non-finite value."""
    with ThreadPoolExecutor(max_workers=min(len(arrays), os.cpu_count() or 1)) as pool:
        statistics = list(pool.map(_statistics, arrays.values(), [col in inputs for col in arrays]))
    data = {}
    for (col, values), (low, high, at_low, at_high) in zip(arrays.items(), statistics, strict=True):
        # min and max are finite exactly when every value is (NaN propagates through both).
        if not (math.isfinite(low) and math.isfinite(high)):
            bad = np.flatnonzero(~np.isfinite(values))
            row = int(bad[0])
            raise DataError(
                f"{path} {_row(path, row)}, column {col!r}: value {values[row]} is not finite "
                f"(empty, NaN or inf cell, or a blank line; {bad.size} such row(s))"
            )
        data[col] = _Column(values, low, high, at_low, at_high)
    return data


def _row(path: Path, row: int) -> str:
    """Where data row ``row`` (from 0) is: its file line in a CSV (the header is line 1), else
    its row number from 1 (.mat, Parquet)."""
    return f"line {row + 2}" if table_kind(path) is None else f"row {row + 1}"


def _check_time(
    path: Path,
    time_col: str,
    time_s: np.ndarray,
    jitter_tol: float,
    *,
    recorded: tuple[np.ndarray, str],
) -> tuple[float, float, list[str]]:
    """The sampling rate (Hz), the largest step deviation (fraction of the step) and warnings.

    ``recorded`` is the time column as the file holds it and its unit: a message about single
    time stamps quotes them so, as the user finds them in the file.
    """
    if time_s.shape[0] < 2:
        raise InsufficientExcitationError(f"{path}: only {time_s.shape[0]} data row(s)")
    smallest, largest = _step_extremes(time_s)
    if smallest <= 0:
        dt = np.diff(time_s)
        row = int(np.flatnonzero(dt <= 0)[0]) + 1
        what = "duplicated" if dt[row - 1] == 0 else "decreasing"
        values, unit = recorded
        raise DataError(
            f"{path} {_row(path, row)}, column {time_col!r}: {what} time "
            f"{float(values[row])!r} {unit} after {float(values[row - 1])!r} {unit} "
            f"(time must increase strictly)"
        )
    # The median of a strided subsample is as robust and much cheaper on long logs.
    stride = max((time_s.size - 1) // MEDIAN_SAMPLES, 1)
    median = float(np.median(time_s[1::stride] - time_s[:-1:stride]))
    # The largest deviation from the median is at the smallest or the largest step: two
    # reductions instead of a full-length deviation array.
    jitter = max(largest - median, median - smallest) / median
    if jitter > jitter_tol:
        dt = np.diff(time_s)
        worst = int(np.argmax(dt) if largest - median >= median - smallest else np.argmin(dt))
        raise DataError(
            f"{path} {_row(path, worst + 1)}, column {time_col!r}: time step {dt[worst]:.6g} s "
            f"deviates "
            f"{100 * jitter:.1f} % from the median step {median:.6g} s (tolerance "
            f"{100 * jitter_tol:.1f} %; resample the log or raise the jitter tolerance)"
        )
    # Within tolerance, the mean step over the whole log is the most accurate rate;
    # 12 significant digits drop the float dust of summed time stamps.
    step = float(f"{(time_s[-1] - time_s[0]) / (time_s.shape[0] - 1):.12g}")
    low, high = FS_RANGE_HZ
    if not low <= 1.0 / step <= high:
        raise DataError(
            f"{path}, column {time_col!r}: time step {step:.6g} s, a sampling rate of "
            f"{1.0 / step:.6g} Hz outside [{low:g}, {high:g}] Hz: is the time column in the "
            f"unit --time-unit says (s, ms or us)?"
        )
    warnings = []
    if jitter > RESAMPLE_JITTER:
        warnings.append(
            f"sampling jitter up to {100 * jitter:.2f} % of the {step:.6g} s step: input and "
            f"output resampled onto a uniform grid by linear interpolation in the logged times "
            f"(if the rows were sampled uniformly and only their time stamps jitter, give --fs "
            f"to take them so)"
        )
    elif jitter > 1e-3:
        warnings.append(f"sampling jitter up to {100 * jitter:.2f} % of the {step:.6g} s step")
    return float(f"{1.0 / step:.12g}"), jitter, warnings


#: Samples per block of the blockwise passes (cache-sized temporaries, no page faults).
BLOCK = 1 << 16


def _step_extremes(time_s: np.ndarray) -> tuple[float, float]:
    """Smallest and largest time step, a block at a time (no full-length difference array)."""
    smallest, largest = math.inf, -math.inf
    steps = np.empty(min(BLOCK, time_s.size - 1))
    for start in range(0, time_s.size - 1, BLOCK):
        stop = min(start + BLOCK, time_s.size - 1)
        block = steps[: stop - start]
        np.subtract(time_s[start + 1 : stop + 1], time_s[start:stop], out=block)
        smallest, largest = min(smallest, float(block.min())), max(largest, float(block.max()))
    return smallest, largest


def _count_equal(values: np.ndarray, value: float) -> int:
    """How many samples equal ``value``, a block at a time."""
    return sum(
        int(np.count_nonzero(values[start : start + BLOCK] == value))
        for start in range(0, values.size, BLOCK)
    )


def _scaled(values: np.ndarray, factor: float) -> np.ndarray:
    """``values * factor`` without a copy when the factor is 1."""
    return values if factor == 1.0 else values * factor


def _check_varies(path: Path, col: str, column: _Column, role: str) -> None:
    if column.high == column.low:
        raise InsufficientExcitationError(
            f"{path}: {role} column {col!r} is constant ({column.low!r}): nothing to identify"
        )


#: An input whose samples between its extremes sit this often at the value of the sample
#: before (or that has none between them) is made of steps, not clipped.
STEP_SHARE = 0.9


def _stepwise(u: np.ndarray, low: float, high: float) -> bool:
    """The input is piecewise constant between its extremes too (torque steps, a staircase,
    a PRBS): samples at an extreme are then levels of the test, not a drive's limit. A clipped
    input varies between its flats."""
    inside = (u > low) & (u < high)
    count = int(np.count_nonzero(inside))
    if count == 0:
        return True
    repeated = inside[1:] & inside[:-1] & (u[1:] == u[:-1])
    return int(np.count_nonzero(repeated)) >= STEP_SHARE * count


#: Largest plausible |input| per input unit: a drive's command in V stays within a few tens of
#: volts (an analog +-10 V command; a motor voltage below a 1000 V bus), so one above is in
#: another unit (mV logged as V).
MAX_INPUT = {"V": 1000.0}


def _input_doubts(col: str, column: _Column, input_unit: str) -> list[str]:
    """Reasons the input's magnitude is implausible for its unit (see :data:`MAX_INPUT`)."""
    limit = MAX_INPUT.get(input_unit)
    peak = max(abs(column.low), abs(column.high))
    if limit is None or peak <= limit:
        return []
    return [
        f"input column {col!r} reaches {peak:.6g} {input_unit}, beyond the {limit:g} "
        f"{input_unit} of any drive's command: is it logged in m{input_unit}? Scale it (or "
        f"give the drive gain per m{input_unit}); J, B, Fc and offset scale with it"
    ]


def _clip_warnings(col: str, column: _Column) -> list[str]:
    """Warn when a noticeable share of samples sits at the input's extreme value in runs,
    unless the input is made of steps (:func:`_stepwise`)."""
    u = column.values
    warnings = []
    stepwise = None
    for label, extreme, count in (
        ("maximum", column.high, column.at_high),
        ("minimum", column.low, column.at_low),
    ):
        # Only samples at the extreme can be in runs: most logs stop at this count.
        if count is None:
            count = _count_equal(u, extreme)
        if count < CLIP_FRACTION * u.size:
            continue
        at = u == extreme
        # Count samples that belong to runs of >= CLIP_RUN equal extreme samples.
        run_start = at[: at.size - CLIP_RUN + 1].copy()
        for shift in range(1, CLIP_RUN):
            run_start &= at[shift : at.size - CLIP_RUN + 1 + shift]
        share = float(np.count_nonzero(run_start)) / u.size
        if share >= CLIP_FRACTION and stepwise is None:
            stepwise = _stepwise(u, column.low, column.high)
        if share >= CLIP_FRACTION and not stepwise:
            warnings.append(
                f"input column {col!r} looks clipped: {100 * share:.1f} % of samples sit at its "
                f"{label} {extreme:.6g}; the model is fitted as if the drive followed it"
            )
    return warnings


#: An axis name: it names files (``bode_<name>.png``) and C comments, so a plain word.
AXIS_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,63}")


def _check_names(names: Sequence[str]) -> None:
    for name in names:
        if not AXIS_NAME.fullmatch(name):
            raise DataError(
                f"axis name {name!r} must be 1-64 letters, digits, '_', '.', '+' or '-', not "
                f"starting with '.', '+' or '-' (it becomes part of file names)"
            )


def assumed_units(
    *, input_unit: str | None, output_units: Sequence[str], output_kind: str | None
) -> list[str]:
    """What a log is taken to be in when its units are not given: one note per unit assumed.

    Parameters
    ----------
    input_unit : str or None
        The input unit given, or None (then :data:`DEFAULT_INPUT_UNIT` is assumed).
    output_units : sequence of str
        The output units given (none: rad, or rad/s for a velocity output).
    output_kind : str or None
        ``"position"``, ``"velocity"`` or None (position).

    Returns
    -------
    list of str
        One warning text per unit assumed (empty when every unit was given).
    """
    notes = []
    if input_unit is None:
        notes.append(
            f"no --input-unit: the input is taken to be in {DEFAULT_INPUT_UNIT}, and the "
            f"parameters and gains are per {DEFAULT_INPUT_UNIT}; give --input-unit A, N*m or "
            f"N if the logged input is a current, a torque or a force"
        )
    if not output_units:
        unit = "rad/s" if output_kind == "velocity" else "rad"
        linear = "m/s" if output_kind == "velocity" else "m or mm"
        notes.append(
            f"no --output-unit: the output is taken to be in {unit}, a rotary axis; give "
            f"--output-unit {linear} for a linear axis (or deg, counts, ...)"
        )
    return notes


def axis_columns(
    input_cols: Sequence[str], output_cols: Sequence[str], names: Sequence[str]
) -> tuple[AxisColumns, ...]:
    """Pair input and output columns by order and name them.

    With column pairs given, ``names`` names them in order (default ``axis1``, ``axis2``, ...).
    With no columns, each name ``NAME`` selects the columns ``NAME_u`` and ``NAME_y``.

    Parameters
    ----------
    input_cols, output_cols : sequence of str
        Input and output column names (or ``.mat`` references), paired by position.
    names : sequence of str
        Axis names, one per pair (or, without columns, the axes to read).

    Returns
    -------
    tuple of AxisColumns
        One per axis: its name and its input and output columns.

    Raises
    ------
    DataError
        Unequal numbers of input columns, output columns and names, or a name that is not
        :data:`AXIS_NAME` (a path such as ``../x``).
    """
    if not input_cols and not output_cols:
        if not names:
            raise DataError(
                "give --input-col/--output-col pairs or --axis NAME (columns NAME_u, NAME_y)"
            )
        _check_names(names)
        return tuple(AxisColumns(n, f"{n}_u", f"{n}_y") for n in names)
    if len(input_cols) != len(output_cols):
        raise DataError(
            f"{len(input_cols)} input column(s) but {len(output_cols)} output column(s); "
            f"they pair by order"
        )
    if names and len(names) != len(input_cols):
        raise DataError(f"{len(names)} axis name(s) for {len(input_cols)} column pair(s)")
    names = names or [f"axis{i + 1}" for i in range(len(input_cols))]
    _check_names(names)
    return tuple(
        AxisColumns(n, u, y) for n, u, y in zip(names, input_cols, output_cols, strict=True)
    )
