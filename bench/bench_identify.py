"""Benchmark: `smcid identify` on a 3.6 M-row, 4-axis, 1 kHz CSV versus pandas.read_csv of it.

All run as child processes (interpreter start-up and imports included), alternating, on the
same file in a temporary directory; each one's fastest run counts (the machine is shared), and
their CPU times are printed too. The headline is ``smcid identify LOG.csv`` with the column
options only, i.e. the defaults a user gets (method auto, which picks IDIM for a log without a
test signal, with the friction family chosen from the data); ``--no-friction`` and
``--friction coulomb`` are timed as well (``identify_auto_over_coulomb``: goal <= 3). The
in-process split (read_log / identification of the four axes, after the imports) follows.
The log is an open-loop, position-only recording of four first-order axes (exact ZOH
simulation, encoder quantization) driven by band-limited noise, so the velocity reverses
every ~90 samples: a worst case for the friction fit's zero-velocity handling. Prints one
JSON line last: ``{"identify_vs_read_csv": ratio, "peak_rss_over_file_size": x, ...}``
(goals <= 2 and <= 4). The same log as Parquet (the CSV's values) is identified too:
``identify_csv_over_parquet`` is how many times faster that is; the Parquet read itself is
to be at least 2 times faster than the CSV's (docs/benchmarks.md).

The ``smcid`` command turns numpy's transparent-huge-page hint off where the kernel compacts
memory synchronously for it (:mod:`smcid._common.memory`); a plain ``pandas.read_csv`` keeps
numpy's default and pays those stalls. So read_csv runs twice: as a user would run it
(``read_csv``, the headline's peer) and with ``NUMPY_MADVISE_HUGEPAGE=0`` like smcid
(``read_csv_small_pages``, the like-for-like peer); both ratios are printed. This process
(the in-process split) follows smcid's policy.

A closed-loop log of the same size (the four axes in PD loops tracking band-limited
references, quantized encoder, drive noise; columns u, q and the reference r per axis) is
identified with its references and controllers (the default estimator is then IDIM-IV) and with
``--estimator ls``, against ``pandas.read_csv`` of it with small pages
(``identify_iv_vs_read_csv_small_pages``; ``--no-closed-loop`` skips it). In process, the
Parquet log is read against the CSV (``in_process_read_log_csv_over_parquet``).

Usage: ``python bench/bench_identify.py [--rows N] [--repeats R] [--no-closed-loop]``
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from smcid._common.memory import hugepage_hints_stall, prefer_small_pages

prefer_small_pages()  # before numpy loads, as the smcid command does

import numba  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy import signal  # noqa: E402

from smcid.identify._estimate import identify_logs  # noqa: E402
from smcid.identify._logs import AxisColumns, read_log  # noqa: E402

FS_HZ = 1000.0
AXES = (  # (J, B): per unit input
    (0.02, 0.2),
    (0.01, 0.15),
    (0.05, 0.4),
    (0.002, 0.05),
)
COUNTS_PER_RAD = 4 * 4096 / (2 * math.pi)


def _write_log(path: Path, rows: int, seed: int = 0) -> dict[str, tuple[float, float]]:
    rng = np.random.default_rng(seed)
    columns: dict[str, np.ndarray] = {"time_s": np.arange(rows) / FS_HZ}
    sos = signal.butter(2, 20.0, fs=FS_HZ, output="sos")
    truth = {}
    for i, (J, B) in enumerate(AXES, start=1):
        u = 5.0 * signal.sosfilt(sos, rng.standard_normal(rows))
        a = math.exp(-B / (J * FS_HZ))
        v = signal.lfilter([0.0, (1 - a) / B], [1.0, -a], u)
        vss = u / B
        dq = vss / FS_HZ + (v - vss) * (J / B) * (1 - a)
        q = np.concatenate([[0.0], np.cumsum(dq[:-1])])
        columns[f"u{i}"] = u
        columns[f"q{i}"] = np.round(q * COUNTS_PER_RAD) / COUNTS_PER_RAD
        truth[f"axis{i}"] = (J, B)
    pd.DataFrame(columns).to_csv(path, index=False, float_format="%.9g")
    return truth


#: The closed-loop log's position loops: PD, this bandwidth (zeta 0.7), backward-difference
#: velocity; each tracks band-limited noise (this corner, rad RMS), quantized encoder, white
#: drive noise (per unit input, RMS).
LOOP_HZ, REFERENCE_HZ, REFERENCE_RAD, DRIVE_NOISE = 15.0, 1.0, 1.0, 0.05


@numba.njit(cache=True)
def _pd_loop(ref, noise, J, B, kp, kd, quantum, fs):  # pragma: no cover (compiled)
    """u and the quantized position of J q'' + B q' = u + noise under a PD on the measurement."""
    n = ref.size
    a = math.exp(-B / (J * fs))
    u = np.empty(n)
    y = np.empty(n)
    q = v = 0.0
    last = 0.0
    for i in range(n):
        y[i] = quantum * np.round(q / quantum)
        if i == 0:
            last = y[0]
        u[i] = kp * (ref[i] - y[i]) - kd * (y[i] - last) * fs
        last = y[i]
        vss = (u[i] + noise[i]) / B
        q += vss / fs + (v - vss) * (J / B) * (1.0 - a)
        v = vss + (v - vss) * a
    return u, y


