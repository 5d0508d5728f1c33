"""Simulated axis logs with known truth, shared by the identify tests.

Linear axes are simulated exactly (ZOH discretisation); Coulomb friction by fine-step integration
with exact exponential steps between events and stick when the force cannot break away.
Convention: u[n] is held over [n Ts, (n+1) Ts); q[n], v[n] are sampled at t = n Ts.
"""

import math
from types import SimpleNamespace

import numba
import numpy as np
import pytest
from scipy import signal

from smcid.identify._logs import AxisLog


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
            # A reversal inside the substep ends in stick when the drive cannot break away
            # (an O(h) error in the friction's timing); a frictionless axis just reverses.
            reverses = v_new * direction < 0.0
            v = 0.0 if reverses and abs(force) <= self.Fc else v_new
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


@numba.njit(cache=False)  # a cache would look conftest up by module name
def _simulate(
    u_ext, ref, noise, disturbance, plant, loop, delay, substeps
):  # pragma: no cover (compiled)
    """The kernel of :func:`simulate_axis` (see there); returns u, measured q, true q and v."""
    J, B, Fc, Fs, vs, offset, k, fs, lag_a = plant
    kp, kd, alpha, quantum, closed = loop
    n = u_ext.size
    h = 1.0 / (fs * substeps)
    a = math.exp(-B * h / J)
    tau = J / B
    u = np.empty(n)
    q_meas = np.empty(n)
    q_true = np.empty(n)
    v_true = np.empty(n)
    q = v = force = dq_f = 0.0
    q_prev = 0.0
    for i in range(n):
        q_true[i], v_true[i] = q, v
        y = q + noise[i]
        if quantum > 0.0:
            y = quantum * np.round(y / quantum)
        q_meas[i] = y
        if i == 0:
            q_prev = y
        if closed > 0.0:
            dq_f = alpha * dq_f + (1.0 - alpha) * (y - q_prev) * fs
            u[i] = kp * (ref[i] - y) - kd * dq_f + u_ext[i]
        else:
            u[i] = u_ext[i]
        q_prev = y
        applied = (k * u[i - delay] if i >= delay else 0.0) + disturbance[i]
        for _ in range(substeps):
            # An unmodelled first-order lag (a current loop) between u and the force.
            force = applied + lag_a * (force - applied) if lag_a > 0.0 else applied
            drive = force - offset
            if v == 0.0:
                if abs(drive) <= Fs:
                    continue
                direction = 1.0 if drive > 0.0 else -1.0
            else:
                direction = 1.0 if v > 0.0 else -1.0
            level = Fc if vs <= 0.0 else Fc + (Fs - Fc) * math.exp(-((v / vs) ** 2))
            vss = (drive - direction * level) / B
            v_new = vss + (v - vss) * a
            q += vss * h + (v - vss) * tau * (1.0 - a)
            # A reversal inside the substep ends in stick when the drive cannot break away
            # (an O(h) error in the friction's timing); a frictionless axis just reverses.
            reverses = v_new * direction < 0.0
            v = 0.0 if reverses and abs(drive) <= Fs else v_new
    return u, q_meas, q_true, v_true


def band_noise(n, band_hz, *, rms=1.0, fs_hz=1000.0, rng):
    """Band-limited Gaussian noise (4th-order Butterworth, zero phase) of the given RMS."""
    sos = signal.butter(4, band_hz, fs=fs_hz, output="sos")
    x = signal.sosfiltfilt(sos, rng.standard_normal(n + 2000))[1000:-1000]
    return x * (rms / np.std(x))


