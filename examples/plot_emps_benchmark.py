"""
The EMPS positioning-axis benchmark, end to end
===============================================

The Electro-Mechanical Positioning System benchmark (Janot, Gautier & Brunot, Workshop on
Nonlinear System Identification Benchmarks, 2019) is a real prismatic axis in its position loop,
logged at 1 kHz: the motor position ``qm`` (m) and the controller output ``vir`` (V; the force is
``gtau * vir``). It comes as two MATLAB files: an identification run (``DATA_EMPS.mat``) and an
independent validation run with force pulses (``DATA_EMPS_PULSES.mat``).

This example follows the benchmark's rules: it identifies on the identification run only, with
the defaults (the columns, the drive gain and the units), and scores on the validation run with
the benchmark's own metric, the open-loop simulation of the position from the logged input
(the state taken from the first 20 samples, the RMS error over the rest, no drift removed:
:func:`smcid.identify.compare_models` with ``metric="simulation"``). The figures measured this
way, against the published models, are in docs/benchmarks.md ("The EMPS benchmark").

The data are not shipped with smcid: set ``SMCID_EMPS_DATA`` to the folder holding the two
files (by default ``../../shared/benchmarks/emps`` from the examples folder, where the
project's build machine keeps them). Without them this example stops with a message naming the
folder it looked in.
"""

import os
from pathlib import Path

import matplotlib.pyplot as plt
from scipy import io as sio

from smcid import identify

DATA = Path(os.environ.get("SMCID_EMPS_DATA", "../../shared/benchmarks/emps"))
FILES = ("DATA_EMPS.mat", "DATA_EMPS_PULSES.mat")
missing = [name for name in FILES if not (DATA / name).is_file()]
if missing:
    raise FileNotFoundError(
        f"{DATA.resolve()}: {', '.join(missing)} not found; set SMCID_EMPS_DATA to the folder "
        f"of the EMPS benchmark's two MATLAB files"
    )

# The drive gain (N per V) is stored in the identification file.
gain = float(sio.loadmat(DATA / FILES[0])["gtau"].ravel()[0])
columns = [identify.AxisColumns("emps", "vir", "qm")]


def read(name):
    """One run as an axis log: time t (s), input vir (V), position qm (m)."""
    return identify.read_log(
        DATA / name,
        columns,
        time_col="t",
        output=identify.OutputScale("m"),
        output_kind="position",
        input_unit="V",
    )


identification, validation = read(FILES[0]), read(FILES[1])
model = identify.identify_logs(identification, gain=gain)
axis = model.axis("emps")
print(f"identification run: method {axis.method}, friction family {axis.friction_family}")
for name in ("J", "B", "Fc", "offset"):
    value, sigma = getattr(axis, name), axis.total_stderr(name)
    print(f"{name:>6} = {value:.5g} ± {sigma:.2g} {axis.units[name]}")
print("exit-3 reasons:", identify.quality_failures(axis) or "none")

result = identify.compare_models([("defaults", model)], validation, metric="simulation")
scored = result.comparisons[0].axes[0]
run = scored.simulation
print(f"validation run, open-loop simulation RMSE: {1e3 * run.rmse:.2f} mm")

fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, layout="constrained")
top.plot(run.time_s, 1e3 * run.measured, lw=1.0, label="measured (validation run)")
top.plot(run.time_s, 1e3 * run.simulated, lw=1.0, label="model simulated open loop")
top.set_ylabel("position, mm")
top.legend(loc="upper right")
bottom.plot(run.time_s, 1e3 * (run.measured - run.simulated), lw=0.8, color="C3")
bottom.set_ylabel("error, mm")
bottom.set_xlabel("time, s")
top.set_title(f"EMPS validation run: simulation RMSE {1e3 * run.rmse:.2f} mm")
plt.show()
