"""
Compress a measured response into the frequency response
=========================================================

Play an optimised Aoshima time-stretched pulse (OATSP) on a first-order velocity plant
``k / (J s + B)``, add measurement noise, and compress the steady periods into the plant's
frequency response: FFT, the inverse phase filter, and the period-to-period scatter as the
noise estimate (docs/method.md §2-§3).

The drive holds its input over each sample, so the truth to compare with is the exact discrete
response of the held input, ``(k/B)(1 - a) z^-1 / (1 - a z^-1)`` with ``a = exp(-B Ts / J)``
(docs/method.md §4.1), not the continuous ``k / (J s + B)``: the two part near the Nyquist
frequency, which is why the fit uses the discrete form.
"""

import matplotlib.pyplot as plt
import numpy as np
from scipy import signal as sps

from smcid import sigcomp

J, B, k = 0.02, 0.5, 1.0  # kg·m², N·m·s/rad, N·m per V
excitation = sigcomp.oatsp(1024, fs_hz=1000.0, amplitude=1.0, periods=4, warmup=1)
u = excitation.waveform()

# The velocity of the axis for the held input, with 1 % measurement noise.
ts = 1.0 / excitation.fs_hz
a = np.exp(-B * ts / J)
velocity = sps.lfilter([0.0, k / B * (1 - a)], [1.0, -a], u)
rng = np.random.default_rng(0)
measured = velocity + rng.normal(0.0, 0.01 * velocity.std(), velocity.size)

result = sigcomp.compress(measured, excitation)
print(f"noise std {result.noise_std:.3g} rad/s from {result.periods} periods")

f = result.frequency_hz[1:]
z = np.exp(2j * np.pi * f * ts)
held = (k / B) * (1 - a) / (z - a)
continuous = k / (J * 2j * np.pi * f + B)
g = result.frequency_response[1:]
std = result.frequency_response_std[1:]
inside = np.mean(np.abs(g - held) <= 2 * std)
print(f"{inside:.0%} of the bins within 2 standard deviations of the held-input truth")

fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(7, 5), sharex=True, layout="constrained")
ax_m.fill_between(f, np.abs(g) - 2 * std, np.abs(g) + 2 * std, alpha=0.3, label="±2σ (scatter)")
ax_m.loglog(f, np.abs(g), label="compressed (measured)")
ax_m.loglog(f, np.abs(held), "--", label="held input, exact")
ax_m.loglog(f, np.abs(continuous), ":", label="continuous k / (J s + B)")
ax_m.set(ylabel="|G| (rad/s per V)", title="velocity frequency response of the axis")
ax_m.legend()
ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(g))), label="compressed")
ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(held))), "--", label="held input, exact")
ax_p.semilogx(f, np.degrees(np.angle(continuous)), ":", label="continuous")
ax_p.set(xlabel="frequency (Hz)", ylabel="phase (deg)")
plt.show()