def simulate_axis(
    u_ext,
    *,
    J,
    B,
    Fc=0.0,
    Fs=None,
    vs=0.0,
    offset=0.0,
    k=1.0,
    fs_hz=1000.0,
    quantum=0.0,
    noise_rad=0.0,
    drive_noise=0.0,
    delay_samples=0,
    lag_hz=None,
    pd_bandwidth_hz=None,
    reference=None,
    substeps=20,
    seed=0,
):
    """One axis ``J v' + B v + F(v) + offset = k u`` driven by a held input, sampled at fs_hz.

    Parameters
    ----------
    u_ext : array
        Input added at the drive (open loop: the whole input), held over each sample.
    J, B, Fc, offset, k : float
        Plant (per unit input when k = 1); ``Fc`` the Coulomb level.
    Fs, vs : float
        Stribeck friction: static level Fs (default Fc) decaying to Fc over the velocity vs
        (``F = sign(v) (Fc + (Fs - Fc) exp(-(v/vs)^2))``); the axis sticks while |drive| <= Fs.
    quantum, noise_rad : float
        Encoder step and white measurement noise (rad) of the logged position.
    drive_noise : float
        RMS of a white force disturbance (force units) held over each sample, not logged.
    delay_samples : int
        Samples between u and the force (a drive delay the model does not know).
    lag_hz : float, optional
        Corner of a first-order lag between u and the force (an unmodelled pole).
    pd_bandwidth_hz : float, optional
        Close a PD loop (zeta 0.7) of this bandwidth on the measured position, tracking
        ``reference`` (rad; default 0), its derivative through a 200 Hz first-order filter.

    Between events the linear part is integrated exactly (ZOH steps of Ts/substeps); only the
    friction level is held over a substep. Returns time, u, the logged q, the true q and v.
    """
    rng = np.random.default_rng(seed)
    u_ext = np.asarray(u_ext, dtype=float)
    n = u_ext.size
    ref = np.zeros(n) if reference is None else np.asarray(reference, dtype=float)
    Fs = Fc if Fs is None else Fs
    lag_a = 0.0 if lag_hz is None else math.exp(-2 * math.pi * lag_hz / (fs_hz * substeps))
    kp = kd = 0.0
    if pd_bandwidth_hz is not None:
        wn = 2 * math.pi * pd_bandwidth_hz
        kp, kd = J * wn**2 / k, (2 * 0.7 * wn * J - B) / k
    alpha = math.exp(-2 * math.pi * 200.0 / fs_hz)
    plant = np.array([J, B, Fc, Fs, vs, offset, k, fs_hz, lag_a], dtype=float)
    loop = np.array([kp, kd, alpha, quantum, 1.0 if pd_bandwidth_hz else 0.0], dtype=float)
    noise = noise_rad * rng.standard_normal(n)
    disturbance = drive_noise * rng.standard_normal(n)
    u, q, q_true, v_true = _simulate(
        u_ext, ref, noise, disturbance, plant, loop, int(delay_samples), substeps
    )
    return SimpleNamespace(
        time_s=np.arange(n) / fs_hz,
        u=u,
        q=q,
        q_true=q_true,
        v_true=v_true,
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
        simulate_axis=simulate_axis,
        band_noise=band_noise,
    )


# ---- two-mass axes (smcid.identify._twomass_sim) -----------------------------------------------
def difference_noise(q_moved, snr_db):
    """White encoder noise (rad) whose first difference stands ``snr_db`` below the RMS of the
    first difference of ``q_moved``, the position the test signal moves: the SNR of the
    velocity the compression works on."""
    dq = np.diff(q_moved)
    return float(np.std(dq) / (math.sqrt(2.0) * 10 ** (snr_db / 20)))


def two_mass_tsp_logs(axis, excitation, *, snr_db, seeds, quantize=True):
    """Motor-encoder logs of ``excitation`` played open loop on a two-mass axis.

    White noise ``snr_db`` below the signal (:func:`difference_noise`, over the measured
    periods) and, with ``quantize``, an encoder step of that noise's standard deviation (the
    quantization then adds 1/12 of its variance). Returns the logs and the noise std (rad).
    """
    from smcid.identify._twomass_sim import simulate_two_mass

    u = excitation.waveform()
    clean = simulate_two_mass(axis, u, fs_hz=excitation.fs_hz)
    sigma = difference_noise(clean.q_motor[0, excitation.warmup * excitation.n_samples :], snr_db)
    runs = simulate_two_mass(
        axis, u, fs_hz=excitation.fs_hz, noise_std=sigma,
        encoder_step=sigma if quantize else 0.0, seeds=seeds,
    )  # fmt: skip
    return [axis_log(u, q, "position", fs_hz=excitation.fs_hz) for q in runs.q_meas], sigma


def two_mass_protocol_logs(axis, protocol, *, kp, kd, snr_db, seeds, quantize=True):
    """Motor-encoder logs of the reciprocating protocol under a PD loop on the motor encoder
    (derivative through a 200 Hz first-order filter), with noise as
    :func:`two_mass_tsp_logs` takes it relative to the position the test signal moves (a run
    with the signal less one without). Returns the logs, the noise std (rad) and the clean run."""
    from smcid.identify._twomass_sim import simulate_two_mass

    q_ref, dq_ref = protocol.reference()
    loop = dict(fs_hz=protocol.fs_hz, kp=kp, kd=kd, derivative_cutoff_hz=200.0, q_ref=q_ref,
                dq_ref=dq_ref)  # fmt: skip
    with_signal = simulate_two_mass(axis, protocol.waveform(), **loop)
    without = simulate_two_mass(axis, np.zeros(protocol.total_samples), **loop)
    moved = (with_signal.q_motor - without.q_motor)[0]
    sigma = difference_noise(moved[protocol.in_window()], snr_db)
    step = sigma if quantize else 0.0
    runs = simulate_two_mass(
        axis, protocol.waveform(), **loop, noise_std=sigma, encoder_step=step, seeds=seeds
    )
    pairs = zip(runs.u, runs.q_meas, strict=True)
    logs = [axis_log(u, q, "position", fs_hz=protocol.fs_hz) for u, q in pairs]
    return logs, sigma, with_signal


@pytest.fixture(scope="session")
def flex():
    """The two-mass log makers above, as one namespace."""
    return SimpleNamespace(
        tsp_logs=two_mass_tsp_logs,
        protocol_logs=two_mass_protocol_logs,
        difference_noise=difference_noise,
    )
