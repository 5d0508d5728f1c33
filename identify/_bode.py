"""Empirical frequency response of a log, and its Bode plot against identified models.

The empirical response is the compressed response for a log of a known periodic excitation, or
an H1 estimate ``G = P_uy / P_uu`` (Welch averages, ``scipy.signal.csd``/``welch``) with its
coherence for any other log. The output is the measured velocity, or for position logs the
first difference ``(q[n] - q[n-1]) / Ts``; models are evaluated with the exact ZOH response of
the same quantity (:func:`smcid.identify._fit.zoh_response`), so the comparison holds up to Nyquist.

Standard deviations: from the period-to-period scatter (compression), or the usual H1 random
error ``std|G| / |G| = sqrt((1 - γ²) / (2 γ² n_d))`` for ``n_d`` averaged segments.

In a closed-loop log H1 is biased wherever output noise, not the reference, drives the input:
there it approaches minus the inverse of the controller, with high coherence. The plot title says
so; the identified model (IDIM) does not depend on H1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from scipy import signal as sps

from smcid._common.errors import DataError
from smcid._common.jsonio import Fields
from smcid.sigcomp._compress import compress
from smcid.sigcomp._protocol import ReciprocatingProtocol
from smcid.sigcomp._signals import ExcitationSignal

from ._fit import zoh_response
from ._logs import AxisLog
from ._model import AxisModel
from ._tsp import ENERGY_FLOOR_DB, INPUT_TOLERANCE, match_signal, response_signal
from ._twomass import TwoMassFit, two_mass_from_fields, two_mass_response

#: Bins with a coherence below this are drawn as unreliable.
COHERENCE_MIN = 0.9
#: Width of a new Bode figure, inches: the report's text column at 100 dpi.
FIGURE_WIDTH_IN = 9.6
#: Okabe–Ito colours (distinguishable under colour-vision deficiencies) and greys.
COLORS = {
    "measured": "#0072B2",
    "masked": "0.72",
    "model": "#D55E00",
    "reference": "#000000",
    "alternative": "#009E73",
    "nyquist": "0.9",
}


@dataclass(frozen=True)
class EmpiricalResponse:
    """A measured frequency response with its uncertainty.

    Attributes
    ----------
    frequency_hz : numpy.ndarray
        Frequencies, Hz (0 Hz and fs/2 excluded).
    response : numpy.ndarray
        Complex response, output units (rad/s or m/s) per input unit.
    std : numpy.ndarray or None
        ``sqrt(E|G_hat - G|^2)`` per frequency, same unit.
    coherence : numpy.ndarray or None
        Ordinary coherence (0..1).
    mask : numpy.ndarray
        True where the estimate is reliable (coherence >= the threshold).
    kind : str
        ``"velocity"`` or ``"position-difference"`` (what the output is, see the module notes).
    source : str
        ``"compression"`` or ``"h1"``.
    fs_hz : float or None
        Sampling rate, Hz; None for a response of unknown sampling (models are then evaluated
        in continuous time).
    unit : str
        Unit of ``response``, e.g. ``"(rad/s)/V"``; empty when unknown (a bare FRD).
    """

    frequency_hz: np.ndarray
    response: np.ndarray
    std: np.ndarray | None
    coherence: np.ndarray | None
    mask: np.ndarray
    kind: str
    source: str
    fs_hz: float | None
    unit: str = ""

    def frd(self, masked: bool = False) -> control.FrequencyResponseData:
        """python-control FRD (omega in rad/s); reliable bins only unless ``masked``."""
        keep = np.ones_like(self.mask) if masked else self.mask
        return control.FrequencyResponseData(
            self.response[keep], 2.0 * np.pi * self.frequency_hz[keep]
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (real and imaginary parts apart)."""

        def floats(x: np.ndarray | None) -> list[float] | None:
            return None if x is None else [float(v) for v in x]

        return {
            "source": self.source,
            "kind": self.kind,
            "fs_hz": self.fs_hz,
            "frequency_hz": floats(self.frequency_hz),
            "response_re": floats(self.response.real),
            "response_im": floats(self.response.imag),
            "std": floats(self.std),
            "coherence": floats(self.coherence),
            "mask": [bool(m) for m in self.mask],
            "unit": self.unit,
        }


