"""A friction axis in a PD position loop, simulated independently of smcid's own kernels.

The plant ``J q'' = f - F(q')`` with a general friction curve per direction (Coulomb level,
viscous slope, Stribeck rise over vs with a Gaussian decay) and stiction: at rest the axis
stays there while the applied force is within the breakaway levels. It is integrated on 20
substeps a sample by the midpoint rule, a velocity that would cross zero inside a substep
stopping there (the next substep decides stick or breakaway). A PD loop (zeta 0.7) tracks a
band-limited random reference with reversals at every speed, on the quantized, noisy
position, its derivative through a 200 Hz first-order filter, and its output is held over
each sample. The force disturbance (not logged) is white, ``snr_db`` below the RMS drive
force: the equation error a real drive's current ripple and cogging make.
"""

import math
from types import SimpleNamespace

import numba
import numpy as np
import pytest
from scipy import signal

from smcid.identify._logs import AxisLog


@numba.njit(cache=False)
def _run(ref, drive, disturbance, noise, plant, loop, substeps):  # pragma: no cover (compiled)
    J, fv_pos, fv_neg, fc_pos, fc_neg, fs_pos, fs_neg, vs, offset, delay = plant
    kp, kd, quantum, fs_hz = loop
    n = ref.size
    h = 1.0 / (fs_hz * substeps)
    u = np.empty(n)
    measured = np.empty(n)
    q = v = dq_f = q_prev = 0.0
    alpha = math.exp(-2.0 * math.pi * 200.0 / fs_hz)
    lag = int(delay)
    for i in range(n):
        y = q + noise[i]
        if quantum > 0.0:
            y = quantum * np.round(y / quantum)
        measured[i] = y
        if i == 0:
            q_prev = y
        dq_f = alpha * dq_f + (1.0 - alpha) * (y - q_prev) * fs_hz
        q_prev = y
        u[i] = kp * (ref[i] - y) - kd * dq_f + drive[i]
        force = (u[i - lag] if i >= lag else 0.0) + disturbance[i]
        for _ in range(substeps):
            if v == 0.0:
                net = force - offset
                if -fs_neg <= net <= fs_pos:
                    continue
                d = 1.0 if net > 0.0 else -1.0
            else:
                d = 1.0 if v > 0.0 else -1.0
            a = (force - _friction(v, d, fv_pos, fv_neg, fc_pos, fc_neg, fs_pos, fs_neg, vs,
                                   offset)) / J  # fmt: skip
            vm = v + 0.5 * h * a
            if vm * d < 0.0:
                vm = 0.0
            am = (force - _friction(vm, d, fv_pos, fv_neg, fc_pos, fc_neg, fs_pos, fs_neg, vs,
                                    offset)) / J  # fmt: skip
            v_new = v + h * am
            if v_new * d <= 0.0:
                q += 0.5 * v * h
                v = 0.0
            else:
                q += 0.5 * (v + v_new) * h
                v = v_new
    return u, measured


@numba.njit(cache=False)
def _friction(v, d, fv_pos, fv_neg, fc_pos, fc_neg, fs_pos, fs_neg, vs, offset):
    shape = math.exp(-((v / vs) ** 2)) if vs > 0.0 else 0.0
    if d > 0.0:
        return offset + fv_pos * v + fc_pos + (fs_pos - fc_pos) * shape
    return offset + fv_neg * v - fc_neg - (fs_neg - fc_neg) * shape


#: The truths of the three families (rotary, per unit input: J kg m^2, N m, N m s/rad, rad/s).
TRUTHS = {
    "coulomb": dict(J=0.05, Fv_pos=0.5, Fv_neg=0.5, Fc_pos=1.0, Fc_neg=1.0, offset=0.2),
    "asymmetric": dict(J=0.05, Fv_pos=0.5, Fv_neg=0.65, Fc_pos=1.0, Fc_neg=1.2, offset=0.0),
    "stribeck": dict(
        J=0.05,
        Fv_pos=0.5,
        Fv_neg=0.65,
        Fc_pos=1.0,
        Fc_neg=1.2,
        Fs_pos=1.5,
        Fs_neg=1.8,
        vs=0.3,
        offset=0.0,
    ),
}


def friction_log(
    truth,
    *,
    seconds=40.0,
    fs_hz=1000.0,
    snr_db=30.0,
    quantum=1e-5,
    noise=2e-6,
    bandwidth_hz=8.0,
    reference_rad=1.0,
    reference_hz=0.6,
    delay_samples=0,
    open_loop_rms=None,
    seed=0,
    substeps=20,
):
    """Time, the logged u and position of ``truth`` (a dict of :data:`TRUTHS`' keys) in the
    PD loop, and the truth. With ``open_loop_rms`` the loop is open and u is band-limited
    noise of that RMS, its band ``reference_hz * 3`` (the reference's speeds)."""
    rng = np.random.default_rng(seed)
    n = int(seconds * fs_hz)
    sos = signal.butter(2, reference_hz, fs=fs_hz, output="sos")
    ref = signal.sosfiltfilt(sos, rng.standard_normal(n + 4000))[2000:-2000]
    ref *= reference_rad / np.std(ref)
    J = truth["J"]
    wn = 2.0 * math.pi * bandwidth_hz
    loop = np.array([J * wn**2, 2.0 * 0.7 * wn * J, quantum, fs_hz])
    drive = np.zeros(n)
    if open_loop_rms is not None:
        loop[:2] = 0.0
        sos_u = signal.butter(2, 3.0 * reference_hz, fs=fs_hz, output="sos")
        drive = signal.sosfiltfilt(sos_u, rng.standard_normal(n + 4000))[2000:-2000]
        drive *= open_loop_rms / np.std(drive)
    plant = np.array([
        J, truth["Fv_pos"], truth["Fv_neg"], truth["Fc_pos"], truth["Fc_neg"],
        truth.get("Fs_pos", truth["Fc_pos"]), truth.get("Fs_neg", truth["Fc_neg"]),
        truth.get("vs", 0.0), truth["offset"], float(delay_samples),
    ])  # fmt: skip
    zeros = np.zeros(n)
    quiet, _ = _run(ref, drive, zeros, zeros, plant, loop, substeps)
    sigma = float(np.std(quiet)) * 10.0 ** (-snr_db / 20.0)
    disturbance = sigma * rng.standard_normal(n)
    u, q = _run(ref, drive, disturbance, noise * rng.standard_normal(n), plant, loop, substeps)
    return SimpleNamespace(time_s=np.arange(n) / fs_hz, u=u, q=q, truth=dict(truth), fs_hz=fs_hz)


def as_log(run):
    """The simulated run as the log of a rotary axis ``axis1`` (input in V)."""
    return AxisLog(
        name="axis1", u=run.u, y=run.q, output_kind="position", linear=False, input_unit="V",
        fs_hz=run.fs_hz, t0_s=0.0, warnings=(), jitter=0.0,
    )  # fmt: skip


@pytest.fixture(scope="session")
def friction_sim():
    """The simulator, the truths and the log they are read through."""
    return SimpleNamespace(friction_log=friction_log, as_log=as_log, truths=TRUTHS)
