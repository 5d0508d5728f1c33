"""Benchmark: `fleet identify` of synthetic 60-s, 1 kHz, 4-axis closed-loop logs, serial vs Dask.

The logs (400 by default: 100 robots x 4 days of the synthetic fleet, encoder counts and drive
commands as CSV, about 4 MB each) are written to a temporary folder first. Then, in the same
run, the same manifest is identified into two fresh databases: serially in this process
(:func:`smcid.identify.fleet._runner.run_serial`, the peer) and on a ``LocalCluster`` of 2 worker
processes of one thread each. Both do the same work per log (hash, read, IDIM on four axes);
the client writes the database in both.

The two runs alternate over ``--rounds`` rounds (serial first, then Dask first, ...), each into
a fresh database, so that a change of the shared machine's load hits both alike. Printed: the
speedup (median over rounds of the wall-time ratio; and fastest vs fastest), the Dask overhead
per log as a share of the per-log work (``W / speedup - 1``: whatever W workers take beyond
1/W of the serial time), the extra CPU time of the Dask run (workers' and client's, against
the serial process's: Dask's own work, which contention does not inflate), the ratio of the
tasks' own times (above 1 when the cores were busy with other work), the cluster's start-up,
the peak memory (maximum resident set) of each worker and of the client, and the load average
before and after.
Goals on 2 cores: speedup >= 1.7, overhead <= 15 %. Last line, JSON:
``{"dask_speedup": x, "dask_overhead_share": y, "dask_cpu_overhead_share": z, ...}``.

Usage: ``python bench/bench_fleet.py [--logs N] [--seconds S] [--workers W] [--rounds R]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import tempfile
import time
from pathlib import Path

from smcid.identify.fleet import _synthetic as syn
from smcid.identify.fleet._manifest import read_manifest
from smcid.identify.fleet._runner import dask_client, identify_fleet, plan
from smcid.identify.fleet._store import FleetStore


def _peak_rss_mb() -> float:
    """This process's peak resident set, MB (ru_maxrss is in kB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _write_logs(folder: Path, n_logs: int, seconds: float, client) -> Path:
    robots = max(1, n_logs // 4)
    fleet = syn.SyntheticFleet(robots, seed=11)
    jobs = [(r, d) for d in range(-(-n_logs // robots)) for r in fleet.robot_names()][:n_logs]
    futures = [
        client.submit(syn.write_robot_day, folder, fleet, r, d, seconds=seconds, pure=False)
        for r, d in jobs
    ]
    (folder / "manifest.csv").write_text(syn.manifest_text(client.gather(futures)))
    return folder / "manifest.csv"


def _worker_cpu(client) -> float:
    """CPU seconds (user + system) used so far by all of the cluster's workers."""
    return sum(client.run(_cpu_seconds).values())


def _cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _serial(tasks, folder: Path, name: str) -> tuple[float, float, float]:
    """Wall, task-time sum and CPU seconds of a serial run into a fresh database."""
    cpu = _cpu_seconds()
    with FleetStore(folder / name) as store:
        summary = identify_fleet(tasks, store)
    return summary.seconds, summary.compute_seconds, _cpu_seconds() - cpu


def _dask(tasks, folder: Path, name: str, client) -> tuple[float, float, float]:
    """Wall, task-time sum and CPU seconds (client and workers) of a run on ``client``."""
    cpu = _cpu_seconds() + _worker_cpu(client)
    with FleetStore(folder / name) as store:
        summary = identify_fleet(tasks, store, client=client)
    return summary.seconds, summary.compute_seconds, _cpu_seconds() + _worker_cpu(client) - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--logs", type=int, default=400)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    load_before = os.getloadavg()
    serial, dask = [], []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        fleet = syn.SyntheticFleet(max(1, args.logs // 4), seed=11)
        start = time.perf_counter()
        with dask_client(workers=args.workers) as client:
            manifest = _write_logs(folder, args.logs, args.seconds, client)
        print(f"wrote {args.logs} logs in {time.perf_counter() - start:.1f} s", flush=True)
        tasks = plan(read_manifest(manifest), syn.fleet_config(fleet))
        size_mb = sum(t.entry.path.stat().st_size for t in tasks) / len(tasks) / 1e6
        start = time.perf_counter()
        with dask_client(workers=args.workers) as client:
            startup = time.perf_counter() - start
            # Alternating order, so that a change of the machine's load hits both alike.
            for r in range(args.rounds):
                runs = [
                    lambda r=r: serial.append(_serial(tasks, folder, f"s{r}.sqlite")),
                    lambda r=r: dask.append(_dask(tasks, folder, f"d{r}.sqlite", client)),
                ]
                for run in runs if r % 2 == 0 else runs[::-1]:
                    run()
                print(f"round {r + 1}: serial {serial[-1][0]:.1f} s, dask {dask[-1][0]:.1f} s")
            worker_rss = client.run(_peak_rss_mb)
    load_after = os.getloadavg()

    n, w = len(tasks), args.workers
    ratios = [s[0] / d[0] for s, d in zip(serial, dask, strict=True)]
    speedup = statistics.median(ratios)
    best = min(s[0] for s in serial) / min(d[0] for d in dask)
    overhead = w / speedup - 1.0
    cpu_overhead = statistics.median(d[2] / s[2] - 1.0 for s, d in zip(serial, dask, strict=True))
    task_share = statistics.median(d[1] / s[1] for s, d in zip(serial, dask, strict=True))
    per_log = min(s[0] for s in serial) / n
    print(
        f"{n} logs of {args.seconds:g} s at 1 kHz, 4 axes, {size_mb:.1f} MB each; "
        f"{args.rounds} rounds"
    )
    print(f"serial:      {1e3 * per_log:.0f} ms per log (fastest round)")
    print(
        f"speedup:     {speedup:.2f}x median of rounds {[round(x, 2) for x in ratios]}; "
        f"{best:.2f}x fastest vs fastest; cluster start-up {startup:.1f} s"
    )
    print(f"overhead:    {100 * overhead:.1f} % of the per-log work (W / speedup - 1)")
    print(f"             {100 * cpu_overhead:.1f} % more CPU time (workers + client) than serial")
    print(f"             task times x{task_share:.2f} of serial's (> 1: the cores were shared)")
    rss = ", ".join(f"{v:.0f}" for v in worker_rss.values())
    print(f"peak RSS:    workers {rss} MB; client {_peak_rss_mb():.0f} MB")
    print(f"load avg:    {load_before[0]:.1f} before, {load_after[0]:.1f} after (1 min)")
    print(
        json.dumps(
            {
                "dask_speedup": round(speedup, 3),
                "dask_speedup_fastest": round(best, 3),
                "dask_overhead_share": round(overhead, 4),
                "dask_cpu_overhead_share": round(cpu_overhead, 4),
                "peak_worker_rss_mb": round(max(worker_rss.values()), 1),
                "serial_ms_per_log": round(1e3 * per_log, 1),
            }
        )
    )


if __name__ == "__main__":
    main()