@dataclass(frozen=True)
class BodePlot:
    """Handle of a drawn Bode plot: the figure, the magnitude and phase axes, the lines, and
    where the measured response came from (``"compression"`` or ``"h1"``)."""

    figure: Figure
    magnitude_axes: Axes
    phase_axes: Axes
    lines: dict[str, Any]
    source: str = ""


def empirical_response(
    log: AxisLog,
    *,
    excitation: ExcitationSignal | ReciprocatingProtocol | None = None,
    coherence_min: float = COHERENCE_MIN,
    segment_samples: int | None = None,
) -> EmpiricalResponse:
    """Measured frequency response of one axis.

    Parameters
    ----------
    log : AxisLog
        Validated log (velocity or position output).
    excitation : ExcitationSignal or ReciprocatingProtocol, optional
        The periodic signal played; when the log holds it, the compressed response is used
        (for a reciprocating protocol, the indirect closed-loop response).
    coherence_min : float
        Coherence below which a bin is marked unreliable.
    segment_samples : int, optional
        Welch segment length for the H1 estimate (default: about 1/8 of the log, a power of 2,
        at most 8192).
    """
    if not 0.0 <= coherence_min <= 1.0:
        raise DataError(f"coherence_min={coherence_min} must be in [0, 1]")
    if isinstance(excitation, ReciprocatingProtocol):
        return _closed_loop_response(log, excitation)
    kind = "velocity" if log.output_kind == "velocity" else "position-difference"
    unit = response_unit(log)
    if excitation is not None and abs(log.fs_hz - excitation.fs_hz) <= 1e-6 * excitation.fs_hz:
        match = match_signal(log.u, excitation)
        if match.fits:
            segment = slice(match.start, match.start + excitation.total_samples)
            y = response_signal(log, segment)
            ideal = match.input_error <= INPUT_TOLERANCE
            comp = compress(
                y,
                excitation,
                measured_input=None if ideal else log.u[segment],
                noise_model="per-bin",
                coherence_min=0.0,
                energy_floor_db=ENERGY_FLOOR_DB,
            )
            keep = (comp.frequency_hz > 0) & (comp.frequency_hz < 0.5 * log.fs_hz)
            coherence = None if comp.coherence is None else comp.coherence[keep]
            mask = np.ones(np.count_nonzero(keep), dtype=bool)
            if coherence is not None:
                mask &= coherence >= coherence_min
            return EmpiricalResponse(
                frequency_hz=comp.frequency_hz[keep],
                response=comp.frequency_response[keep],
                std=None
                if comp.frequency_response_std is None
                else comp.frequency_response_std[keep],
                coherence=coherence,
                mask=mask,
                kind=kind,
                source="compression",
                fs_hz=log.fs_hz,
                unit=unit,
            )
    return _h1(log, kind, coherence_min, segment_samples, unit)


def _closed_loop_response(log: AxisLog, protocol: ReciprocatingProtocol) -> EmpiricalResponse:
    """The indirect response of a reciprocating-protocol log (see ``_closed_loop``)."""
    from ._closed_loop import measure_closed_loop

    measured = measure_closed_loop(log, protocol)
    f, g, std = measured.bins()
    return EmpiricalResponse(
        frequency_hz=f,
        response=g,
        std=std,
        coherence=None,
        mask=np.isfinite(std),
        kind=measured.kind,
        source="closed-loop compression",
        fs_hz=log.fs_hz,
        unit=response_unit(log),
    )


