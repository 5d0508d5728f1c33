"""Benchmark: the exported C controller's 4-axis step against the Python reference law.

Gains are designed on the built-in SCARA's true axis values (as in the tests). The C side is a
loop in C (compiled with the export's -O2 flags) stepping one controller through a table of
states, so neither ctypes nor Python is in the timed path: 1024 random states (unpredictable
branches, the worst case) and the 1501 samples of a closed-loop paper-sim run with 8 kg (what a
DSP sees). The peer is
``SlidingModeController`` called once per step on (4,) arrays as a simulator would, and, for
reference, its vectorised cost per state on a (n, 4) batch. Runs alternate side by side and the
medians are compared. Prints human-readable lines, then one JSON line.

Run: ``.venv/bin/python bench/bench_export_c.py [--variant smc] [--repeat 15]``
"""

from __future__ import annotations

import argparse
import ctypes
import json
import tempfile
import time

import numpy as np

from smcid.identify._model import AxisModel, IdentifiedModel
from smcid.identify._parameters import ParameterEstimate
from smcid.smc_design.control._export_c import compile_controller, generate_c
from smcid.smc_design.control._smc import VARIANTS, SlidingModeController
from smcid.smc_design.design._envelope import disturbance_envelope
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.design._scara_design import PAPER_SLOPES
from smcid.smc_design.design._synthesis import DesignOptions, design_gains
from smcid.smc_design.plant._params import load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import simulate
from smcid.smc_design.plant._trajectory import paper_trajectory

GOAL_NS = 1000.0
N_RANDOM = 1024

_LOOP = """\
#include "smcid_controller.h"

/* Step one controller n_steps times through a table of states; sink keeps u observable. */
void smcid_bench_loop(long n_steps, long n_table, const SMCID_REAL *q, const SMCID_REAL *dq,
                      const SMCID_REAL *qd, const SMCID_REAL *dqd, const SMCID_REAL *ddqd,
                      SMCID_REAL *sink)
{
    smcid_controller c;
    SMCID_REAL u[SMCID_AXES];
    long k, j = 0;
    int i;
    smcid_init(&c);
    for (i = 0; i < SMCID_AXES; ++i) {
        sink[i] = 0;
    }
    for (k = 0; k < n_steps; ++k) {
        const long o = j * SMCID_AXES;
        smcid_step(&c, q + o, dq + o, qd + o, dqd + o, ddqd + o, u);
        for (i = 0; i < SMCID_AXES; ++i) {
            sink[i] += u[i];
        }
        j = (j + 1 == n_table) ? 0 : j + 1;
    }
}
"""


def scara_design() -> GainDesign:
    """Gains for the paper-sim move from the plant's true axis values with 1 % standard errors."""
    params = load_scara_params()
    traj = paper_trajectory("paper-sim", params)
    fixed = {"method": "sigcomp", "delay_s": 0.0, "fit_percent": 99.0}
    fixed.update(fs_hz=1000.0, n_samples=4096)
    truth = ScaraModel(params).axis_models(traj.sample(np.array([0.0])).q[:, 0])
    axes = tuple(
        AxisModel(
            name=a.name,
            k=a.k,
            parameters=ParameterEstimate(
                J=a.J,
                B=a.B,
                J_stderr=0.01 * a.J,
                B_stderr=0.01 * a.B,
                Fc_stderr=0.0,
                offset_stderr=0.0,
            ),
            **fixed,
        )
        for a in truth
    )
    model = IdentifiedModel(axes=axes)
    envelope = disturbance_envelope(params, model, traj)
    return design_gains(model, envelope, slopes=PAPER_SLOPES, options=DesignOptions(u_limit_v=10.0))


def random_states(design: GainDesign, n: int, seed: int) -> list[np.ndarray]:
    """q, dq, qd, dqd, ddqd of shape (n, 4) with |s| spread over the dead zone and eps."""
    rng = np.random.default_rng(seed)
    c = np.array([a.c for a in design.axes])
    shape = (n, len(design.axes))
    qd = rng.uniform(-2.0, 2.0, shape)
    dqd = rng.normal(0.0, 1.0, shape)
    ddqd = rng.normal(0.0, 10.0, shape)
    e = rng.choice([-1.0, 1.0], shape) * 10.0 ** rng.uniform(-7.0, -1.0, shape)
    s = rng.choice([-1.0, 1.0], shape) * 10.0 ** rng.uniform(-5.0, 0.5, shape)
    return [qd + e, dqd + s - c * e, qd, dqd, ddqd]