def _write_closed_loop_log(path: Path, rows: int, seed: int = 1) -> dict[str, Any]:
    """The four axes in PD loops (columns u_i, q_i and the reference r_i); the truth and each
    axis' controller (as ``--controller`` takes it)."""
    rng = np.random.default_rng(seed)
    columns: dict[str, np.ndarray] = {"time_s": np.arange(rows) / FS_HZ}
    sos = signal.butter(2, REFERENCE_HZ, fs=FS_HZ, output="sos")
    out: dict[str, Any] = {"truth": {}, "controllers": []}
    wn = 2 * math.pi * LOOP_HZ
    for i, (J, B) in enumerate(AXES, start=1):
        ref = signal.sosfiltfilt(sos, rng.standard_normal(rows))
        # From rest: the loop starts at 0, the reference fades in over 2 s.
        ref *= REFERENCE_RAD / np.std(ref) * np.minimum(np.arange(rows) / (2.0 * FS_HZ), 1.0)
        kp, kd = J * wn**2, 2 * 0.7 * wn * J - B
        noise = DRIVE_NOISE * rng.standard_normal(rows)
        u, q = _pd_loop(ref, noise, J, B, kp, kd, 1.0 / COUNTS_PER_RAD, FS_HZ)
        columns.update({f"u{i}": u, f"q{i}": q, f"r{i}": ref})
        out["truth"][f"axis{i}"] = (J, B)
        out["controllers"].append(f"pid:kp={kp!r},kd={kd!r},velocity=difference")
    pd.DataFrame(columns).to_csv(path, index=False, float_format="%.9g")
    return out


def _run_child(args: list[str], env: dict[str, str]) -> tuple[float, int, str, float]:
    """Wall time (s), peak RSS (bytes), stdout and CPU time (user + system, s) of a child."""
    start = time.perf_counter()
    proc = subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    _, status, usage = os.wait4(proc.pid, 0)
    elapsed = time.perf_counter() - start
    out = proc.stdout.read() if proc.stdout else ""
    err = proc.stderr.read() if proc.stderr else ""
    code = os.waitstatus_to_exitcode(status)
    if code not in (0, 3):
        raise SystemExit(f"child {args[:3]} failed with exit code {code}: {err.strip()}")
    return elapsed, usage.ru_maxrss * 1024, out, usage.ru_utime + usage.ru_stime


