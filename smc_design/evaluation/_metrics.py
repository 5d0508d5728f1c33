"""Per-run validation metrics (docs/method.md §10): tracking error, reaching time, chattering,
existence.

Every signal function works on arrays with time on the last axis, one row per axis, and
returns one value per row. Definitions (all stated once here, quoted by the report):

* **Tracking error** ``e = q - q_d`` per axis (rad, or m for the prismatic axis 3) over the
  whole run; end-effector error is the Euclidean distance between the forward kinematics of
  ``q`` and of ``q_d`` (x, y, z only; the tool angle is not a distance), reported in mm.
* **Sliding variable** ``s = c·e + de/dt`` with the slope ``c`` of the gain design, for every
  controller (PD and computed torque too), so all runs are measured by the same yardstick.
* **Reaching time**: the time from which ``|s| <= eps`` holds for the rest of the run (the
  last entry into the band, so a later excursion counts); ``None`` if ``|s| > eps`` at the end.
  For a run that starts on the trajectory and never leaves the band it is the start time.
* **Chattering**, computed over a steady window (by default the last 30 % of the run):
  ``tv_rate`` = Σ|u[k+1] − u[k]| / T with T = (n − 1)·Ts (V/s); ``sign_changes_per_s`` =
  sign changes of u minus its zero-phase low-passed value (2nd-order Butterworth at 10 Hz,
  well above the content of a 1–2 s move), counted with a ±1 mV hysteresis so that rounding
  noise of a constant input is not counted; ``hf_energy_ratio`` = share of the power of the
  mean-removed, Hann-windowed u that lies in 50–500 Hz.
* **Existence violation fraction**: among the samples with ``|s[k]|`` outside the band the law
  claims (the sampled-data band by default), the share with ``|s[k+1]| >= |s[k]|`` (the
  discrete existence condition fails); 0 when no sample lies outside the band.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.evaluation._lowpass import hann_periodic, zero_phase_lowpass
from smcid.smc_design.plant._kinematics import forward_kinematics
from smcid.smc_design.plant._params import AXIS_NAMES, ScaraParams, load_scara_params

STEADY_FRACTION = 0.3
SIGN_CHANGE_HIGHPASS_HZ = 10.0
SIGN_CHANGE_HYSTERESIS_V = 1e-3
HF_BAND_HZ = (50.0, 500.0)


def _rows(x: Any, name: str) -> np.ndarray:
    """Return ``x`` as a float array of shape (n_rows, n_t) (a copy-free view when possible)."""
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 1:
        arr = arr[np.newaxis, :]
    if arr.ndim != 2 or arr.shape[-1] < 2:
        raise DataError(f"{name} must have shape (n_axes, n_t) with n_t >= 2, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DataError(f"{name} contains non-finite values")
    return arr


def _positive(value: float, name: str) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise DataError(f"{name}={value} must be a finite positive number")
    return value


def total_variation_rate(u: Any, ts_s: float) -> np.ndarray:
    """Total variation of ``u`` per second, Σ|u[k+1] − u[k]| / ((n − 1)·Ts).

    Parameters
    ----------
    u : array_like, shape (n_axes, n_t) or (n_t,)
        Control input in V (any unit; the result is that unit per second).
    ts_s : float
        Sample period in s.

    Returns
    -------
    numpy.ndarray, shape (n_axes,)
        TV rate in V/s. A square wave of amplitude A and frequency f gives 4·A·f.
    """
    u = _rows(u, "u")
    ts_s = _positive(ts_s, "ts_s")
    duration = (u.shape[-1] - 1) * ts_s
    return np.sum(np.abs(np.diff(u, axis=-1)), axis=-1) / duration


def sign_changes_per_s(
    u: Any,
    ts_s: float,
    *,
    highpass_hz: float | None = SIGN_CHANGE_HIGHPASS_HZ,
    hysteresis: float = SIGN_CHANGE_HYSTERESIS_V,
) -> np.ndarray:
    """Sign changes of ``u`` (or of ``u`` minus its low-passed value) per second.

    Parameters
    ----------
    u : array_like, shape (n_axes, n_t) or (n_t,)
        Control input in V.
    ts_s : float
        Sample period in s.
    highpass_hz : float or None
        Cut-off in Hz of the zero-phase 2nd-order Butterworth low-pass whose output is
        subtracted from ``u`` first, so a constant or slowly varying input (gravity
        compensation, the move's feed-forward) does not hide chattering. ``None`` counts
        the sign changes of ``u`` itself.
    hysteresis : float
        A sign change counts only when the signal goes from above ``+hysteresis`` to below
        ``-hysteresis`` or back (in V); samples in between keep the previous sign.

    Returns
    -------
    numpy.ndarray, shape (n_axes,)
        Sign changes per second, over T = (n − 1)·Ts. A sinusoid of frequency f gives ≈ 2·f.
    """
    u = _rows(u, "u")
    ts_s = _positive(ts_s, "ts_s")
    if hysteresis < 0 or not np.isfinite(hysteresis):
        raise DataError(f"hysteresis={hysteresis} must be finite and >= 0")
    x = u
    if highpass_hz is not None:
        fs_hz = 1.0 / ts_s
        highpass_hz = _positive(highpass_hz, "highpass_hz")
        if highpass_hz >= fs_hz / 2:
            raise DataError(f"highpass_hz={highpass_hz} must be < fs/2 = {fs_hz / 2}")
        # scipy's sosfiltfilt pads 3·(2·sections + 1) samples: 9 for the one section
        padlen = min(u.shape[-1] - 1, 9)
        x = u - zero_phase_lowpass(u, highpass_hz, fs_hz, padlen)
    duration = (u.shape[-1] - 1) * ts_s
    counts = np.empty(x.shape[0])
    for row, xi in enumerate(x):
        beyond = np.sign(xi[np.abs(xi) > hysteresis])
        counts[row] = np.count_nonzero(beyond[1:] != beyond[:-1])
    return counts / duration


def hf_energy_ratio(
    u: Any, fs_hz: float, *, band_hz: tuple[float, float] = HF_BAND_HZ
) -> np.ndarray:
    """Share of the power of ``u`` (mean removed) that lies in a frequency band.

    Parameters
    ----------
    u : array_like, shape (n_axes, n_t) or (n_t,)
        Control input in V.
    fs_hz : float
        Sample rate in Hz.
    band_hz : (float, float)
        Band edges in Hz, inclusive. Bins above fs/2 do not exist, so (50, 500) at 1 kHz
        means "50 Hz up to Nyquist".

    Returns
    -------
    numpy.ndarray, shape (n_axes,)
        Ratio in [0, 1]; 0 for a constant input. The spectrum is that of the mean-removed
        signal times a periodic Hann window (so the edges of the window do not leak
        low-frequency power into the band); DC is excluded from both sums.
    """
    u = _rows(u, "u")
    fs_hz = _positive(fs_hz, "fs_hz")
    low, high = (float(b) for b in band_hz)
    if not (0.0 <= low < high):
        raise DataError(f"band_hz={band_hz} must satisfy 0 <= low < high")
    n = u.shape[-1]
    window = hann_periodic(n)
    spectrum = np.fft.rfft((u - u.mean(axis=-1, keepdims=True)) * window, axis=-1)
    power = np.abs(spectrum[:, 1:]) ** 2
    freq = np.fft.rfftfreq(n, d=1.0 / fs_hz)[1:]
    in_band = (freq >= low) & (freq <= high)
    total = power.sum(axis=-1)
    band = power[:, in_band].sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(total > 0.0, band / np.where(total > 0.0, total, 1.0), 0.0)
    return ratio


def sliding_variable(e: Any, de: Any, c: Any) -> np.ndarray:
    """Sliding variable ``s = c·e + de/dt`` per axis.

    Parameters
    ----------
    e, de : array_like, shape (n_axes, n_t)
        Tracking error (rad or m) and its rate (rad/s or m/s), ``e = q - q_d``.
    c : array_like, shape (n_axes,)
        Slopes of the switching lines in 1/s.

    Returns
    -------
    numpy.ndarray, shape (n_axes, n_t)
        ``s`` in rad/s (m/s for a linear axis).
    """
    e = _rows(e, "e")
    de = _rows(de, "de")
    c = np.asarray(c, dtype=float).reshape(-1, 1)
    if e.shape != de.shape or c.shape[0] != e.shape[0]:
        raise DataError(f"e {e.shape}, de {de.shape} and c ({c.shape[0]},) do not match")
    return c * e + de


def reaching_time(s: Any, t_s: Any, eps: Any) -> list[float | None]:
    """Time from which ``|s| <= eps`` holds until the end of the run, per axis.

    Parameters
    ----------
    s : array_like, shape (n_axes, n_t)
        Sliding variable in rad/s (m/s).
    t_s : array_like, shape (n_t,)
        Sample times in s.
    eps : array_like, shape (n_axes,)
        Band half-widths in the unit of ``s`` (the hierarchy threshold ε).

    Returns
    -------
    list of float or None
        The first sample time after the last sample outside the band; ``t_s[0]`` if the
        run never leaves the band; ``None`` if it ends outside it. For
        ``s = s0·exp(−λt)`` this is ln(s0/ε)/λ rounded up to the next sample.
    """
    s = _rows(s, "s")
    t = np.asarray(t_s, dtype=float)
    eps = np.broadcast_to(np.asarray(eps, dtype=float), (s.shape[0],))
    if t.shape != (s.shape[-1],):
        raise DataError(f"t_s has shape {t.shape}, expected ({s.shape[-1]},)")
    times: list[float | None] = []
    for si, ei in zip(s, eps, strict=True):
        outside = np.flatnonzero(np.abs(si) > ei)
        if outside.size == 0:
            times.append(float(t[0]))
        elif outside[-1] == si.size - 1:
            times.append(None)
        else:
            times.append(float(t[outside[-1] + 1]))
    return times


def existence_violation_fraction(s: Any, band: Any) -> np.ndarray:
    """Share of samples outside the band where the discrete existence condition fails.

    Parameters
    ----------
    s : array_like, shape (n_axes, n_t)
        Sliding variable at the controller's samples, rad/s (m/s).
    band : array_like, shape (n_axes,)
        Half-width of the sampled-data sliding band, same unit as ``s``.

    Returns
    -------
    numpy.ndarray, shape (n_axes,)
        Among samples k < n − 1 with ``|s[k]| > band``, the fraction with
        ``|s[k+1]| >= |s[k]|``; 0 where no sample lies outside the band.
    """
    s = _rows(s, "s")
    band = np.broadcast_to(np.asarray(band, dtype=float), (s.shape[0],)).reshape(-1, 1)
    a = np.abs(s)
    outside = a[:, :-1] > band
    fails = outside & (a[:, 1:] >= a[:, :-1])
    n_out = outside.sum(axis=-1)
    return np.where(n_out > 0, fails.sum(axis=-1) / np.maximum(n_out, 1), 0.0)


def steady_window(t_s: Any, *, steady_window_s: float | None = None) -> slice:
    """Index slice of the steady window: the last ``steady_window_s`` seconds of the run.

    Parameters
    ----------
    t_s : array_like, shape (n_t,)
        Sample times in s.
    steady_window_s : float or None
        Window length in s; ``None`` takes the last 30 % of the run.

    Returns
    -------
    slice
        At least the last two samples.
    """
    t = np.asarray(t_s, dtype=float)
    duration = t[-1] - t[0]
    length = STEADY_FRACTION * duration if steady_window_s is None else steady_window_s
    length = float(length)
    if not np.isfinite(length) or length <= 0.0 or length > duration:
        raise DataError(f"steady_window_s={steady_window_s} must be in (0, {duration}] s")
    start = int(np.searchsorted(t, t[-1] - length - 1e-12 * max(1.0, abs(t[-1]))))
    return slice(min(start, t.size - 2), None)


@dataclass(frozen=True)
class RunMetrics:
    """Metrics of one closed-loop run (definitions in the module docstring).

    Per-axis tuples are in axis order; errors in rad (m for a linear axis), TV rate in V/s,
    rates in 1/s, times in s. The end-effector figures are None for a plant without
    kinematics.
    """

    ee_max_error_mm: float | None
    ee_rms_error_mm: float | None
    max_error: tuple[float, ...]
    rms_error: tuple[float, ...]
    tv_rate: tuple[float, ...]
    sign_changes_per_s: tuple[float, ...]
    hf_energy_ratio: tuple[float, ...]
    existence_violation_fraction: tuple[float | None, ...]
    reaching_time_s: tuple[float | None, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict with the validation.json metric keys."""
        return {
            "ee_max_error_mm": self.ee_max_error_mm,
            "ee_rms_error_mm": self.ee_rms_error_mm,
            "max_error": list(self.max_error),
            "rms_error": list(self.rms_error),
            "tv_rate": list(self.tv_rate),
            "sign_changes_per_s": list(self.sign_changes_per_s),
            "hf_energy_ratio": list(self.hf_energy_ratio),
            "existence_violation_fraction": list(self.existence_violation_fraction),
            "reaching_time_s": list(self.reaching_time_s),
        }


def end_effector_error_m(params: ScaraParams, q: Any, qd: Any) -> np.ndarray:
    """Distance between the tool positions of ``q`` and ``q_d`` at every sample.

    Parameters
    ----------
    params : ScaraParams
        Robot parameters for the forward kinematics.
    q, qd : array_like, shape (4, n_t)
        Actual and desired joint positions (rad, rad, m, rad).

    Returns
    -------
    numpy.ndarray, shape (n_t,)
        Euclidean x–y–z distance in m (the tool angle is not part of it).
    """
    actual = forward_kinematics(params, np.asarray(q, dtype=float))
    desired = forward_kinematics(params, np.asarray(qd, dtype=float))
    return np.sqrt(
        (np.asarray(actual.x_m) - desired.x_m) ** 2
        + (np.asarray(actual.y_m) - desired.y_m) ** 2
        + (np.asarray(actual.z_m) - desired.z_m) ** 2
    )


def run_metrics(
    result: Any,
    *,
    gains: GainDesign | None = None,
    params: ScaraParams | None = None,
    steady_window_s: float | None = None,
    band: Sequence[float] | None = None,
) -> RunMetrics:
    """Every metric (docs/method.md §10) of one closed-loop run of the SCARA robot.

    Parameters
    ----------
    result : SimulationResult
        The run: ``t_s`` (n,) in s at the controller's samples; ``q``, ``dq``, ``u``, ``qd``,
        ``dqd`` of shape (4, n) in rad, rad/s (m, m/s on axis 3) and V.
    gains : GainDesign, optional
        Supplies c (for s), ε (reaching time) and the sampled-data band (existence check) per
        axis: one per robot axis, or some axes named ``axis1`` .. ``axis4`` (the others held;
        their sliding metrics are None). Without it those metrics are None.
    params : ScaraParams, optional
        Robot geometry for the end-effector error (default: the project's parameter file).
    steady_window_s : float, optional
        Length of the chattering window at the end of the run, s (default: last 30 %).
    band : sequence of float, optional
        Per axis, the band of ``|s|`` outside which the discrete existence condition is checked
        (rad/s or m/s); default the gains' ``sampled_band``. A law claims its own band (see
        :func:`smcid.smc_design.control._smc.claimed_band`).

    Returns
    -------
    RunMetrics
    """
    if params is None:
        params = load_scara_params()
    rows = None
    if gains is not None and len(gains.axes) != _rows(result.q, "q").shape[0]:
        if not all(name in AXIS_NAMES for name in gains.names):
            raise DataError(f"gains have {len(gains.axes)} axes, the run has {len(AXIS_NAMES)}")
        rows = [AXIS_NAMES.index(name) for name in gains.names]
    ee = end_effector_error_m(params, result.q, result.qd)
    return joint_metrics(
        result, gains=gains, steady_window_s=steady_window_s, ee_error_m=ee, rows=rows, band=band
    )


def joint_metrics(
    result: Any,
    *,
    gains: GainDesign | None = None,
    steady_window_s: float | None = None,
    ee_error_m: Any = None,
    rows: Sequence[int] | None = None,
    band: Sequence[float] | None = None,
) -> RunMetrics:
    """The metrics of one run of any axes; the end-effector figures from ``ee_error_m``.

    Parameters
    ----------
    result : run
        ``t_s`` (n,) in s; ``q``, ``dq``, ``u``, ``qd``, ``dqd`` of shape (n_axes, n).
    gains : GainDesign, optional
        c, ε and the sampled band of the axes at ``rows`` (default: one per axis, in order).
    steady_window_s : float, optional
        The chattering window at the end of the run, s (default: last 30 %).
    ee_error_m : array (n,), optional
        End-effector error per sample, m; None (a plant without kinematics): the end-effector
        metrics are None.
    rows : sequence of int, optional
        The run's axis of each gains axis.
    band : sequence of float, optional
        Per gains axis, the band of ``|s|`` outside which the discrete existence condition is
        checked (rad/s or m/s); default the gains' ``sampled_band`` (a law claims its own, see
        :func:`smcid.smc_design.control._smc.claimed_band`).
    """
    t = np.asarray(result.t_s, dtype=float)
    q, qd = _rows(result.q, "q"), _rows(result.qd, "qd")
    e = q - qd
    ts_s = float(np.median(np.diff(t)))
    window = steady_window(t, steady_window_s=steady_window_s)
    u = _rows(result.u, "u")[:, window]
    n_axes = q.shape[0]
    reach: list[float | None] = [None] * n_axes
    violation: list[float | None] = [None] * n_axes
    if gains is not None:
        rows = list(range(n_axes)) if rows is None else list(rows)
        if len(gains.axes) != len(rows):
            raise DataError(f"gains have {len(gains.axes)} axes, the run has {n_axes}")
        de = _rows(result.dq, "dq") - _rows(result.dqd, "dqd")
        s = sliding_variable(e[rows], de[rows], [a.c for a in gains.axes])
        times = reaching_time(s, t, [a.eps for a in gains.axes])
        claimed = [a.sampled_band for a in gains.axes] if band is None else list(band)
        shares = existence_violation_fraction(s, claimed)
        for row, time, share in zip(rows, times, shares, strict=True):
            reach[row], violation[row] = time, float(share)
    ee = None if ee_error_m is None else np.asarray(ee_error_m, dtype=float)
    return RunMetrics(
        ee_max_error_mm=None if ee is None else 1e3 * float(np.max(ee)),
        ee_rms_error_mm=None if ee is None else 1e3 * float(np.sqrt(np.mean(ee**2))),
        max_error=_floats(np.max(np.abs(e), axis=-1)),
        rms_error=_floats(np.sqrt(np.mean(e**2, axis=-1))),
        tv_rate=_floats(total_variation_rate(u, ts_s)),
        sign_changes_per_s=_floats(sign_changes_per_s(u, ts_s)),
        hf_energy_ratio=_floats(hf_energy_ratio(u, 1.0 / ts_s)),
        existence_violation_fraction=tuple(violation),
        reaching_time_s=tuple(reach),
    )


def _floats(values: Sequence[Any]) -> tuple[float, ...]:
    return tuple(float(v) for v in values)