def response_unit(log: AxisLog) -> str:
    """Unit of the velocity response of ``log``'s axis per input unit, e.g. ``"(rad/s)/V"``."""
    return f"({'m' if log.linear else 'rad'}/s)/{log.input_unit}"


def _h1(log: AxisLog, kind: str, coherence_min: float, segment_samples: int | None, unit: str):
    n = log.n_samples
    nperseg = segment_samples or min(8192, 2 ** max(int(math.log2(max(n // 8, 16))), 4))
    if not 16 <= nperseg <= n:
        raise DataError(f"segment_samples={nperseg} must be in [16, {n}] (the log length)")
    y = response_signal(log, slice(0, n))
    fs = log.fs_hz
    _, p_uu = sps.welch(log.u, fs=fs, nperseg=nperseg)
    _, p_yy = sps.welch(y, fs=fs, nperseg=nperseg)
    f, p_uy = sps.csd(log.u, y, fs=fs, nperseg=nperseg)
    keep = (f > 0) & (f < 0.5 * fs) & (p_uu > 0)
    g = p_uy[keep] / p_uu[keep]
    coherence = np.abs(p_uy[keep]) ** 2 / (p_uu[keep] * p_yy[keep])
    coherence = np.clip(np.nan_to_num(coherence), 0.0, 1.0)
    segments = max(1, 2 * (n // nperseg) - 1)  # Hann, 50 % overlap
    rel = np.sqrt((1.0 - coherence) / (2.0 * np.maximum(coherence, 1e-12) * segments))
    return EmpiricalResponse(
        frequency_hz=f[keep],
        response=g,
        std=np.abs(g) * rel * math.sqrt(2.0),
        coherence=coherence,
        mask=coherence >= coherence_min,
        kind=kind,
        source="h1",
        fs_hz=fs,
        unit=unit,
    )


def model_response(
    model: AxisModel, frequency_hz: np.ndarray, *, fs_hz: float | None, kind: str = "velocity"
) -> np.ndarray:
    """Response of an identified axis (with its delay) at ``frequency_hz`` (Hz).

    ZOH-exact for a sampling rate ``fs_hz`` (Hz) and output ``kind``; continuous-time velocity
    response when ``fs_hz`` is None. A model of ``input_timing="sample"`` takes the force k u[n]
    at t_n, half a sample before the middle of the held interval: its response is the held
    one advanced by Ts/2. A flexible axis (``model.flexible``) answers with its two-mass
    response.
    """
    if model.flexible is not None:
        if fs_hz is None:
            return model.flexible.frequency_response(frequency_hz)
        return model.flexible.response(frequency_hz, fs_hz=fs_hz, kind=kind)
    if fs_hz is None:
        return model.frequency_response(frequency_hz)
    advance_s = 0.5 / fs_hz if model.input_timing == "sample" else 0.0
    return zoh_response(
        frequency_hz,
        J=model.J,
        B=model.B,
        fs_hz=fs_hz,
        k=model.k,
        delay_s=model.delay_s - advance_s,
        kind=kind,
    )


def plot_bode(
    frd: EmpiricalResponse | control.FrequencyResponseData,
    model: AxisModel | None = None,
    *,
    reference: AxisModel | None = None,
    reference_label: str = "truth",
    ax: tuple[Axes, Axes] | None = None,
    band_sigma: float = 2.0,
) -> BodePlot:
    """Draw a measured response against the fitted model (and a reference, e.g. the truth).

    The magnitude is in dB relative to 1 of the response's unit (``frd.unit``, e.g.
    (rad/s)/V); the legend gives J and B with their units. For a sampled response the band
    from fs/4 to fs/2 is shaded. The model is the exact sampled (ZOH) response: its phase is
    the continuous-time lag plus the delay of the hold and, for position logs, of the
    backward difference (half a sample each, 90° at fs/4 for both), and near fs/2 aliasing
    folds it back to a multiple of 180°, since every sampled response is real at fs/2.

    Parameters
    ----------
    frd : EmpiricalResponse or control.FrequencyResponseData
        Measured response (an FRD has no uncertainty and counts as velocity output).
    model, reference : AxisModel, optional
        Identified and reference axis models, evaluated ZOH-exactly at the measured frequencies.
    reference_label : str
        Legend name of ``reference`` (``"truth"`` for a simulation's true parameters).
    ax : (Axes, Axes), optional
        Magnitude and phase axes; a new figure with both is made when None (its legend then
        goes below the panels).
    band_sigma : float
        Width of the uncertainty band in standard deviations.

    Returns
    -------
    BodePlot
    """
    emp = _as_empirical(frd)
    own_figure = ax is None
    if ax is None:
        figure = Figure(figsize=(FIGURE_WIDTH_IN, 6.4), layout="constrained")
        mag_ax, phase_ax = figure.subplots(2, 1, sharex=True)
    else:
        mag_ax, phase_ax = ax
        figure = mag_ax.figure
    f, g = emp.frequency_hz, emp.response
    lines: dict[str, Any] = {}
    good, bad = emp.mask, ~emp.mask
    curves = {
        key: model_response(axis_model, f, fs_hz=emp.fs_hz, kind=emp.kind)
        for key, axis_model in (("model", model), ("reference", reference))
        if axis_model is not None
    }
    alternative = None if model is None else alternative_fit(model, f, emp.fs_hz, emp.kind)
    mag_db = 20.0 * np.log10(np.maximum(np.abs(g), 1e-300))
    phase_deg = _measured_phase_deg(g, good, curves.get("model"))
    measured = COLORS["measured"]
    label = f"measured ({emp.source})"
    lines["measured"] = mag_ax.semilogx(
        f[good], mag_db[good], ".", ms=2.5, color=measured, label=label
    )
    phase_ax.semilogx(f[good], phase_deg[good], ".", ms=2.5, color=measured)
    if np.any(bad):
        text = "low coherence" if emp.coherence is None else f"coherence < {COHERENCE_MIN:g}"
        lines["masked"] = mag_ax.semilogx(
            f[bad], mag_db[bad], ".", ms=2, color=COLORS["masked"], label=text
        )
        phase_ax.semilogx(f[bad], phase_deg[bad], ".", ms=2, color=COLORS["masked"])
    if emp.std is not None:
        mag = np.abs(g)
        lo = 20.0 * np.log10(np.maximum(mag - band_sigma * emp.std, 1e-3 * mag))
        hi = 20.0 * np.log10(mag + band_sigma * emp.std)
        lines["band"] = mag_ax.fill_between(
            f, lo, hi, where=good, color=measured, alpha=0.25, lw=0, label=f"±{band_sigma:g}σ"
        )
        dphi = np.degrees(np.minimum(band_sigma * emp.std / np.maximum(mag, 1e-300), np.pi))
        phase_ax.fill_between(
            f, phase_deg - dphi, phase_deg + dphi, where=good, color=measured, alpha=0.25, lw=0
        )
    for key, axis_model, name, style in (
        ("model", model, "model", "-"),
        ("reference", reference, reference_label, "--"),
    ):
        if key not in curves or axis_model is None:
            continue
        h = curves[key]
        text = f"{name}: {_parameters_text(axis_model)}"
        if key == "model" and axis_model.flexible is not None:
            text = (
                f"two-mass fit: {_parameters_text(axis_model)}, {_pair_text(axis_model.flexible)}"
            )
        elif key == "model" and alternative is not None:
            text = f"rigid fit: {_parameters_text(axis_model)}"
        color = COLORS[key]
        lines[key] = mag_ax.semilogx(
            f, 20.0 * np.log10(np.abs(h)), style, color=color, lw=1.3, label=text
        )
        phase_ax.semilogx(f, np.degrees(np.unwrap(np.angle(h))), style, color=color, lw=1.3)
    if alternative is not None:
        h, text = alternative
        color = COLORS["alternative"]
        lines["alternative"] = mag_ax.semilogx(
            f, 20.0 * np.log10(np.abs(h)), "-.", color=color, lw=1.1, label=text
        )
        phase_ax.semilogx(f, np.degrees(np.unwrap(np.angle(h))), "-.", color=color, lw=1.1)
    if emp.fs_hz is not None:
        _mark_nyquist(mag_ax, phase_ax, emp.fs_hz, lines)
    if np.any(good):
        low, high = float(mag_db[good].min()), float(mag_db[good].max())
        mag_ax.set_ylim(low - 0.2 * (high - low) - 3.0, high + 0.1 * (high - low) + 3.0)
    reference_unit = f"1 {emp.unit}" if emp.unit else "1 output unit per input unit"
    mag_ax.set_ylabel(f"|G| (dB re {reference_unit})")
    phase_ax.set_ylabel("phase (deg)")
    phase_ax.set_xlabel("frequency (Hz)")
    mag_ax.grid(True, which="both", alpha=0.3)
    phase_ax.grid(True, which="both", alpha=0.3)
    if own_figure:
        figure.legend(
            *mag_ax.get_legend_handles_labels(),
            loc="outside lower center",
            ncols=2,
            fontsize="small",
            frameon=False,
        )
    else:
        mag_ax.legend(loc="lower left", fontsize="small")
    return BodePlot(
        figure=figure, magnitude_axes=mag_ax, phase_axes=phase_ax, lines=lines, source=emp.source
    )


def _mark_nyquist(mag_ax: Axes, phase_ax: Axes, fs_hz: float, lines: dict[str, Any]) -> None:
    """Shade fs/4..fs/2 (where the sampled model's delay and fold show) and mark fs/2."""
    nyquist = 0.5 * fs_hz
    for panel in (mag_ax, phase_ax):
        span = panel.axvspan(
            0.5 * nyquist, nyquist, color=COLORS["nyquist"], lw=0, zorder=0, label="_nolegend_"
        )
        panel.axvline(nyquist, color="0.4", lw=0.8, ls=":")
        if panel is mag_ax:
            span.set_label(f"fs/4 to fs/2 ({nyquist:g} Hz): sampled-model phase, n·180° at fs/2")
            lines["nyquist"] = span


def alternative_fit(
    model: AxisModel, frequency_hz: np.ndarray, fs_hz: float | None, kind: str
) -> tuple[np.ndarray, str] | None:
    """The fit of the other axis model, from the compression fit's adequacy check
    (``diagnostics.rigidity``, docs/method.md §12): the rigid fit beside a two-mass model, the
    two-mass fit beside a rigid one. Returns its response at ``frequency_hz`` (Hz) and its
    legend text, or None when the check made none (IDIM, a model written before the check).
    """
    rigidity = (model.diagnostics or {}).get("rigidity") or {}
    if model.flexible is not None:
        rigid = rigidity.get("rigid_fit") or {}
        J, B = rigid.get("J"), rigid.get("B")
        if J is None or B is None or fs_hz is None:
            return None
        delay = float(rigid.get("delay_s") or 0.0)
        h = zoh_response(frequency_hz, J=J, B=B, fs_hz=fs_hz, k=model.k, delay_s=delay, kind=kind)
        return h, f"rigid fit: J = {J:.4g}, B = {B:.4g}, delay {1e3 * delay:.3g} ms"
    block = rigidity.get("two_mass_fit")
    if not block or fs_hz is None:
        return None
    try:
        fit = two_mass_from_fields(Fields(block, f"axis {model.name!r}: two_mass_fit"), k=model.k)
    except DataError:
        return None
    h = two_mass_response(frequency_hz, fit.parameters, fs_hz=fs_hz, delay_s=fit.delay_s, kind=kind)
    return h, f"two-mass fit (not chosen): {_pair_text(fit)}"


def _pair_text(fit: TwoMassFit) -> str:
    """``f_ar = 30 Hz (ζ 0.05), f_r = 60 Hz (ζ 0.12)``."""
    p = fit.parameters
    return (
        f"f_ar = {p.f_ar_hz:.4g} Hz (ζ {p.zeta_ar:.2g}), f_r = {p.f_r_hz:.4g} Hz (ζ {p.zeta_r:.2g})"
    )


def _parameters_text(axis_model: AxisModel) -> str:
    """``J = 0.5899 kg·m², B = 105.3 N·m·s/rad`` (units from the model when it has them)."""
    units = dict(axis_model.units)
    parts = []
    for key, value in (("J", axis_model.J), ("B", axis_model.B)):
        unit = _pretty_unit(units.get(key, ""))
        parts.append(f"{key} = {value:.4g}" + (f" {unit}" if unit else ""))
    return ", ".join(parts)


def _pretty_unit(unit: str) -> str:
    """A model.json unit for reading: ``kg*m^2`` -> ``kg·m²``, ``N*m*s/rad`` -> ``N·m·s/rad``."""
    return unit.replace("*", "·").replace("^2", "²").replace("^3", "³")


def _measured_phase_deg(g: np.ndarray, good: np.ndarray, model: np.ndarray | None) -> np.ndarray:
    """Measured phase in degrees, on the model's branch when there is a model.

    Unwrapping through noisy bins produces spurious multiples of 360°, so the measurement is
    drawn as the model's (smooth, unwrapped) phase plus the wrapped difference to it; without a
    model only the reliable bins are unwrapped.
    """
    if model is not None:
        return np.degrees(np.unwrap(np.angle(model)) + np.angle(g / model))
    phase = np.angle(g)
    if np.any(good):
        phase[good] = np.unwrap(phase[good])
    return np.degrees(phase)


def _as_empirical(frd: EmpiricalResponse | control.FrequencyResponseData) -> EmpiricalResponse:
    if isinstance(frd, EmpiricalResponse):
        return frd
    if isinstance(frd, control.FrequencyResponseData):
        omega = np.asarray(frd.omega, dtype=float)
        response = np.asarray(frd.frdata, dtype=complex).reshape(-1)
        f = omega / (2.0 * np.pi)
        return EmpiricalResponse(
            frequency_hz=f,
            response=response,
            std=None,
            coherence=None,
            mask=np.ones(f.size, dtype=bool),
            kind="velocity",
            source="frd",
            fs_hz=None,
        )
    raise DataError(f"frd must be an EmpiricalResponse or FrequencyResponseData, got {type(frd)}")


def bode_plots(
    logs: tuple[AxisLog, ...],
    model: Any,
    *,
    excitation: ExcitationSignal | None = None,
    reference: Any = None,
    reference_label: str = "truth",
) -> tuple[BodePlot, ...]:
    """One Bode plot per logged axis: measured response against ``model`` (and ``reference``).

    Parameters
    ----------
    logs : tuple of AxisLog
        Validated logs; each axis name must be in ``model`` (and in ``reference`` if given).
    model, reference : IdentifiedModel
        Identified and reference models (reference optional).
    excitation : ExcitationSignal, optional
        The periodic excitation of the logs, if any.
    reference_label : str
        Legend name of the reference model.
    """
    plots = []
    for log in logs:
        emp = empirical_response(log, excitation=excitation)
        plot = plot_bode(
            emp,
            model.axis(log.name),
            reference=None if reference is None else reference.axis(log.name),
            reference_label=reference_label,
        )
        title = f"{log.name}: velocity response ({emp.source})"
        if emp.source == "h1":
            # Coherence cannot reveal it: in closed loop, where output noise rather than the
            # reference drives u, H1 tends to -1/controller instead of the plant.
            title += "; closed loop: valid only where the reference dominates"
        plot.magnitude_axes.set_title(title, fontsize="medium")
        plots.append(plot)
    return tuple(plots)
