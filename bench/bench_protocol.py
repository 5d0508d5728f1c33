"""Accuracy benchmark: the reciprocating protocol's closed-loop compression against IDIM.

The stick-slip axis (J = 0.204, B = 1.27, Coulomb 0.3, breakaway 0.4, offset 0.05) under a 5 Hz
PD position loop; a 1e-5 rad encoder and white noise for a 40 dB output SNR; each seed starts at
a random sub-count position. Two experiments, each over ``--seeds`` seeds:

* the reciprocating protocol (1 rad strokes at 0.25 rad/s, 24 periods of a 1024-sample OATSP),
  identified by the closed-loop compression and, side by side on the same logs, by IDIM;
* a closed-loop hold with a zero-mean OATSP (amplitudes 1 and 4), identified as ``smcid
  identify`` would (IDIM), with the quality verdict.

Prints tables (errors in %, offset absolute; coverage = share of 95 % intervals holding the
truth), then one JSON line. No timing: the figures are accuracies.

Run: ``.venv/bin/python bench/bench_protocol.py [--seeds 20]``
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from smcid.identify._closed_loop import identify_closed_loop
from smcid.identify._estimate import identify_axis
from smcid.identify._logs import AxisLog
from smcid.identify._quality import quality_failures
from smcid.sigcomp._protocol import reciprocating
from smcid.sigcomp._signals import oatsp
from smcid.smc_design.plant._axis import AxisPlant, PositionLoop, simulate_axis, simulate_axis_batch

FS = 1000.0
STEP = 1e-5
PLANT = AxisPlant(J=0.204, B=1.27, Fc=0.3, Fs=0.4, offset=0.05)
LOOP = PositionLoop.for_bandwidth(PLANT, 5.0, derivative_cutoff_hz=200.0)
TRUTH = {"J": PLANT.J, "B": PLANT.B, "Fc": PLANT.Fc, "offset": PLANT.offset}


def _log(u, q):
    return AxisLog(
        name="axis", u=u, y=q, output_kind="position", linear=False, input_unit="V",
        fs_hz=FS, t0_s=0.0, warnings=(), jitter=0.0,
    )  # fmt: skip


def _noise_for_40db(protocol) -> float:
    q_ref, dq_ref = protocol.reference()
    options = dict(loop=LOOP, q_ref=q_ref, dq_ref=dq_ref)
    moved = simulate_axis(PLANT, protocol.waveform(), **options).q
    held = simulate_axis(PLANT, np.zeros(protocol.total_samples), **options).q
    return 0.01 * float(np.sqrt(np.mean((moved - held)[protocol.in_window()] ** 2)))


def _scores(fits) -> dict:
    out = {}
    for key, truth in TRUTH.items():
        values = np.array([getattr(f, key) for f in fits])
        errors = values - truth if key == "offset" else 100.0 * (values / truth - 1.0)
        pairs = zip(values, [getattr(f, f"{key}_stderr") for f in fits], strict=True)
        covered = [e is not None and abs(v - truth) <= 1.96 * e for v, e in pairs]
        out[key] = {
            "max_abs_error": float(np.max(np.abs(errors))),
            "mean_error": float(np.mean(errors)),
            "std_error": float(np.std(errors)),
            "coverage": float(np.mean(covered)),
        }
    return out


def reciprocating_runs(seeds: int) -> dict:
    protocol = reciprocating(1.0, 0.25, n_samples=1024, amplitude=1.5, periods=24,
                             encoder_step=STEP)  # fmt: skip
    q_ref, dq_ref = protocol.reference()
    starts = np.random.default_rng(100).uniform(0.0, STEP, seeds)
    runs = simulate_axis_batch(
        PLANT, protocol.waveform(), loop=LOOP, q_ref=q_ref, dq_ref=dq_ref, q0=starts,
        encoder_step=STEP, noise_std=_noise_for_40db(protocol), seeds=range(seeds),
    )  # fmt: skip
    logs = [_log(runs.u[i], runs.q_meas[i]) for i in range(seeds)]
    closed = [identify_closed_loop(log, protocol) for log in logs]
    idim = [identify_axis(log, method="idim") for log in logs]
    return {
        "duration_s": protocol.duration_s,
        "closed_loop_compression": _scores(closed),
        "idim": _scores(idim),
    }


def stuck_runs(seeds: int) -> dict:
    out = {}
    for amplitude in (1.0, 4.0):
        signal = oatsp(4096, amplitude=amplitude, periods=4, warmup=1)
        b_errors, failed = [], []
        for seed in range(seeds):
            run = simulate_axis(PLANT, signal.waveform(), loop=LOOP, encoder_step=STEP,
                                noise_std=STEP, seed=seed)  # fmt: skip
            model = identify_axis(_log(run.u, run.q_meas))
            b_errors.append(100.0 * (model.B / PLANT.B - 1.0))
            failed.append(bool(quality_failures(model)))
        b_errors = np.array(b_errors)
        passed = ~np.array(failed)
        out[f"amplitude_{amplitude:g}"] = {
            "B_error_median": float(np.median(b_errors)),
            "B_error_max_abs": float(np.max(np.abs(b_errors))),
            "exit_3_share": float(np.mean(failed)),
            "passed_with_B_beyond_5_percent": int(np.sum(passed & (np.abs(b_errors) > 5.0))),
        }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    recip = reciprocating_runs(args.seeds)
    print(f"reciprocating protocol, {args.seeds} seeds, {recip['duration_s']:.0f} s each:")
    print("(J, B, Fc in % of the truth; offset absolute, N·m)")
    print(f"{'estimator':<26}{'key':<8}{'max |err|':>11}{'mean':>11}{'std':>11}{'cover':>7}")
    for name in ("closed_loop_compression", "idim"):
        for key, s in recip[name].items():
            print(f"{name:<26}{key:<8}{s['max_abs_error']:>11.3g}{s['mean_error']:>+11.3g}"
                  f"{s['std_error']:>11.3g}{s['coverage']:>7.2f}")  # fmt: skip
    stuck = stuck_runs(args.seeds)
    print(f"closed-loop hold, zero-mean OATSP, stiction, {args.seeds} seeds (IDIM):")
    for name, s in stuck.items():
        print(f"  {name}: B error median {s['B_error_median']:+.1f} %, max |err| "
              f"{s['B_error_max_abs']:.1f} %, exit 3 in {100 * s['exit_3_share']:.0f} %, "
              f"passed with |B err| > 5 %: {s['passed_with_B_beyond_5_percent']}")  # fmt: skip
    print(json.dumps({"reciprocating": recip, "stuck_hold": stuck}))


if __name__ == "__main__":
    main()