def closed_loop_states(design: GainDesign, variant: str) -> list[np.ndarray]:
    """q, dq, qd, dqd, ddqd of shape (n, 4) along a Python closed-loop paper-sim run (8 kg)."""
    params = load_scara_params()
    traj = paper_trajectory("paper-sim", params)
    controller = SlidingModeController(design, variant=variant)
    run = simulate(ScaraModel(params, payload_kg=8.0), controller, traj)
    return [np.ascontiguousarray(x.T) for x in (run.q, run.dq, run.qd, run.dqd, run.ddqd)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", choices=VARIANTS, default="smc")
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--c-steps", type=int, default=2_000_000)
    parser.add_argument("--py-steps", type=int, default=3000)
    args = parser.parse_args()

    design = scara_design()
    tables = {
        "random": random_states(design, N_RANDOM, seed=0),
        "closed_loop": closed_loop_states(design, args.variant),
    }
    batch = random_states(design, 100_000, seed=1)
    python = SlidingModeController(design, variant=args.variant)
    export = generate_c(design, variant=args.variant)

    with tempfile.TemporaryDirectory() as tmp:
        builds = {
            real: compile_controller(
                export, f"{tmp}/{real}", real=real, extra_sources={"bench_loop.c": _LOOP}
            )
            for real in ("double", "float")
        }
        c_tables = {
            (real, kind): [np.ascontiguousarray(x, dtype=build.dtype) for x in states]
            for real, build in builds.items()
            for kind, states in tables.items()
        }
        sinks = {real: np.zeros(4, dtype=build.dtype) for real, build in builds.items()}

        def c_loop(real: str, kind: str) -> None:
            states = c_tables[real, kind]
            pointers = [ctypes.c_void_p(x.ctypes.data) for x in (*states, sinks[real])]
            builds[real].library.smcid_bench_loop(
                ctypes.c_long(args.c_steps), ctypes.c_long(states[0].shape[0]), *pointers
            )

        def py_loop() -> None:
            python.reset()
            table = tables["random"]
            for k in range(args.py_steps):
                j = k % N_RANDOM
                python(0.0, *(x[j] for x in table))

        def py_batch() -> None:
            python.reset(batch[0].shape[0])
            python(0.0, *batch)

        runs = [
            ("double", lambda: c_loop("double", "random"), args.c_steps),
            ("py", py_loop, args.py_steps),
            ("float", lambda: c_loop("float", "random"), args.c_steps),
            ("batch", py_batch, batch[0].shape[0]),
            ("double_cl", lambda: c_loop("double", "closed_loop"), args.c_steps),
            ("float_cl", lambda: c_loop("float", "closed_loop"), args.c_steps),
        ]
        times: dict[str, list[float]] = {key: [] for key, _, _ in runs}
        for _ in range(args.repeat):
            for key, func, count in runs:
                start = time.perf_counter()
                func()
                times[key].append((time.perf_counter() - start) / count * 1e9)
    ns = {key: float(np.median(v)) for key, v in times.items()}
    ratio = ns["py"] / ns["double"]
    n_cl = tables["closed_loop"][0].shape[0]
    print(f"variant {args.variant}, {len(design.axes)} axes, C loops compiled with -O2")
    rows = [
        (f"C double, {N_RANDOM} random states", ns["double"], f"ns/step (goal {GOAL_NS:g})"),
        (f"C float, {N_RANDOM} random states", ns["float"], "ns/step"),
        (f"C double, {n_cl} closed-loop states", ns["double_cl"], "ns/step"),
        (f"C float, {n_cl} closed-loop states", ns["float_cl"], "ns/step"),
        ("Python SlidingModeController on (4,)", ns["py"], "ns/step"),
        ("Python on a (100000, 4) batch", ns["batch"], "ns/state"),
        ("ratio Python (4,) / C double random", ratio, ""),
    ]
    for label, value, unit in rows:
        print(f"{label:<38}: {value:9.1f} {unit}")
    worst = max(ns[k] for k in ("double", "float", "double_cl", "float_cl"))
    print(
        json.dumps(
            {
                "variant": args.variant,
                "c_double_ns_per_step": round(ns["double"], 2),
                "c_float_ns_per_step": round(ns["float"], 2),
                "c_double_closed_loop_ns_per_step": round(ns["double_cl"], 2),
                "c_float_closed_loop_ns_per_step": round(ns["float_cl"], 2),
                "python_ns_per_step": round(ns["py"], 1),
                "python_batch_ns_per_state": round(ns["batch"], 2),
                "python_over_c_double": round(ratio, 1),
                "goal_ns_per_step": GOAL_NS,
                "meets_goal": worst <= GOAL_NS,
            }
        )
    )


if __name__ == "__main__":
    main()
