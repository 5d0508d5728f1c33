"""
Bode comparison: a compressed TSP response against the fitted model
====================================================================

An axis that may run free (a conveyor, a spindle, a joint with room to turn) is driven in open
loop by an optimised Aoshima TSP (:func:`smcid.sigcomp.oatsp`) on a DC bias, which keeps the
velocity of one sign so that Coulomb friction is a constant force over the analysed periods
(docs/protocol.md). The simulated axis has stick-slip friction and a 16-bit encoder; its log and
the signal's sidecar are what ``smcid excite`` and a drive would write. The compression
(:func:`smcid.identify.empirical_response`, docs/method.md §2-§3) turns the steady periods into
the measured frequency response with its period-to-period scatter, and
:func:`smcid.identify.identify_axis` fits ``J``, ``B``, ``Fc`` and the offset from the same log.

:func:`smcid.identify.plot_bode` draws the measured response with its ±2σ band against the
fitted model and the truth, both evaluated as the exact sampled response of the held input.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from smcid import identify, sigcomp
from smcid.smc_design import plant

TRUTH = {"J": 0.02, "B": 0.2, "Fc": 0.05, "offset": 0.0}  # kg·m², N·m·s/rad, N·m, N·m
axis = plant.AxisPlant(k=1.0, **TRUTH)
signal = sigcomp.oatsp(2048, fs_hz=1000.0, amplitude=1.0, periods=4, warmup=1, bias=0.5)
u = signal.waveform()  # N·m (k = 1)
run = plant.simulate_axis(axis, u, fs_hz=signal.fs_hz, encoder_step=2 * np.pi / 2**16, seed=3)

with tempfile.TemporaryDirectory() as folder:
    path = Path(folder) / "spindle.csv"
    table = np.column_stack([run.t_s, run.u, run.q_meas])
    np.savetxt(path, table, delimiter=",", header="time_s,u,q", comments="", fmt="%.12g")
    sidecar = Path(folder) / "spindle.signal.json"
    sidecar.write_text(sigcomp.signal_to_json(signal), encoding="utf-8")
    excitation = sigcomp.load_signal(sidecar)
    (log,) = identify.read_log(path, [identify.AxisColumns("spindle", "u", "q")], input_unit="N*m")

model = identify.identify_axis(log, excitation=excitation, gain=1.0)
print(f"method {model.method}: {model.method_reason}")
for name in ("J", "B", "Fc"):
    value, sigma = getattr(model, name), model.total_stderr(name)
    print(f"{name:>3} = {value:.5g} ± {sigma:.2g} {model.units[name]}, truth {TRUTH[name]:g}")

response = identify.empirical_response(log, excitation=excitation)
truth = identify.AxisModel(
    name="spindle",
    method="reference",
    k=1.0,
    parameters=identify.ParameterEstimate(**TRUTH),
    delay_s=0.0,
    fit_percent=None,
    fs_hz=signal.fs_hz,
    n_samples=u.size,
    units=model.units,
)
band = response.mask & (response.frequency_hz < signal.fs_hz / 4)
f = response.frequency_hz[band]
fitted, true = model.frequency_response(f), truth.frequency_response(f)
print(f"fitted |G| within {np.max(np.abs(np.abs(fitted) / np.abs(true) - 1)):.2%} of the truth's")
print(f"over the {band.sum()} reliable bins up to {f.max():.0f} Hz")

fig, axes = plt.subplots(2, 1, figsize=(7, 7), sharex=True, layout="constrained")
identify.plot_bode(response, model, reference=truth, ax=tuple(axes))
axes[0].set_title("spindle: compressed TSP response, fitted model and truth")
# The legend below the panels, off the data.
axes[0].get_legend().remove()
fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize=8)
plt.show()
