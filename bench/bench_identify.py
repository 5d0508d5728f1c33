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
(goals <= 1.5 and <= 4). The same log as Parquet (the CSV's values) is identified too:
``identify_csv_over_parquet`` is how many times faster that is (goal >= 4).

The ``smcid`` command turns numpy's transparent-huge-page hint off where the kernel compacts
memory synchronously for it (:mod:`smcid._common.memory`); a plain ``pandas.read_csv`` keeps
numpy's default and pays those stalls. So read_csv runs twice: as a user would run it
(``read_csv``, the headline's peer) and with ``NUMPY_MADVISE_HUGEPAGE=0`` like smcid
(``read_csv_small_pages``, the like-for-like peer); both ratios are printed. This process
(the in-process split) follows smcid's policy.

Usage: ``python bench/bench_identify.py [--rows N] [--repeats R]``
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

from smcid._common.memory import hugepage_hints_stall, prefer_small_pages

prefer_small_pages()  # before numpy loads, as the smcid command does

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
    return {
        "in_process_identify_vs_read_csv": (min(read_log_s) + min(fit_s)) / min(read_s),
        "in_process_read_log_s": min(read_log_s),
        "in_process_identify_4_axes_s": min(fit_s),
        "in_process_read_csv_s": min(read_s),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=3_600_000)
    parser.add_argument("--repeats", type=int, default=5)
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
            }
        )
    )


if __name__ == "__main__":
    main()
