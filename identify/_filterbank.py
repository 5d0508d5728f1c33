"""Linear filters for long logs: an overlap-save FFT filter bank in numpy alone.

IDIM's regressor columns are zero-phase filters of the output and the input (docs/method.md §6): the
Butterworth low-pass run forward and backward (``|H|^2`` on the FFT grid), central differences
and the parallel FIR, decimated. :class:`FilterBank` applies any number of them to a signal
with one forward FFT per chunk, and a decimated filter never computes the samples it drops.
:func:`piecewise_constant_fir` filters a signal of few distinct runs (the sign of the velocity)
from its changes of value. Both give the filtfilt-then-polyphase-FIR result to rounding,
without importing ``scipy.signal`` (about 1 s of a command's start-up).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: Order of the Butterworth low-pass (run forward and backward, so |H|^2 is of twice it).
BUTTER_ORDER = 4
#: Shortest FFT chunk of the overlap-save filters, samples (a power of two).
MIN_CHUNK = 8192
#: Chunks transformed together: a block of a few MB.
CHUNKS_PER_BLOCK = 32
#: Relative level at which the zero-phase Butterworth impulse response counts as ended (above
#: the ~1e-16 rounding floor of the FFT that computes it).
TAIL_LEVEL = 1e-13


def fast_length(n: int) -> int:
    """The smallest ``2^a 3^b 5^c >= n``: a length pocketfft transforms fast (a length with a
    large prime factor can be many times slower). Equal to ``scipy.fft.next_fast_len(n,
    real=True)``, without importing scipy.fft (0.2 s of a command's start-up)."""
    if n <= 6:
        return max(n, 1)
    best = 1 << (n - 1).bit_length()
    power5 = 1
    while power5 < best:
        power35 = power5
        while power35 < best:
            # The smallest power of two taking power35 to n or beyond.
            candidate = power35 << max(0, (-(-n // power35) - 1).bit_length())
            best = min(best, candidate)
            power35 *= 3
        power5 *= 5
    return best


def lowpass_taps(n_taps: int, cutoff: float) -> np.ndarray:
    """Hamming-windowed sinc low-pass, unit DC gain (``scipy.signal.firwin``'s default design).

    ``cutoff`` is in cycles per sample (cut-off in Hz over the sampling rate in Hz).
    """
    lag = np.arange(n_taps) - (n_taps - 1) / 2.0
    taps = 2.0 * cutoff * np.sinc(2.0 * cutoff * lag) * np.hamming(n_taps)
    return taps / taps.sum()


def butterworth_power(n_fft: int, cutoff: float) -> np.ndarray:
    """``|H|^2`` of the digital Butterworth low-pass (bilinear, pre-warped) on the rfft grid.

    This is the response of the filter run forward and backward (filtfilt), the zero-phase
    filter of docs/method.md §6. ``cutoff`` is in cycles per sample.
    """
    omega = 2.0 * np.pi * np.arange(n_fft // 2 + 1) / n_fft
    ratio = np.tan(0.5 * omega) / math.tan(math.pi * cutoff)
    # At Nyquist tan() is ~1e16: the clip keeps the power finite, the response is 0 there.
    return 1.0 / (1.0 + np.minimum(ratio, 1e30) ** (2 * BUTTER_ORDER))


def butterworth_tail(cutoff: float) -> int:
    """Samples after which the zero-phase Butterworth impulse response stays below TAIL_LEVEL."""
    # The slowest pole decays like exp(-2 pi cutoff sin(pi / 2N)) per sample: a grid 64 times
    # the cut-off period holds the response down to ~1e-30, so the circular wrap is negligible.
    n_grid = 1 << max(10, math.ceil(math.log2(64.0 / cutoff)))
    response = np.fft.irfft(butterworth_power(n_grid, cutoff), n_grid)
    above = np.flatnonzero(np.abs(response[: n_grid // 2]) > TAIL_LEVEL * response[0])
    return int(above[-1]) + 1


@dataclass(frozen=True)
class FilterBank:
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
    def for_filters(cls, nd: int, *, overlap: int) -> FilterBank:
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
        if any(stride not in (1, self.nd) for _, stride in filters):
            raise ValueError(f"filter strides must be 1 or nd={self.nd}")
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


def value_changes(values: np.ndarray) -> np.ndarray:
    """Indices k where ``values[k] != values[k-1]``."""
    return np.flatnonzero(values[1:] != values[:-1]) + 1


def piecewise_constant_fir(
    values: np.ndarray,
    taps: np.ndarray,
    rows: np.ndarray,
    nd: int,
    changes: np.ndarray | None = None,
) -> np.ndarray:
    """``sum_m taps[m] values[r + c - m]`` (c: the middle tap) at full-rate samples r = rows nd.

    For a signal that changes value seldom (the sign of the velocity): the support
    ``s .. s + L-1`` of a row starts at ``values[s]`` and each change at k (by
    ``d = values[k] - values[k-1]``) adds ``d`` to the rest, so the row is
    ``values[s] sum(taps) + sum_k d tail[k - s]``, where ``tail[i]`` sums the taps met from
    position i of the support on. The work goes with the number of changes times L/nd instead
    of a forward FFT of the signal; the result is the FFT filter bank's to rounding. The
    supports must lie inside the signal. ``changes`` is :func:`value_changes` of ``values``
    when the caller has it.
    """
    length = taps.size
    centre = (length - 1) // 2
    # The support is read forward against the reversed taps; tail[i] sums taps[::-1][i:].
    tail = np.cumsum(taps)[::-1]
    starts = rows * nd + centre - (length - 1)
    if rows.size and (starts[0] < 0 or starts[-1] + length > values.size):
        raise ValueError("a filter support reaches beyond the signal")
    out = values[starts] * float(np.sum(taps))
    changes = value_changes(values) if changes is None else changes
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
