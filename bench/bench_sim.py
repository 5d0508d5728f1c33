"""Benchmark the SCARA simulator against a peer written with scipy's solve_ivp.

(a) One closed-loop 4-axis run (paper-sim move, paper PD gains, 1 ms ZOH) simulated by
    ``smcid.smc_design.plant._simulate`` and by ``scipy.integrate.solve_ivp`` (RK45, max_step = Ts,
    the controller held over each sample): the two trajectories must agree to 1e-6, and the ratio of
    wall times is printed.
(b) A batch of 1000 robots (random payloads 0–8 kg) × 2 s: robot-seconds simulated per wall
    second, with the default 4 RK4 steps per sample and with 2 (which still passes the
    step-halving check to ~3e-8). The 1-minute load average is printed: other jobs on the
    machine slow (b) directly (its threaded kernel waits for its slowest thread every sample).

The last line of output is one JSON object:
``{"speedup_vs_solve_ivp": x, "batch_robot_s_per_s": y, ...}``.
Run: ``.venv/bin/python bench/bench_sim.py`` (about a minute on 2 cores).
"""

from __future__ import annotations

import json
import os
import time

import numpy as np
from scipy.integrate import solve_ivp

from smcid.smc_design.control._baselines import PDController, paper_pd_gains
from smcid.smc_design.plant._params import load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import DEFAULT_SUBSTEPS, simulate, simulate_batch
from smcid.smc_design.plant._trajectory import paper_trajectory

TS_S = 1e-3
T_END_S = 1.5
BATCH = 1000
BATCH_T_END_S = 2.0


def simulate_with_solve_ivp(model, controller, trajectory, *, t_end_s, rtol, atol):
    """The peer: the same sampled loop, the plant integrated by solve_ivp between samples."""
    n = round(t_end_s / TS_S) + 1
    t = np.arange(n) * TS_S
    ref = trajectory.sample(t)
    limit = model.params.voltage_limit_v
    x = np.r_[ref.q[:, 0], ref.dq[:, 0]]
    q_log = np.empty((4, n))
    controller.reset()
    for k in range(n):
        q_log[:, k] = x[:4]
        u = np.clip(controller(t[k], x[:4], x[4:], ref.q[:, k], ref.dq[:, k], ref.ddq[:, k]),
                    -limit, limit)  # fmt: skip
        if k + 1 == n:
            break

        def rhs(_t, state, u=u):
            return np.r_[state[4:], model.forward_dynamics(state[:4], state[4:], u)]

        sol = solve_ivp(rhs, (t[k], t[k + 1]), x, method="RK45", max_step=TS_S,
                        rtol=rtol, atol=atol)  # fmt: skip
        x = sol.y[:, -1]
    return q_log


def best_of(fn, repeats):
    """Smallest wall time of ``repeats`` calls (s) and the last result."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return min(times), out


def main() -> None:
    params = load_scara_params()
    model = ScaraModel(params, payload_kg=4.0)
    traj = paper_trajectory("paper-sim", params)
    gains = paper_pd_gains()

    def ours():
        return simulate(model, PDController.from_gains(gains), traj, t_end_s=T_END_S).q

    ours()  # compile (or load the numba cache) outside the timing
    t_ours, q_ours = best_of(ours, 5)
    t_peer, q_peer = best_of(
        lambda: simulate_with_solve_ivp(
            model, PDController.from_gains(gains), traj, t_end_s=T_END_S, rtol=1e-10, atol=1e-12
        ),
        1,
    )
    max_diff = float(np.max(np.abs(q_ours - q_peer)))
    print(f"(a) {T_END_S} s closed loop: ours {t_ours * 1e3:.1f} ms, solve_ivp {t_peer:.2f} s, "
          f"max |q_ours - q_solve_ivp| = {max_diff:.2e}")  # fmt: skip

    rng = np.random.default_rng(0)
    models = [ScaraModel(params, payload_kg=m) for m in rng.uniform(0.0, 8.0, BATCH)]
    controller = PDController.from_gains(gains)

    simulate_batch(models[:64], controller, traj, t_end_s=0.01)  # compile the parallel kernel
    rates = {}
    for substeps in (DEFAULT_SUBSTEPS, 2):

        def batch(substeps=substeps):
            return simulate_batch(models, controller, traj, t_end_s=BATCH_T_END_S,
                                  substeps=substeps)  # fmt: skip

        t_batch, result = best_of(batch, 3)
        assert np.all(np.isfinite(result.q))
        rates[substeps] = BATCH * BATCH_T_END_S / t_batch
        print(f"(b) batch {BATCH} robots x {BATCH_T_END_S} s, {substeps} RK4 steps per sample: "
              f"{t_batch:.2f} s wall, {rates[substeps]:.0f} robot-s per s")  # fmt: skip

    summary = {
        "speedup_vs_solve_ivp": round(t_peer / t_ours, 1),
        "batch_robot_s_per_s": round(rates[DEFAULT_SUBSTEPS], 0),
        "batch_substeps": DEFAULT_SUBSTEPS,
        "batch_robot_s_per_s_substeps_2": round(rates[2], 0),
        "max_abs_diff_vs_solve_ivp": max_diff,
        "agree_to_1e-6": max_diff <= 1e-6,
        "ours_single_run_s": round(t_ours, 4),
        "solve_ivp_single_run_s": round(t_peer, 3),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "cpu_count": os.cpu_count(),
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
