"""Benchmark: ``smcid design --plant`` and ``smcid validate --plant`` of a 2-axis plant, side by
side with another version of smcid.

The plant is a rotary arm and a linear slide (identified models with friction, a load range,
drive limits); each command runs as a user runs it, in a fresh interpreter
(``python -m smcid.cli``), so import time counts. The peer is the same commands from another
checkout of the package, given as ``--peer DIR`` (a folder whose ``smcid`` entry is that
checkout: ``mkdir P && ln -s /path/to/checkout P/smcid``), run through ``PYTHONPATH``. Runs
alternate between the two and the medians are compared, of the wall time and of the CPU time
(user + system) of each command: on a machine shared with other work the wall time measures the
load as much as the program, the CPU time what a free machine would take. Prints
human-readable lines, then one JSON line.

Run: ``.venv/bin/python bench/bench_plant.py --peer P [--repeat 3]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GOALS_S = {"design": 2.0, "validate": 3.0}


def _axis(name: str, J: float, B: float, Fc: float, k: float, linear: bool) -> dict:
    length = "m" if linear else "rad"
    force = "N" if linear else "N*m"
    return {
        "name": name, "method": "idim", "k": k, "J": J, "J_stderr": 0.002 * J, "B": B,
        "B_stderr": 0.003 * B, "Fc": Fc, "Fc_stderr": 0.01 * Fc, "offset": 0.0,
        "offset_stderr": 0.01, "delay_s": 0.0, "fit_percent": 97.0, "fs_hz": 1000.0,
        "n_samples": 30000, "warnings": [], "input_timing": "held", "input_unit": "V",
        "units": {"J": "kg" if linear else "kg*m^2", "B": f"{force}*s/{length}", "Fc": force,
                  "offset": force},
    }  # fmt: skip


MODEL = {
    "schema": "smcid.model/1",
    "axes": [_axis("arm", 0.05, 0.5, 0.3, 0.5, False), _axis("slide", 4.0, 40.0, 5.0, 20.0, True)],
}
PLANT = {
    "schema": "smcid.plant/1",
    "axes": [
        {"name": "arm", "linear": False, "F_min": -0.6, "F_max": 0.6, "qd_max": 2.0,
         "qdd_max": 10.0, "u_max": 10.0, "range": [-1.5, 1.5], "force_unit": "N*m",
         "J_range": [0.05, 0.08]},
        {"name": "slide", "linear": True, "F_min": -9.0, "F_max": 9.0, "qd_max": 0.4,
         "qdd_max": 2.0, "u_max": 10.0, "range": [0.0, 0.5], "force_unit": "N",
         "J_range": [4.0, 7.0]},
    ],
}  # fmt: skip


def _time(args: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall time and CPU time (user + system of the child), s."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(args, env=env, capture_output=True, text=True, check=False)
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 3):
        raise SystemExit(f"{' '.join(args)} failed ({done.returncode}): {done.stderr[-400:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return elapsed, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--peer", required=True, help="folder holding the peer's smcid entry")
    parser.add_argument("--repeat", type=int, default=3)
    opts = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_plant_"))
    (work / "model.json").write_text(json.dumps(MODEL))
    (work / "plant.json").write_text(json.dumps(PLANT))
    ours = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    peer = {**ours, "PYTHONPATH": str(Path(opts.peer).resolve())}
    cli = [sys.executable, "-m", "smcid.cli"]
    times: dict[str, dict[str, list[tuple[float, float]]]] = {
        "design": {}, "validate": {}, "validate --no-plots": {},
    }  # fmt: skip
    for _ in range(opts.repeat):
        for who, env in (("smcid", ours), ("peer", peer)):
            gains = str(work / f"gains_{who}.json")
            design = [*cli, "design", str(work / "model.json"), "--plant", str(work / "plant.json"),
                      "-o", gains]  # fmt: skip
            times["design"].setdefault(who, []).append(_time(design, env))
            validate = [*cli, "validate", gains, "--plant", str(work / "plant.json"), "-o",
                        str(work / f"val_{who}")]  # fmt: skip
            times["validate"].setdefault(who, []).append(_time(validate, env))
            # the peer writes its figures whatever: its figure-less time is its full time
            quick = validate + (["--no-plots"] if who == "smcid" else [])
            times["validate --no-plots"].setdefault(who, []).append(_time(quick, env))
    result = {}
    for command, by in times.items():
        ours_s, peer_s = (statistics.median(w for w, _ in by[who]) for who in ("smcid", "peer"))
        ours_cpu, peer_cpu = (statistics.median(c for _, c in by[who]) for who in ("smcid", "peer"))
        result[command] = {
            "smcid_s": ours_s, "peer_s": peer_s, "speedup": peer_s / ours_s,
            "smcid_cpu_s": ours_cpu, "peer_cpu_s": peer_cpu, "cpu_speedup": peer_cpu / ours_cpu,
            "goal_s": GOALS_S[command.split()[0]],
        }  # fmt: skip
        print(
            f"{command} (--plant, 2 axes): smcid {ours_s:.2f} s, peer {peer_s:.2f} s, "
            f"speed-up {peer_s / ours_s:.2f}x; CPU {ours_cpu:.2f} s vs {peer_cpu:.2f} s, "
            f"{peer_cpu / ours_cpu:.2f}x (goal <= {GOALS_S[command.split()[0]]:g} s and >= 3x)"
        )
    print(json.dumps(result))


if __name__ == "__main__":
    main()
