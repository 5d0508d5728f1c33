"""Inverse-model least squares (Gautier's IDIM-LS) for arbitrary and closed-loop logs.

Model: ``J q'' + B q' + Fc sign(q') + offset = k u``. Steps (DESIGN §5):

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
the central difference and of the parallel FIR. They are applied by overlap-save FFT (the output
extended oddly beyond its ends, as filtfilt does), and a decimated column never computes the
samples it drops (its spectrum is folded onto an FFT nd times shorter): one forward FFT per
signal and a short inverse FFT per column, in numpy alone. This gives the
filtfilt-then-polyphase-FIR result to ~1e-12 at a fraction of the cost, without importing
``scipy.signal`` (about 1 s of a command's start-up). The sign(q') column is filtered from its
changes of value instead (few in a real log). The least squares run on the normal equations with
one refinement step (QR when the regressor is ill-conditioned); no step calls BLAS or holds the
GIL for long, so the axes of a log are identified in parallel threads (see
:func:`identify.estimate.identify_logs`).

The residual is not white after filtering, and in closed loop the measurement noise feeds back
into u, so the least squares is biased by the loop: both are reported as warnings.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sigcomp.errors import DataError, InsufficientExcitationError

from .logs import AxisLog

BUTTER_ORDER = 4
#: Half-length of the parallel (decimation) FIR filter, in periods of its cut-off.
FIR_LENGTH_PERIODS = 3.0
#: Default zero-velocity threshold as a share of the RMS velocity.
ZERO_VELOCITY_SHARE = 0.05
MIN_ROWS_PER_PARAMETER = 10
#: Shortest FFT chunk of the overlap-save filters, samples (a power of two).
MIN_CHUNK = 8192
#: Chunks transformed together: a block of a few MB.
CHUNKS_PER_BLOCK = 32
#: Relative level at which the zero-phase Butterworth impulse response counts as ended (above
#: the ~1e-16 rounding floor of the FFT that computes it).
TAIL_LEVEL = 1e-13


@dataclass(frozen=True)
class IdimResult:
    """IDIM-LS estimates of one axis (parameters in the units of k·u).

    Attributes
    ----------
    J, B, Fc, offset : float
        Inertia, viscous damping, Coulomb level and constant offset (Fc = offset = 0 without
        friction).
    J_stderr, B_stderr, Fc_stderr, offset_stderr : float or None
        One-sigma standard errors from the residual variance (None when not fitted).
    delay_s : float
        Input delay that fitted best, s (a whole number of samples).
    cutoff_hz : float
        Butterworth cut-off used on the position, Hz.
    decimation : int
        Decimation factor of the parallel filter.
    zero_velocity : float
        Velocity threshold below which rows were excluded (rad/s or m/s; 0 without friction).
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
    """

    J: float
    B: float
    Fc: float
    offset: float
    J_stderr: float | None
    B_stderr: float | None
    Fc_stderr: float | None
    offset_stderr: float | None
    delay_s: float
    cutoff_hz: float
    decimation: int
    zero_velocity: float
    n_rows: int
    excluded_rows: int
    condition_number: float
    relative_error_norm: float
    fit_percent: float
    asymmetric: dict[str, float] | None
    warnings: tuple[str, ...]

    def diagnostics(self) -> dict[str, Any]:
        """JSON-safe figures for model.json ``diagnostics``."""
        out: dict[str, Any] = {
            "fit_kind": "force_prediction",
            "cutoff_hz": self.cutoff_hz,
            "decimation": self.decimation,
            "zero_velocity": self.zero_velocity,
            "n_rows": self.n_rows,
            "excluded_rows": self.excluded_rows,
            "condition_number": self.condition_number,
            "relative_error_norm": self.relative_error_norm,
        }
        if self.asymmetric is not None:
            out["asymmetric_friction"] = dict(self.asymmetric)
        return out

    def to_dict(self) -> dict[str, Any]:
        """All estimates and diagnostics, JSON-safe."""
        out = {
            "J": self.J,
            "B": self.B,
            "delay_s": self.delay_s,
            "Fc": self.Fc,
            "offset": self.offset,
            "J_stderr": self.J_stderr,
            "B_stderr": self.B_stderr,
            "Fc_stderr": self.Fc_stderr,
            "offset_stderr": self.offset_stderr,
            "fit_percent": self.fit_percent,
            "warnings": list(self.warnings),
        }
        out.update(self.diagnostics())
        return out


def identify_idim(
    log: AxisLog,
    *,
    k: float = 1.0,
    friction: bool = True,
    cutoff_hz: float | None = None,
    decimation: int | None = None,
    zero_velocity: float | None = None,
    asymmetric: bool = False,
    max_delay_samples: int = 0,
    closed_loop_warning: bool = True,
) -> IdimResult:
    """Estimate J, B, Fc and offset from any log by inverse-model least squares.

    Parameters
    ----------
    log : AxisLog
        Validated log; position (rad or m) or velocity (rad/s or m/s) output.
    k : float
        Drive gain from u to force (N·m/V, ...); 1 for parameters per unit input.
    friction : bool
        Fit Fc and offset (else both are 0).
    cutoff_hz : float, optional
        Butterworth cut-off on the output, Hz; at least 5x the closed-loop bandwidth.
        Default fs/10.
    decimation : int, optional
        Decimation factor; default ``floor(0.8 fs / cutoff_hz)`` so that the parallel filter
        (at 0.4 fs / decimation) sits at about half the cut-off.
    zero_velocity : float, optional
        Rows with |q'| below this (rad/s or m/s) within the filter support are excluded when
        friction is fitted. Default 5 % of the RMS velocity.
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

    Raises
    ------
    DataError
        Invalid options.
    InsufficientExcitationError
        Too few usable rows or a rank-deficient regressor.
    """
    fs = log.fs_hz
    cutoff = fs / 10.0 if cutoff_hz is None else float(cutoff_hz)
    if not 0 < cutoff < 0.5 * fs:
        raise DataError(f"cutoff_hz={cutoff} must be in (0, fs/2 = {0.5 * fs:g}) Hz")
    nd = max(1, math.floor(0.8 * fs / cutoff)) if decimation is None else int(decimation)
    if nd < 1:
        raise DataError(f"decimation={decimation} must be >= 1")
    if not 0 <= max_delay_samples <= 100:
        raise DataError(f"max_delay_samples={max_delay_samples} must be in [0, 100]")
    if not math.isfinite(k) or k == 0:
        raise DataError(f"gain k={k} must be finite and nonzero")
    ts = 1.0 / fs
    parallel_hz = min(0.4 * fs / nd, 0.5 * cutoff)
    taps = _lowpass_taps(2 * math.ceil(FIR_LENGTH_PERIODS * fs / parallel_hz) + 1, parallel_hz / fs)
    half = (taps.size - 1) // 2 + 1
    # Central differences followed by the parallel filter are one FIR each (linear operations
    # commute), evaluated only on the decimation grid: the full-rate derivatives are never built.
    first = np.array([1.0, 0.0, -1.0]) / (2.0 * ts)
    second = np.array([1.0, -2.0, 1.0]) / ts**2
    if log.output_kind == "position":
        derivative_taps = (np.convolve(taps, second), np.convolve(taps, first))
    else:
        derivative_taps = (np.convolve(taps, first), taps)
    force_taps = k * np.convolve(taps, [0.5, 0.5])
    _check_range(log, derivative_taps[0], force_taps)
    bank = _FilterBank.for_filters(
        nd, overlap=half + 1 + max_delay_samples + _butterworth_tail(cutoff / fs)
    )
    # The zero-phase Butterworth on the output is |H|^2 on the FFT grid, applied together with
    # each output column's FIR; the output is extended oddly beyond its ends, as filtfilt does.
    smoothing = _butterworth_power(bank.n_fft, cutoff / fs)
    output_filters = [(smoothing * bank.fir_response(d_taps), nd) for d_taps in derivative_taps]
    if friction:
        gradient = bank.fir_response(first, 1) if log.output_kind == "position" else 1.0
        output_filters.append((smoothing * gradient, 1))
    # All output columns (and the full-rate velocity) in one pass over the output.
    output_columns = bank.filter(log.y, output_filters, odd_extension=True)
    # Edges: the Butterworth transient (a few time constants) plus the FIR half-length; at the
    # start also the longest input delay tried, so that no delayed force reaches before the log.
    edge = half + math.ceil(4.0 * fs / cutoff)
    kept = slice(edge + max_delay_samples, log.n_samples - edge)
    # Rows are the samples 0, nd, 2 nd, ... (the decimation grid) inside ``kept``.
    keep = np.zeros(-(-log.n_samples // nd), dtype=bool)
    keep[-(-kept.start // nd) : -(-kept.stop // nd)] = True

    # u[n] is held over [n Ts, (n+1) Ts): at the sample instant, where the central differences
    # are centred, the held input is best represented by the mean of u[n-1] and u[n]. Regressing
    # on u[n] itself would act as a half-sample delay (J biased by +B Ts/2). The mean is folded
    # into the parallel filter of the force (force_taps), so no centred copy is made.
    sign_column = None
    names = ["J", "B"]
    threshold = 0.0
    excluded = 0
    one_sign = False
    velocity = None
    if friction:
        velocity = output_columns.pop()
        rms = _rms(velocity[kept])
        threshold = ZERO_VELOCITY_SHARE * rms if zero_velocity is None else float(zero_velocity)
        if threshold < 0 or not math.isfinite(threshold):
            raise DataError(f"zero_velocity={zero_velocity} must be a finite number >= 0")
        # Widen by the main lobe of the parallel filter (two cut-off periods), not its full
        # length: its tails carry little weight, and a log with many reversals would lose
        # nearly every row.
        slow = _near_zero_rows(velocity, threshold, math.ceil(2.0 * fs / parallel_hz), nd)
        excluded = int(np.count_nonzero(keep & slow))
        keep &= ~slow
        # The sign of the velocity at the rows used (between them it cannot change sign
        # without passing through the excluded band around zero).
        direction = np.sign(velocity[::nd][keep])
        one_sign = direction.size > 0 and bool(np.all(direction == direction[0]))
        if one_sign:
            # sign(q') is constant, so Coulomb friction and offset are one constant force.
            names.append("constant")
        else:
            # In place unless the asymmetric fit still needs the velocity itself.
            sign_column = np.sign(velocity, out=None if asymmetric else velocity)
            names += ["Fc", "offset"]

    grid = row_index = np.flatnonzero(keep)
    rows = grid * nd
    n_par = len(names)
    if rows.size < MIN_ROWS_PER_PARAMETER * n_par:
        raise InsufficientExcitationError(
            f"axis {log.name!r}: only {rows.size} usable rows after filtering, edges and "
            f"zero-velocity exclusion (need {MIN_ROWS_PER_PARAMETER * n_par}); use a longer log "
            f"or a lower zero_velocity"
        )
    # The offset column is constant: the unit-gain filter leaves it unchanged away from the
    # dropped edges.
    # Without friction the kept rows are one run: a slice selects them without a copy.
    if grid.size and grid[-1] - grid[0] + 1 == grid.size:
        grid = slice(int(grid[0]), int(grid[-1]) + 1)
    regressor = [column[grid] for column in output_columns]
    del output_columns
    parallel = bank.fir_response(taps)
    if sign_column is not None:
        regressor.append(_piecewise_constant_fir(sign_column, taps, row_index, nd))
    if friction:
        regressor.append(np.ones(rows.size))
    # Drives may apply u a few samples late; the delay that best explains the force is taken.
    delays = range(max_delay_samples + 1)
    force_filters = [(bank.fir_response(force_taps, half - 1 - d), nd) for d in delays]
    targets = [column[grid] for column in bank.filter(log.u, force_filters)]
    fits = [
        (d, target, _least_squares(regressor, target, names, log.name))
        for d, target in zip(delays, targets, strict=True)
    ]
    delay, target, fit = min(fits, key=lambda item: item[2]["relative_error_norm"])

    warnings = []
    if closed_loop_warning:
        warnings.append(
            "IDIM assumes the output noise is uncorrelated with u; in a closed-loop log it is "
            "not, so the estimates carry a loop-dependent bias (small when the noise is small)"
        )
    if fit["condition_number"] > 1e4:
        warnings.append(
            f"regressor condition number {fit['condition_number']:.3g} > 1e4: "
            f"the log excites the parameters poorly"
        )
    value = dict(zip(names, map(float, fit["theta"]), strict=True))
    error: dict[str, float | None] = dict(zip(names, map(float, fit["stderr"]), strict=True))
    if one_sign:
        warnings.append(
            "velocity keeps one sign: Coulomb friction and offset act as one constant force, "
            "reported as Fc (offset assumed 0)"
        )
        value["Fc"], error["Fc"] = direction[0] * value["constant"], error["constant"]
        value["offset"], error["offset"] = 0.0, None
    asym = None
    if asymmetric and velocity is not None and not one_sign:
        asym = _asymmetric_fit(regressor[0], target, grid, velocity, bank, parallel, log.name)
    return IdimResult(
        J=value["J"],
        B=value["B"],
        Fc=value.get("Fc", 0.0),
        offset=value.get("offset", 0.0),
        J_stderr=error["J"],
        B_stderr=error["B"],
        Fc_stderr=error.get("Fc"),
        offset_stderr=error.get("offset"),
        delay_s=delay / fs,
        cutoff_hz=cutoff,
        decimation=nd,
        zero_velocity=threshold,
        n_rows=int(rows.size),
        excluded_rows=excluded,
        condition_number=fit["condition_number"],
        relative_error_norm=fit["relative_error_norm"],
        fit_percent=fit["fit_percent"],
        asymmetric=asym,
        warnings=tuple(warnings),
    )


def _lowpass_taps(n_taps: int, cutoff: float) -> np.ndarray:
    """Hamming-windowed sinc low-pass, unit DC gain (``scipy.signal.firwin``'s default design).

    ``cutoff`` is in cycles per sample (cut-off in Hz over the sampling rate in Hz).
    """
    lag = np.arange(n_taps) - (n_taps - 1) / 2.0
    taps = 2.0 * cutoff * np.sinc(2.0 * cutoff * lag) * np.hamming(n_taps)
    return taps / taps.sum()


def _butterworth_power(n_fft: int, cutoff: float) -> np.ndarray:
    """``|H|^2`` of the digital Butterworth low-pass (bilinear, pre-warped) on the rfft grid.

    This is the response of the filter run forward and backward (filtfilt), the zero-phase
    filter of DESIGN §5. ``cutoff`` is in cycles per sample.
    """
    omega = 2.0 * np.pi * np.arange(n_fft // 2 + 1) / n_fft
    ratio = np.tan(0.5 * omega) / math.tan(math.pi * cutoff)
    # At Nyquist tan() is ~1e16: the clip keeps the power finite, the response is 0 there.
    return 1.0 / (1.0 + np.minimum(ratio, 1e30) ** (2 * BUTTER_ORDER))


def _butterworth_tail(cutoff: float) -> int:
    """Samples after which the zero-phase Butterworth impulse response stays below TAIL_LEVEL."""
    # The slowest pole decays like exp(-2 pi cutoff sin(pi / 2N)) per sample: a grid 64 times
    # the cut-off period holds the response down to ~1e-30, so the circular wrap is negligible.
    n_grid = 1 << max(10, math.ceil(math.log2(64.0 / cutoff)))
    response = np.fft.irfft(_butterworth_power(n_grid, cutoff), n_grid)
    above = np.flatnonzero(np.abs(response[: n_grid // 2]) > TAIL_LEVEL * response[0])
    return int(above[-1]) + 1


@dataclass(frozen=True)
class _FilterBank:
    """Linear filters applied by overlap-save FFT over chunks of ``n_fft`` samples.

    A filter is its response on the chunk's rfft grid; its impulse response must lie within
    ``overlap`` samples either side of lag 0. Chunks step by ``step`` samples (a multiple of
    the decimation ``nd``), so the kept outputs 0, nd, 2 nd, ... fall on every chunk's grid.
    The chunk length ``n_fft`` is a multiple of nd, so a decimated filter never computes the
    samples it drops: keeping every nd-th sample of a chunk is the same as summing its spectrum
    over nd aliases (bins k, k + n_fft/nd, ...), and that folded spectrum is inverted by an FFT
    nd times shorter. The cost is one forward FFT per signal, and per filter one product with
    the folded spectrum and a short inverse FFT (a full one at stride 1), whatever the filter
    lengths: cheaper than a full-rate IIR pass plus polyphase FIRs.
    """

    n_fft: int
    overlap: int
    nd: int

    @classmethod
    def for_filters(cls, nd: int, *, overlap: int) -> _FilterBank:
        """A bank whose chunks are mostly (>= 3/4) kept output, nd times a power of two long."""
        overlap = -(-overlap // nd) * nd
        n_fft = nd << max(0, math.ceil(math.log2(max(MIN_CHUNK, 8 * overlap + nd) / nd)))
        return cls(n_fft=n_fft, overlap=overlap, nd=nd)

    @property
    def step(self) -> int:
        """Output samples kept per chunk (a multiple of nd)."""
        return (self.n_fft - 2 * self.overlap) // self.nd * self.nd

    def fir_response(self, kernel: np.ndarray, centre: int | None = None) -> np.ndarray:
        """Response of ``out[i] = sum_m kernel[m] x[i + centre - m]`` (centre: middle tap)."""
        centre = (kernel.size - 1) // 2 if centre is None else centre
        placed = np.zeros(self.n_fft)
        placed[(np.arange(kernel.size) - centre) % self.n_fft] = kernel
        return np.fft.rfft(placed)

    def filter(
        self,
        x: np.ndarray,
        filters: Sequence[tuple[np.ndarray | float, int]],
        *,
        odd_extension: bool = False,
    ) -> list[np.ndarray]:
        """x through each (response, stride) filter, kept at samples 0, stride, 2 stride, ...

        ``stride`` is 1 or ``nd``. Beyond its ends x is zero or its odd reflection (as
        filtfilt pads). The chunks are processed a block at a time, so the temporaries stay a
        few MB (cache-sized, no page faults) whatever the length of the log.
        """
        n = x.size
        n_chunks = -(-n // self.step)
        origin = 0
        if n <= 2 * self.n_fft:
            # A short log is extended whole (np.pad reflects repeatedly where it must).
            after = (n_chunks - 1) * self.step + self.n_fft - self.overlap - n
            mode = "reflect" if odd_extension else "constant"
            extra = {"reflect_type": "odd"} if odd_extension else {}
            x = np.pad(x, (self.overlap, after), mode=mode, **extra)
            origin = -self.overlap
        outputs = [np.empty(n_chunks * self.step // stride) for _, stride in filters]
        folded_responses = [
            None
            if stride == 1
            else self._aliases(np.broadcast_to(response, (self.n_fft // 2 + 1,)) / self.nd)
            for response, stride in filters
        ]
        for first in range(0, n_chunks, CHUNKS_PER_BLOCK):
            count = min(CHUNKS_PER_BLOCK, n_chunks - first)
            start = first * self.step - self.overlap - origin
            stop = start + (count - 1) * self.step + self.n_fft
            segment = _extended(x, start, stop, odd_extension)
            chunks = np.lib.stride_tricks.as_strided(
                segment,
                shape=(count, self.n_fft),
                strides=(self.step * segment.strides[0], segment.strides[0]),
                writeable=False,
            )
            spectra = np.fft.rfft(chunks, axis=-1)
            aliases = None
            for out, (response, stride), folded in zip(
                outputs, filters, folded_responses, strict=True
            ):
                if folded is None:
                    filtered = np.fft.irfft(spectra * response, self.n_fft, axis=-1)
                    kept = filtered[:, self.overlap : self.overlap + self.step]
                else:
                    if aliases is None:
                        aliases = self._aliases(spectra)
                    summed = np.einsum("cmk,mk->ck", aliases[0], folded[0])
                    summed += np.conj(np.einsum("cmk,mk->ck", aliases[1], folded[1]))
                    short = np.fft.irfft(summed, self.n_fft // stride, axis=-1)
                    kept = short[:, self.overlap // stride : (self.overlap + self.step) // stride]
                per_chunk = self.step // stride
                out[first * per_chunk : (first + count) * per_chunk].reshape(count, -1)[...] = kept
        strides = [stride for _, stride in filters]
        return [out[: -(-n // stride)] for out, stride in zip(outputs, strides, strict=True)]

    def _aliases(self, spectra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Views of the rfft bins that fold onto the decimated bins 0..M/2 (M = n_fft/nd).

        Decimated bin k collects the full-spectrum bins ``k + m M``, m = 0..nd-1. For
        ``m <= (nd-1)/2`` these are rfft bins (the *direct* view, shape (..., ceil(nd/2), M/2+1));
        the others lie above n_fft/2, where the full spectrum of a real signal is the conjugate
        of rfft bin ``m' M - k`` with m' = nd - m (the *mirrored* view, (..., floor(nd/2),
        M/2+1), to be conjugated after the sum: conj(a) conj(b) = conj(a b)). No copy is made.
        """
        short = self.n_fft // self.nd
        width = short // 2 + 1
        direct = np.lib.stride_tricks.as_strided(
            spectra,
            shape=(*spectra.shape[:-1], (self.nd + 1) // 2, width),
            strides=(*spectra.strides[:-1], short * spectra.strides[-1], spectra.strides[-1]),
            writeable=False,
        )
        # Reversed, the mirrored bins m' M - k run forward from n_fft/2 - m' M.
        reverse = spectra[..., ::-1][..., self.n_fft // 2 - (self.nd // 2) * short :]
        mirrored = np.lib.stride_tricks.as_strided(
            reverse,
            shape=(*spectra.shape[:-1], self.nd // 2, width),
            strides=(*reverse.strides[:-1], short * reverse.strides[-1], reverse.strides[-1]),
            writeable=False,
        )
        return direct, mirrored


def _extended(x: np.ndarray, start: int, stop: int, odd: bool) -> np.ndarray:
    """Samples start..stop-1 of x extended beyond its ends: a view of x wherever it can be.

    The extension is zero, or (``odd``) the odd reflection ``2 x[0] - x[-i]`` before the start
    and ``2 x[n-1] - x[2 (n-1) - i]`` after the end, as filtfilt pads; it must reach less than
    the length of x beyond either end.
    """
    n = x.size
    if 0 <= start and stop <= n:
        return x[start:stop]
    segment = np.zeros(stop - start)
    low, high = min(max(start, 0), n), max(min(stop, n), 0)
    if high > low:
        segment[low - start : high - start] = x[low:high]
    if odd and start < 0:
        # Indices start..min(stop, 0)-1 mirror to -start down to 1 - min(stop, 0) around x[0].
        end = min(stop, 0)
        segment[: end - start] = 2.0 * x[0] - x[-start:-end:-1]
    if odd and stop > n:
        # Indices max(start, n)..stop-1 mirror to 2(n-1) - max(start, n) downwards around x[n-1].
        begin = max(start, n)
        last = 2 * (n - 1) - stop
        segment[begin - start :] = (
            2.0 * x[-1] - x[2 * (n - 1) - begin : last if last >= 0 else None : -1]
        )
    return segment


def _near_zero_rows(velocity: np.ndarray, threshold: float, half_width: int, nd: int) -> np.ndarray:
    """For each row j (sample j nd): is ``|velocity| <= threshold`` within ``half_width``
    samples of it?

    With ``half_width = whole nd + part``, row j's window ``[j nd - w, j nd + w]`` is made of
    the whole blocks j-whole .. j+whole-1 (block b = samples b nd .. b nd + nd-1), the last
    ``part`` samples of block j-whole-1 and the first part+1 samples of block j+whole. So
    three per-block flags (a near-zero sample in the block, in its head, in its tail) and one
    running count over blocks answer every row, without a full-rate dilated mask.
    """
    n_rows = -(-velocity.size // nd)
    near = np.zeros(n_rows * nd, dtype=bool)
    np.less_equal(velocity, threshold, out=near[: velocity.size])
    near[: velocity.size] &= np.greater_equal(velocity, -threshold)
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


def _piecewise_constant_fir(
    values: np.ndarray, taps: np.ndarray, rows: np.ndarray, nd: int
) -> np.ndarray:
    """``sum_m taps[m] values[r + c - m]`` (c: the middle tap) at full-rate samples r = rows nd.

    For a signal that changes value seldom (the sign of the velocity): the support
    ``s .. s + L-1`` of a row starts at ``values[s]`` and each change at k (by
    ``d = values[k] - values[k-1]``) adds ``d`` to the rest, so the row is
    ``values[s] sum(taps) + sum_k d tail[k - s]``, where ``tail[i]`` sums the taps met from
    position i of the support on. The work goes with the number of changes times L/nd instead
    of a forward FFT of the signal; the result is the FFT filter bank's to rounding. The
    supports must lie inside the signal.
    """
    length = taps.size
    centre = (length - 1) // 2
    # The support is read forward against the reversed taps; tail[i] sums taps[::-1][i:].
    tail = np.cumsum(taps)[::-1]
    starts = rows * nd + centre - (length - 1)
    if rows.size and (starts[0] < 0 or starts[-1] + length > values.size):
        raise ValueError("a filter support reaches beyond the signal")
    out = values[starts] * float(np.sum(taps))
    changes = np.flatnonzero(values[1:] != values[:-1]) + 1
    if changes.size == 0 or rows.size == 0:
        return out
    # Change k lies inside (start, start + L-1] of the rows j with j nd in [k - c, k + L-2 - c].
    first = np.maximum(-((centre - changes) // nd), 0)
    last = np.minimum((changes + length - 2 - centre) // nd, rows[-1])
    counts = np.maximum(last - first + 1, 0)
    offsets = np.cumsum(counts) - counts
    row_of_pair = np.repeat(first - offsets, counts) + np.arange(int(counts.sum()))
    change_of_pair = np.repeat(changes, counts)
    step = np.repeat(values[changes] - values[changes - 1], counts)
    # Only the pairs of requested rows are summed (rows near a reversal are mostly excluded).
    wanted = np.zeros(rows[-1] + 1, dtype=bool)
    wanted[rows] = True
    used = wanted[row_of_pair]
    row_of_pair, change_of_pair, step = row_of_pair[used], change_of_pair[used], step[used]
    position = change_of_pair - (row_of_pair * nd + centre - (length - 1))
    added = np.bincount(row_of_pair, weights=step * tail[position], minlength=rows[-1] + 1)
    return out + added[rows]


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
        peak = max(abs(float(np.max(values))), abs(float(np.min(values))))
        if peak * gain > limit:
            what = "its derivatives" if role == "output" else "the force k*u"
            raise DataError(
                f"axis {log.name!r}: {role} values up to {peak:.3g} make {what} overflow "
                f"(filter gain {gain:.3g}); rescale the {role} column (its unit)"
            )


def _rms(values: np.ndarray) -> float:
    """Root mean square (overflow-safe, no temporary array)."""
    return _norm(values) / math.sqrt(values.size) if values.size else 0.0


#: Above this condition number of the normalised regressor, the least squares use a QR
#: factorisation instead of the normal equations (whose accuracy goes with its square).
NORMAL_EQUATIONS_MAX_CONDITION = 1e6


def _least_squares(
    columns: Sequence[np.ndarray], target: np.ndarray, names: list[str], axis: str
) -> dict[str, Any]:
    """Least squares of ``target`` on the regressor ``columns`` (1-D, equal length).

    The columns are scaled to unit norm (the target to a peak of 1) and stacked as the rows of
    one matrix. A well-conditioned regressor (the usual case) is solved by the normal equations
    with one step of iterative refinement (the corrected semi-normal equations), which is as
    accurate as QR at this condition and runs in matrix products that release the GIL, so axes
    solve in parallel threads. Above NORMAL_EQUATIONS_MAX_CONDITION a Householder QR is used.
    The singular values of the normalised regressor give its condition number and the
    covariance ``V S^-2 V^T sigma^2``.
    """
    n_par = len(names)
    rows = np.empty((n_par + 1, target.size))
    scale = np.empty(n_par)
    for j, column in enumerate(columns):
        norm = _norm(column)
        if norm == 0:
            raise InsufficientExcitationError(
                f"axis {axis!r}: regressor column(s) {[names[j]]} are zero"
            )
        scale[j] = norm
        np.divide(column, norm, out=rows[j])
    target_scale = _peak(target)
    if target_scale == 0:
        raise InsufficientExcitationError(f"axis {axis!r}: the filtered force k*u is zero")
    np.divide(target, target_scale, out=rows[n_par])
    regressor, target = rows[:n_par], rows[n_par]
    # Dot products by einsum, not BLAS: OpenBLAS would run these long products on its own
    # threads, which then spin and take the core that the next axis' thread needs.
    gram = np.empty((n_par + 1, n_par + 1))
    for i in range(n_par + 1):
        for j in range(i, n_par + 1):
            gram[i, j] = gram[j, i] = _dot(rows[i], rows[j])
    eigenvalues, vectors = np.linalg.eigh(gram[:n_par, :n_par])
    cond = _condition(eigenvalues)
    if cond <= NORMAL_EQUATIONS_MAX_CONDITION:
        sv = np.sqrt(eigenvalues)
        theta_n = vectors @ ((vectors.T @ gram[:n_par, n_par]) / eigenvalues)
        correction, _ = _residual_products(target, regressor, theta_n)
        theta_n += vectors @ ((vectors.T @ correction) / eigenvalues)
        _, residual_norm = _residual_products(target, regressor, theta_n)
        vt = vectors.T
    else:
        r_aug = np.linalg.qr(rows.T, mode="r")
        u_r, sv, vt = np.linalg.svd(r_aug[:n_par, :n_par])
        cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
        theta_n = vt.T @ ((u_r.T @ r_aug[:n_par, n_par]) / sv)
        residual_norm = abs(float(r_aug[n_par, n_par]))
    if not math.isfinite(cond) or cond > 1e10:
        raise InsufficientExcitationError(
            f"axis {axis!r}: regressor is rank deficient (condition number {cond:.3g}); "
            f"the log does not excite {', '.join(names)} independently"
        )
    dof = max(target.size - n_par, 1)
    sigma2 = residual_norm**2 / dof
    cov_n = (vt.T / sv**2) @ vt * sigma2
    theta = theta_n / scale * target_scale
    stderr = np.sqrt(np.diag(cov_n)) / scale * target_scale
    if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(stderr))):
        raise DataError(
            f"axis {axis!r}: estimates {dict(zip(names, theta.tolist(), strict=True))} leave the "
            f"float range; rescale the input or output column (its unit)"
        )
    centred_norm = _norm(target - target.mean())
    return {
        "theta": theta,
        "stderr": stderr,
        "condition_number": cond,
        "relative_error_norm": residual_norm / math.sqrt(float(gram[n_par, n_par])),
        "fit_percent": float(100.0 * (1.0 - residual_norm / centred_norm)),
    }


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.einsum("i,i->", a, b))


#: Rows per block of the least squares' residual passes (the block's temporaries stay in cache).
RESIDUAL_BLOCK = 1 << 15


def _residual_products(
    target: np.ndarray, regressor: np.ndarray, theta: np.ndarray
) -> tuple[np.ndarray, float]:
    """``X^T r`` and ``|r|`` for ``r = target - theta @ X``, a block of rows at a time.

    No full-length residual is built, and no BLAS is called (see _least_squares).
    """
    products = np.zeros(len(regressor))
    squares = 0.0
    residual = np.empty(min(RESIDUAL_BLOCK, target.size))
    term = np.empty_like(residual)
    for start in range(0, target.size, RESIDUAL_BLOCK):
        stop = min(start + RESIDUAL_BLOCK, target.size)
        r, t = residual[: stop - start], term[: stop - start]
        r[:] = target[start:stop]
        for column, value in zip(regressor, theta, strict=True):
            r -= np.multiply(column[start:stop], value, out=t)
        for j, column in enumerate(regressor):
            products[j] += _dot(column[start:stop], r)
        squares += _dot(r, r)
    return products, math.sqrt(squares)


def _condition(eigenvalues: np.ndarray) -> float:
    """Condition number of a matrix from the eigenvalues of its Gram matrix (ascending)."""
    if not np.all(np.isfinite(eigenvalues)) or eigenvalues[0] <= 0:
        return math.inf
    return math.sqrt(float(eigenvalues[-1] / eigenvalues[0]))


def _peak(values: np.ndarray) -> float:
    """Largest absolute value (two reductions, no temporary array)."""
    return max(float(values.max()), -float(values.min())) if values.size else 0.0


def _norm(values: np.ndarray) -> float:
    """Euclidean norm; rescaled by the peak only where the squares overflow or underflow."""
    squares = float(np.einsum("i,i->", values, values))
    if 1e-200 < squares < math.inf:
        return math.sqrt(squares)
    peak = _peak(values)
    if peak == 0.0 or not math.isfinite(peak):
        return peak
    scaled = values / peak
    return peak * math.sqrt(float(np.einsum("i,i->", scaled, scaled)))


def _asymmetric_fit(
    acceleration: np.ndarray,
    target: np.ndarray,
    grid: np.ndarray | slice,
    velocity: np.ndarray,
    bank: _FilterBank,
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
    fit = _least_squares([acceleration, *extra], target, names, axis)
    out = {}
    for i, name in enumerate(names[1:], start=1):
        out[name] = float(fit["theta"][i])
        out[f"{name}_stderr"] = float(fit["stderr"][i])
    out["J"] = float(fit["theta"][0])
    return out
