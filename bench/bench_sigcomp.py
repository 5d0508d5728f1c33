"""Benchmark: compress() against the bare numpy FFTs it cannot avoid.

A 2^20-sample log: 16 periods of a 2^16-sample OATSP (no warm-up), with white noise. The peer is
``rfft`` of the averaged period followed by ``irfft`` (the signal-compression core with nothing
else: no averaging, no validation, no noise estimate). Both run side by side in one process,
call for call alternately; the ratio is the median over the pairs. Prints human-readable lines, then
one JSON line.

Run: ``.venv/bin/python bench/bench_sigcomp.py [--repeat 201]``
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from smcid.sigcomp._compress import compress
from smcid.sigcomp._signals import oatsp


def _alternating_times(first, second, repeat: int) -> np.ndarray:
    """Wall times, shape (repeat, 2), calling the two functions alternately so that machine load
    hits both alike."""
    times = np.empty((repeat, 2))
    for row in times:
        for column, func in enumerate((first, second)):
            start = time.perf_counter()
            func()
            row[column] = time.perf_counter() - start
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=201)
    args = parser.parse_args()

    n, periods = 2**16, 16
    sig = oatsp(n, n // 4, periods=periods, warmup=0, bias=0.1)
    rng = np.random.default_rng(0)
    y = np.tile(np.roll(sig.period, 3), periods) + rng.normal(0.0, 0.01, n * periods)
    inverse = sig.half_spectrum.conj() / np.abs(sig.half_spectrum) ** 2
    mean_period = y.reshape(periods, n).mean(axis=0)

    def bare() -> np.ndarray:
        return np.fft.irfft(np.fft.rfft(mean_period) * inverse, n=n)

    def ours() -> np.ndarray:
        return compress(y, sig).impulse_response

    assert np.allclose(bare(), ours(), atol=1e-9)  # both compute the same IR
    times = _alternating_times(bare, ours, args.repeat)
    t_bare, t_ours = np.median(times, axis=0)
    # The median of per-pair ratios resists load that changes between pairs.
    ratio = float(np.median(times[:, 1] / times[:, 0]))
    print(f"log: {n * periods} samples = {periods} periods x {n} (OATSP, m = {n // 4})")
    print(f"bare numpy rfft(mean period) + irfft : {t_bare * 1e3:8.3f} ms (median)")
    print(f"smcid.sigcomp._compress (ideal, white noise): {t_ours * 1e3:8.3f} ms (median)")
    print(f"ratio compress / bare FFTs           : {ratio:8.2f}  (median of pairs; goal <= 2)")
    print(
        json.dumps(
            {
                "compress_vs_bare_fft": round(ratio, 3),
                "compress_ms": round(t_ours * 1e3, 4),
                "bare_fft_ms": round(t_bare * 1e3, 4),
                "n_samples": n,
                "periods": periods,
            }
        )
    )


if __name__ == "__main__":
    main()