def _in_process_ratio(path: Path) -> dict[str, float]:
    """The same comparison inside this process, after the imports (fastest of two runs)."""
    specs = [AxisColumns(f"axis{i}", f"u{i}", f"q{i}") for i in range(1, len(AXES) + 1)]
    read_s, read_log_s, fit_s = [], [], []
    for _ in range(2):
        start = time.perf_counter()
        pd.read_csv(path)
        read_s.append(time.perf_counter() - start)
        start = time.perf_counter()
        logs = read_log(path, specs)
        read_log_s.append(time.perf_counter() - start)
        start = time.perf_counter()
        identify_logs(logs)
        fit_s.append(time.perf_counter() - start)
    parquet_s = []
    for _ in range(2):
        start = time.perf_counter()
        read_log(path.with_suffix(".parquet"), specs)
        parquet_s.append(time.perf_counter() - start)
    return {
        "in_process_read_log_csv_over_parquet": min(read_log_s) / min(parquet_s),
        "in_process_read_log_parquet_s": min(parquet_s),
        "in_process_identify_vs_read_csv": (min(read_log_s) + min(fit_s)) / min(read_s),
        "in_process_read_log_s": min(read_log_s),
        "in_process_identify_4_axes_s": min(fit_s),
        "in_process_read_csv_s": min(read_s),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=3_600_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--no-closed-loop", action="store_true", help="Skip the closed-loop (IDIM-IV) log."
    )
    args = parser.parse_args()
    smcid = str(Path(sys.executable).with_name("smcid"))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "log.csv"
        truth = _write_log(path, args.rows)
        size = path.stat().st_size
        parquet = Path(tmp) / "log.parquet"
        pd.read_csv(path).to_parquet(parquet, index=False)
        cols = []
        for i in range(1, len(AXES) + 1):
            cols += ["--input-col", f"u{i}", "--output-col", f"q{i}"]
        read_csv = [sys.executable, "-c", f"import pandas; pandas.read_csv({str(path)!r})"]
        # The user's environment, without this process's huge-page setting.
        user_env = {k: v for k, v in os.environ.items() if k != "NUMPY_MADVISE_HUGEPAGE"}
        if os.environ.get("NUMPY_MADVISE_HUGEPAGE") == "1":
            user_env["NUMPY_MADVISE_HUGEPAGE"] = "1"  # asked for: smcid keeps it too
        small_pages = {**user_env, "NUMPY_MADVISE_HUGEPAGE": "0"}
        commands = {
            "read_csv": (read_csv, user_env),
            "read_csv_small_pages": (read_csv, small_pages),
            "identify": ([smcid, "identify", str(path), *cols], user_env),
            "identify_no_friction": (
                [smcid, "identify", str(path), *cols, "--no-friction"],
                user_env,
            ),
            "identify_coulomb": (
                [smcid, "identify", str(path), *cols, "--friction", "coulomb"],
                user_env,
            ),
            "identify_parquet": ([smcid, "identify", str(parquet), *cols], user_env),
        }
        loop = None
        if not args.no_closed_loop:
            closed = Path(tmp) / "loop.csv"
            loop = _write_closed_loop_log(closed, args.rows)
            iv_cols = [*cols]
            for i, law in enumerate(loop["controllers"], start=1):
                iv_cols += ["--reference-col", f"r{i}", "--controller", law]
            read_closed = [sys.executable, "-c", f"import pandas; pandas.read_csv({str(closed)!r})"]
            commands["read_csv_closed_loop_small_pages"] = (read_closed, small_pages)
            commands["identify_closed_loop_iv"] = (
                [smcid, "identify", str(closed), *iv_cols],
                user_env,
            )
            commands["identify_closed_loop_ls"] = (
                [smcid, "identify", str(closed), *iv_cols, "--estimator", "ls"],
                user_env,
            )
        # Alternate the commands and keep each one's fastest run: the machine is shared.
        runs: dict[str, list[tuple[float, int, str, float]]] = {name: [] for name in commands}
        for _ in range(args.repeats):
            for name, (command, env) in commands.items():
                runs[name].append(_run_child(command, env))
        wall = {name: min(r[0] for r in result) for name, result in runs.items()}
        # Each repeat runs the commands back to back: the median of their ratios resists load
        # that changes between repeats (reported beside the ratio of the fastest runs).
        pairs = zip(runs["identify"], runs["read_csv"], strict=True)
        pair_ratio = statistics.median(ident[0] / read[0] for ident, read in pairs)
        rss = {name: max(r[1] for r in result) for name, result in runs.items()}
        cpu = {name: min(r[3] for r in result) for name, result in runs.items()}
        out = runs["identify"][-1][2]
        loop_errors = {}
        if loop is not None:
            for key in ("identify_closed_loop_iv", "identify_closed_loop_ls"):
                for a in json.loads(runs[key][-1][2])["axes"]:
                    J, B = loop["truth"][a["name"]]
                    loop_errors[f"{key[-2:]}_{a['name']}"] = {
                        "J_error_percent": 100 * (a["J"] / J - 1),
                        "B_error_percent": 100 * (a["B"] / B - 1),
                        "estimator": a.get("estimator"),
                    }
        same = json.loads(out)["axes"] == json.loads(runs["identify_parquet"][-1][2])["axes"]
        in_process = _in_process_ratio(path)
    model = json.loads(out)
    errors = {
        a["name"]: {
            "J_error_percent": 100 * (a["J"] / truth[a["name"]][0] - 1),
            "B_error_percent": 100 * (a["B"] / truth[a["name"]][1] - 1),
        }
        for a in model["axes"]
    }
    print(json.dumps(errors))
    if loop_errors:
        print(json.dumps(loop_errors))
    closed_loop = {}
    if loop is not None:
        closed_loop = {
            "identify_iv_vs_read_csv_small_pages": wall["identify_closed_loop_iv"]
            / wall["read_csv_closed_loop_small_pages"],
            "identify_ls_vs_read_csv_small_pages": wall["identify_closed_loop_ls"]
            / wall["read_csv_closed_loop_small_pages"],
            "identify_closed_loop_iv_s": wall["identify_closed_loop_iv"],
            "identify_closed_loop_ls_s": wall["identify_closed_loop_ls"],
            "read_csv_closed_loop_small_pages_s": wall["read_csv_closed_loop_small_pages"],
            "identify_closed_loop_iv_cpu_s": cpu["identify_closed_loop_iv"],
        }
    print(
        json.dumps(
            {
                "identify_vs_read_csv": wall["identify"] / wall["read_csv"],
                "identify_vs_read_csv_median_of_pairs": pair_ratio,
                "identify_vs_read_csv_small_pages": wall["identify"] / wall["read_csv_small_pages"],
                "parquet_vs_read_csv_small_pages": wall["identify_parquet"]
                / wall["read_csv_small_pages"],
                "numpy_hugepage_hints_stall": hugepage_hints_stall(),
                "peak_rss_over_file_size": rss["identify"] / size,
                "identify_no_friction_vs_read_csv": wall["identify_no_friction"] / wall["read_csv"],
                # The default (--friction auto) fits and cross-validates the friction families.
                "identify_auto_over_coulomb": wall["identify"] / wall["identify_coulomb"],
                "identify_coulomb_s": wall["identify_coulomb"],
                "identify_csv_over_parquet": wall["identify"] / wall["identify_parquet"],
                "identify_parquet_s": wall["identify_parquet"],
                "parquet_same_estimates": same,
                "identify_s": wall["identify"],
                "identify_no_friction_s": wall["identify_no_friction"],
                "read_csv_s": wall["read_csv"],
                "read_csv_small_pages_s": wall["read_csv_small_pages"],
                "read_csv_peak_rss_over_file_size": rss["read_csv"] / size,
                # CPU time (all threads) is less sensitive than wall time to a shared machine.
                "identify_cpu_s": cpu["identify"],
                "identify_no_friction_cpu_s": cpu["identify_no_friction"],
                "read_csv_cpu_s": cpu["read_csv"],
                "file_size_mb": size / 1e6,
                "rows": args.rows,
                "axes": len(AXES),
                "max_rss_self_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                **in_process,
                **closed_loop,
            }
        )
    )


if __name__ == "__main__":
    main()
