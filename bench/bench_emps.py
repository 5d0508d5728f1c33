"""Benchmark: the EMPS positioning axis, identified on its identification run, scored on its
validation run with the benchmark's own metric.

The Electro-Mechanical Positioning System benchmark (Janot, Gautier & Brunot, Workshop on
Nonlinear System Identification Benchmarks, 2019) gives two runs of one real axis: 1 kHz, the
motor position ``qm`` (m) and the controller output ``vir`` (V, force = ``gtau`` vir). This
script downloads nothing: it takes the two MATLAB files by path (``--data DIR``, holding
``DATA_EMPS.mat`` and ``DATA_EMPS_PULSES.mat``).

1. ``smcid identify DATA_EMPS.mat`` with the defaults (only the columns, the gain read from the
   file and the units) and with each ``--friction`` family, as child processes (start-up
   included; the fastest of ``--repeats`` runs counts, the machine being shared);
2. each model is scored by ``smcid compare MODEL.json DATA_EMPS_PULSES.mat --simulate``: simulated
   **open loop** from the validation run's force with the exact stick-slip of the plant
   simulators, the state started from the first 20 samples (the nonlinear-benchmark
   convention), the RMSE of ``qm`` over the rest in mm (no drift removed) and the NRMSE fit in
   %. The validation run is never fitted;
3. the published IDIM-LS models (symmetric and asymmetric, the benchmark's reference values)
   are scored the same way, for scale.

Prints a table, then one JSON line: ``{"default": {...}, "auto_over_coulomb_time": ...}``.

Usage: ``python bench/bench_emps.py [--data DIR] [--repeats R]``
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy import io as sio

from smcid.identify import FrictionCurve, IdentifiedModel, load_model

#: Where the benchmark's files are by default (a path of the project's CI machine).
DEFAULT_DATA = Path("/work/shared/benchmarks/emps")
#: Samples that set the simulation's initial state (the benchmark's convention).
INIT_SAMPLES = 20
#: The benchmark's published IDIM-LS models (M kg, friction in N, N s/m).
PUBLISHED = {
    "published IDIM-LS (4 parameters)": (
        95.1089,
        FrictionCurve.coulomb(B=203.5034, Fc=20.3935, offset=-3.1648),
    ),
    "published asymmetric IDIM-LS (5)": (
        95.1540,
        FrictionCurve(Fc_pos=20.1440, Fc_neg=20.6277, Fv_pos=166.7061, Fv_neg=240.4236),
    ),
}
FAMILIES = (None, "coulomb", "asymmetric", "stribeck")


def _load(path: Path) -> dict[str, np.ndarray]:
    data = sio.loadmat(path)
    return {key: np.asarray(value, dtype=float).ravel() for key, value in data.items()
            if not key.startswith("__")}  # fmt: skip


def simulation_score(model_path: Path, data_dir: Path) -> tuple[float, float]:
    """``smcid compare MODEL --simulate`` on the validation run: (simulation_rmse in mm,
    simulation_fit_percent)."""
    smcid = str(Path(sys.executable).with_name("smcid"))
    out = model_path.with_suffix(".compare.json")
    command = [
        smcid, "compare", str(model_path), str(data_dir / "DATA_EMPS_PULSES.mat"),
        "--time-col", "t", "--input-col", "vir", "--output-col", "qm", "--output-unit", "m",
        "--input-unit", "V", "--simulate", "--init-samples", str(INIT_SAMPLES), "-o", str(out),
    ]  # fmt: skip
    proc = subprocess.run(command, capture_output=True, text=True)
    if proc.returncode not in (0, 3):
        raise SystemExit(f"smcid compare failed ({proc.returncode}): {proc.stderr.strip()}")
    axis = json.loads(out.read_text())["axes"][0]
    return 1000.0 * axis["simulation_rmse"], axis["simulation_fit_percent"]


def _published_model(template: Path, out: Path, J: float, curve: FrictionCurve) -> Path:
    """A model.json of a published model (sample input timing, as the benchmark's IDIM-LS)."""
    axis = load_model(template).axes[0]
    parameters = dataclasses.replace(
        axis.parameters,
        J=J,
        B=0.5 * (curve.Fv_pos + curve.Fv_neg),
        Fc=0.5 * (curve.Fc_pos + curve.Fc_neg),
        offset=curve.offset + 0.5 * (curve.Fc_pos - curve.Fc_neg),
    )
    family = "coulomb" if curve.Fv_pos == curve.Fv_neg else "asymmetric"
    published = dataclasses.replace(
        axis,
        parameters=parameters,
        method="reference",
        delay_s=0.0,
        input_timing="sample",
        diagnostics=None,
        friction={"family": family, "parameters": {}, "curve": curve.to_dict()},
    )
    out.write_text(json.dumps(IdentifiedModel(axes=(published,)).to_dict()))
    return out


def plateau_forces(run: dict[str, np.ndarray], gain: float, fs_hz: float) -> dict[float, float]:
    """Mean force (N) at each constant-velocity plateau of a run (m/s): the friction there.

    The runs move at six speeds (three each way); where the acceleration of the 20 Hz
    low-passed position is below 0.02 m/s², the drive force is the friction at that speed.
    """
    from scipy import signal

    sos = signal.butter(4, 20.0, fs=fs_hz, output="sos")
    q = signal.sosfiltfilt(sos, run["qm"])
    v = np.gradient(q, 1.0 / fs_hz)
    a = np.gradient(v, 1.0 / fs_hz)
    force = gain * run["vir"]
    steady = np.abs(a) < 0.02
    out = {}
    for speed in (-0.1247, -0.0826, -0.0421, 0.0421, 0.0826, 0.1247):
        rows = steady & (np.abs(v - speed) < 0.01)
        out[speed] = float(force[rows].mean())
    return out


def _identify(data_dir: Path, gain: float, family: str | None, out: Path, repeats: int):
    smcid = str(Path(sys.executable).with_name("smcid"))
    command = [
        smcid, "identify", str(data_dir / "DATA_EMPS.mat"), "--time-col", "t",
        "--input-col", "vir", "--output-col", "qm", "--gain", repr(gain),
        "--output-unit", "m", "--input-unit", "V", "-o", str(out),
    ]  # fmt: skip
    if family is not None:
        command += ["--friction", family]
    best, code = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        proc = subprocess.run(command, capture_output=True, text=True)
        best = min(best, time.perf_counter() - start)
        code = proc.returncode
        if code not in (0, 3):
            raise SystemExit(f"smcid identify failed ({code}): {proc.stderr.strip()}")
    return best, code


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    for name in ("DATA_EMPS.mat", "DATA_EMPS_PULSES.mat"):
        if not (args.data / name).is_file():
            raise SystemExit(f"{args.data / name} not found: give --data DIR")
    validation = _load(args.data / "DATA_EMPS_PULSES.mat")
    gain = float(_load(args.data / "DATA_EMPS.mat")["gtau"][0])
    fs_hz = 1.0 / float(np.median(np.diff(validation["t"])))
    rows, summary = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for family in FAMILIES:
            out = Path(tmp) / f"{family or 'default'}.json"
            seconds, code = _identify(args.data, gain, family, out, args.repeats)
            axis = load_model(out).axes[0]
            rmse, fit = simulation_score(out, args.data)
            parameters = (axis.friction or {}).get("parameters") or {}
            n_par = 1 + sum(1 for key in parameters if not key.endswith("_stderr"))
            label = f"identify --friction {family}" if family else "identify (defaults)"
            rows.append((label, axis.friction_family, n_par, code, rmse, fit, seconds))
            summary[family or "default"] = {
                "family": axis.friction_family,
                "parameters": n_par,
                "exit_code": code,
                "simulation_rmse_mm": rmse,
                "simulation_fit_percent": fit,
                "identify_s": seconds,
            }
        for i, (label, (J, curve)) in enumerate(PUBLISHED.items()):
            path = _published_model(
                Path(tmp) / "default.json", Path(tmp) / f"pub{i}.json", J, curve
            )
            rmse, fit = simulation_score(path, args.data)
            n_par = int(label.split("(")[1].split()[0].rstrip(")"))
            rows.append((label, "-", n_par, None, rmse, fit, None))
    print(f"{'model':38s} {'family':11s} {'par':>3s} {'exit':>4s} {'RMSE mm':>8s} "
          f"{'fit %':>7s} {'time s':>7s}")  # fmt: skip
    for label, family, n_par, code, rmse, fit, seconds in rows:
        print(
            f"{label:38s} {family:11s} {n_par:3d} {'' if code is None else code:>4} "
            f"{rmse:8.2f} {fit:7.2f} {'' if seconds is None else f'{seconds:.2f}':>7s}"
        )
    summary["auto_over_coulomb_time"] = (
        summary["default"]["identify_s"] / summary["coulomb"]["identify_s"]
    )
    # The friction at the plateaus of the two runs: what no model of the identification run
    # can know about the validation run.
    ident = plateau_forces(_load(args.data / "DATA_EMPS.mat"), gain, fs_hz)
    valid = plateau_forces(validation, gain, fs_hz)
    ratios = {f"{speed:+.4f}": valid[speed] / ident[speed] for speed in ident}
    print("plateau force, validation over identification run: " + ", ".join(
        f"{speed} m/s {ratio:.3f}" for speed, ratio in ratios.items()))  # fmt: skip
    summary["plateau_force_ratio"] = ratios
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
