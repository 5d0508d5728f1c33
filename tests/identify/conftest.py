"""Simulated axis logs with known truth, shared by the identify tests.

Linear axes are simulated exactly (ZOH discretisation); Coulomb friction by fine-step integration
with exact exponential steps between events and stick when the force cannot break away.
Convention: u[n] is held over [n Ts, (n+1) Ts); q[n], v[n] are sampled at t = n Ts.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import signal

from identify.logs import AxisLog


def zoh_velocity(u, *, J, B, k=1.0, fs_hz=1000.0):
    """Exact sampled velocity of J v' + B v = k u for a held input; time on the last axis."""
    a = math.exp(-B / (J * fs_hz))
    # v[n] = a v[n-1] + (k/B)(1-a) u[n-1]
    return signal.lfilter([0.0, k / B * (1.0 - a)], [1.0, -a], u, axis=-1)


def zoh_position(u, *, J, B, k=1.0, fs_hz=1000.0):
    """Exact sampled position (q[0] = 0, at rest) of J q'' + B q' = k u for a held input."""
    ts = 1.0 / fs_hz
    tau = J / B
    a = math.exp(-ts / tau)
    v = zoh_velocity(u, J=J, B=B, k=k, fs_hz=fs_hz)
    gain = k / B
    # Over one sample: dq = vss*ts + (v - vss)*tau*(1 - a), with vss = gain*u[n].
    vss = gain * np.asarray(u, dtype=float)
    dq = vss * ts + (v - vss) * tau * (1.0 - a)
    q = np.zeros_like(dq)
    q[..., 1:] = np.cumsum(dq[..., :-1], axis=-1)
    return q


class FrictionAxis:
    """Fine-step integrator of J v' + B v + Fc sign(v) + offset = k u with stick."""

    def __init__(self, *, J, B, Fc, offset, k=1.0, fs_hz=1000.0, substeps=20):
        self.J, self.B, self.Fc, self.offset, self.k = J, B, Fc, offset, k
        self.h = 1.0 / (fs_hz * substeps)
        self.substeps = substeps
        self.a = math.exp(-B * self.h / J)
        self.tau = J / B
        self.q = 0.0
        self.v = 0.0

    def step(self, u):
        """Advance one sample with u held; returns (q, v) at the end."""
        force = self.k * u - self.offset
        q, v = self.q, self.v
        for _ in range(self.substeps):
            if v == 0.0 and abs(force) <= self.Fc:
                continue
            direction = 1.0 if (v > 0.0 or (v == 0.0 and force > 0.0)) else -1.0
            vss = (force - direction * self.Fc) / self.B
            v_new = vss + (v - vss) * self.a
            q += vss * self.h + (v - vss) * self.tau * (1.0 - self.a)
            # A reversal inside the substep ends in stick; the O(h) error is negligible here.
            v = 0.0 if v_new * direction < 0.0 else v_new
        self.q, self.v = q, v
        return q, v

    def run(self, u):
        """Open-loop response to a sequence u; arrays q, v at the sample instants."""
        q = np.empty(len(u))
        v = np.empty(len(u))
        for n, un in enumerate(np.asarray(u, dtype=float).tolist()):
            q[n], v[n] = self.q, self.v
            self.step(un)
        return q, v


def closed_loop_log(
    *,
    J=0.02,
    B=0.1,
    Fc=0.3,
    offset=-0.12,
    k=1.0,
    fs_hz=1000.0,
    seconds=30.0,
    bandwidth_hz=20.0,
    reference_hz=3.0,
    reference_rad=1.0,
    counts_per_rad=4096 * 4 / (2 * math.pi),
    noise_rad=2e-4,
    seed=0,
):
    """PD position loop (~bandwidth_hz) tracking a band-limited random reference.

    Returns time, u, the measured (noisy, quantized) position and the truth.
    """
    rng = np.random.default_rng(seed)
    n = int(seconds * fs_hz)
    sos = signal.butter(4, reference_hz, fs=fs_hz, output="sos")
    ref = signal.sosfiltfilt(sos, rng.standard_normal(n + 2000))[1000:-1000]
    ref *= reference_rad / np.std(ref)
    # zeta = 0.7: the -3 dB bandwidth of kp / (J s^2 + (B + kd) s + kp) is about wn
    wn = 2 * math.pi * bandwidth_hz
    kp = J * wn**2 / k
    kd = (2 * 0.7 * wn * J - B) / k
    quantum = 1.0 / counts_per_rad
    noise = noise_rad * rng.standard_normal(n)
    axis = FrictionAxis(J=J, B=B, Fc=Fc, offset=offset, k=k, fs_hz=fs_hz)
    # Derivative of the measured position through a first-order 200 Hz low-pass, as drives do.
    alpha = math.exp(-2 * math.pi * 200.0 / fs_hz)
    u = np.empty(n)
    q_meas = np.empty(n)
    q_prev = 0.0
    dq_f = 0.0
    for i in range(n):
        q_m = quantum * round((axis.q + noise[i]) / quantum)
        dq_f = alpha * dq_f + (1 - alpha) * (q_m - q_prev) * fs_hz
        q_prev = q_m
        q_meas[i] = q_m
        u[i] = kp * (ref[i] - q_m) - kd * dq_f
        axis.step(u[i])
    return SimpleNamespace(
        time_s=np.arange(n) / fs_hz,
        u=u,
        q=q_meas,
        truth=dict(J=J, B=B, Fc=Fc, offset=offset, k=k),
        fs_hz=fs_hz,
    )


def axis_log(u, y, kind, *, fs_hz=1000.0):
    """A simulated rotary axis's log ``axis1`` of input u (V) and output y of kind ``kind``."""
    return AxisLog(
        name="axis1",
        u=np.asarray(u, dtype=float),
        y=np.asarray(y, dtype=float),
        output_kind=kind,
        linear=False,
        input_unit="V",
        fs_hz=fs_hz,
        t0_s=0.0,
        warnings=(),
        jitter=0.0,
    )


@pytest.fixture(scope="session")
def sim():
    """The simulators above and the log they are read through, as one namespace."""
    return SimpleNamespace(
        zoh_velocity=zoh_velocity,
        zoh_position=zoh_position,
        FrictionAxis=FrictionAxis,
        closed_loop_log=closed_loop_log,
        axis_log=axis_log,
    )
