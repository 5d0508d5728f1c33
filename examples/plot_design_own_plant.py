"""
Design switching gains for your own one-axis plant
==================================================

A machine that is not the built-in SCARA is described by what the design must dominate and
cover: the disturbance range ``[F_min, F_max]`` (friction, load, gravity: everything but
``J q'' + B q'``), the largest desired rates and the drive limit. That is a plant.json
(docs/formats.md); here it is the same content as a dictionary, read with
:func:`smcid.smc_design.plant.plant_from_dict`. With the identified model of the axis,
:func:`smcid.smc_design.design.design_for_plant` designs the gains from the existence condition
(Eq. 15) over the ±3σ box of J and B, with a required margin of 10 % on every inequality.

The left panel shows the margin every inequality achieves against the required one. The right
panel shows the existence condition itself over the phase plane of the error: Eq. 15's
``J·s·ṡ`` divided by ``|s|``, the force with which the law drives the state towards the
switching line ``s = c·e + ė = 0``, at its least favourable over the corners of the J/B box,
both ends of the disturbance and the rate limits. Negative everywhere means that ``|s|``
decreases from every state; :func:`smcid.smc_design.evaluation.existence_grid` checks the
sampled-data version of it (one controller period at a time) on a grid of states.
"""

import itertools

import matplotlib.pyplot as plt
import numpy as np

from smcid import identify
from smcid.smc_design import design, evaluation, plant

# A linear slide driven in N per V: the identified model (kg, N·s/m, N; 1 % standard errors).
estimate = identify.ParameterEstimate(J=5.5, B=60.0, J_stderr=0.055, B_stderr=0.6)
axis_model = identify.AxisModel(
    name="slide",
    method="idim",
    k=20.0,
    parameters=estimate,
    delay_s=0.0,
    fit_percent=98.0,
    fs_hz=1000.0,
    n_samples=20000,
    units={"J": "kg", "B": "N*s/m", "Fc": "N", "offset": "N"},
)
model = identify.IdentifiedModel((axis_model,))

plant_json = {
    "schema": "smcid.plant/1",
    "axes": [
        {
            "name": "slide",
            "linear": True,
            "F_min": -9.0,  # N
            "F_max": 9.0,  # N
            "qd_max": 0.4,  # m/s
            "qdd_max": 2.0,  # m/s²
            "u_max": 10.0,  # V
            "range": [0.0, 0.5],  # m
            "force_unit": "N",
        }
    ],
}
description = plant.plant_from_dict(plant_json)
result = design.design_for_plant(model, description)
gains = result.design.axes[0]
print(f"slope c = {gains.c:.3g} 1/s (B/J = {estimate.B / estimate.J:.3g} 1/s)")
print(f"M1L = {gains.M1L.pos:+.3g} / {gains.M1L.neg:+.3g} V by the sign of s")
required = gains.margins["required"]
margins = {k: v for k, v in gains.margins.items() if k != "required" and v is not None}
worst = min(margins, key=margins.get)
print(f"smallest margin {margins[worst]:.3f} ({worst}), required {required:.2f}")

checks = evaluation.existence_grid(
    result.design, result.plant.axes, e_max=[0.01], s_max=[0.2], n_points=21
)
for check in checks:
    print(f"{check.variant}: {check.n_violations} of {check.n_states} grid states violate")

# The largest J·s·ṡ / |s| (N) over the box corners, the disturbance ends and the rate corners.
c = gains.c
e, de = np.meshgrid(np.linspace(-0.01, 0.01, 201), np.linspace(-0.15, 0.15, 201))
corners = itertools.product(
    gains.J_design_range, gains.B_range, (gains.F_min, gains.F_max), (-0.4, 0.4), (-2.0, 2.0)
)
worst_total = np.full(e.shape, -np.inf)
for J, B, F, dqd, ddqd in corners:
    terms = design.existence_terms(gains, J=J, B=B, e=e, de=de, dqd=dqd, ddqd=ddqd, F=F)
    worst_total = np.maximum(worst_total, terms.total())
s = c * e + de
reaching = np.where(np.abs(s) > 1e-9, worst_total / np.maximum(np.abs(s), 1e-9), np.nan)
print(f"least reaching force over the plane: {np.nanmax(reaching):.3g} N (< 0: |s| decreases)")

fig, (ax_m, ax_p) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
names = sorted(margins)
ax_m.barh(names, [margins[n] for n in names])
ax_m.axvline(required, color="k", ls="--", label=f"required {required:.0%}")
ax_m.set(xscale="log", xlabel="achieved relative margin", title="margins of Eq. 15")
ax_m.legend(loc="lower right")
ax_m.tick_params(axis="y", labelsize=7)
scale = np.nanmax(np.abs(reaching))
mesh = ax_p.pcolormesh(e * 1e3, de, reaching, cmap="RdBu_r", vmin=-scale, vmax=scale)
ax_p.plot(e[0] * 1e3, -c * e[0], "k--", lw=1, label="s = 0")
ax_p.set(xlabel="e (mm)", ylabel="de/dt (m/s)", title="least favourable J·ds/dt·sign(s) (N)")
ax_p.legend(loc="upper right")
fig.colorbar(mesh, ax=ax_p, label="N (negative: towards s = 0)")
plt.show()
