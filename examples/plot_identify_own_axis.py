"""
Identify your own axis from a closed-loop log
=============================================

A joint that cannot run free is logged in its own position loop: the drive input ``u`` and the
encoder reading ``q`` while the axis follows ordinary moves. This example simulates such a log
with the public simulator (a PD loop, stick-slip friction, a 16-bit encoder, a small dither on
the drive), writes it as the CSV a drive would export, reads it back with
:func:`smcid.identify.read_log` and identifies ``J q'' + B q' + F(q') = k u`` with
:func:`smcid.identify.identify_axis`. Without a known test signal the method is inverse-model
least squares (IDIM, docs/identification.md); the friction family is chosen by cross-validation
(docs/commands.md, ``--friction auto``).

The figure is the identified friction curve with its one-sigma band, over the friction the log
itself shows, binned by velocity (:func:`smcid.identify.plot_friction`).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from smcid import identify
from smcid.smc_design import plant

# The truth: a rotary axis with Coulomb friction and a gravity-like offset (SI units, k = 1
# N·m per unit input, so the input is logged in N·m).
TRUTH = {"J": 0.05, "B": 0.2, "Fc": 0.3, "offset": 0.05}
axis = plant.AxisPlant(k=1.0, joint_range=(-1.5, 1.5), **TRUTH)

fs_hz, seconds = 1000.0, 8.0
t = np.arange(round(fs_hz * seconds)) / fs_hz
q_ref = 0.4 * np.sin(2 * np.pi * 0.35 * t) + 0.15 * np.sin(2 * np.pi * 1.1 * t)  # rad
dq_ref = np.gradient(q_ref, t)  # rad/s
dither = 0.2 * np.random.default_rng(1).standard_normal(t.size)  # N·m, added to the loop's output
run = plant.simulate_axis(
    axis,
    dither,
    fs_hz=fs_hz,
    loop=plant.PositionLoop(kp=40.0, kd=2.0),
    q_ref=q_ref,
    dq_ref=dq_ref,
    encoder_step=2 * np.pi / 2**16,
    seed=1,
)

with tempfile.TemporaryDirectory() as folder:
    path = Path(folder) / "axis.csv"
    table = np.column_stack([run.t_s, run.u, run.q_meas])
    np.savetxt(path, table, delimiter=",", header="time_s,u,q", comments="", fmt="%.10g")
    (log,) = identify.read_log(
        path, [identify.AxisColumns("x", "u", "q")], input_unit="N*m", output_kind="position"
    )

model = identify.identify_axis(log, gain=1.0)
print(f"method {model.method}, friction family {model.friction_family}")
for name in ("J", "B", "Fc", "offset"):
    value, sigma = getattr(model, name), model.total_stderr(name)
    print(
        f"{name:>6} = {value:.5g} ± {sigma:.2g} {model.units[name]:<10}"
        f" truth {TRUTH[name]:g} ({(value - TRUTH[name]) / sigma:+.1f} σ)"
    )
print("exit-3 reasons:", identify.quality_failures(model) or "none")

fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
identify.plot_friction(model, log, ax=ax)
ax.set_title("friction of the identified axis against the log's binned friction")
plt.show()
