"""A flexible axis' two-mass truth in ``validate --plant``, and what its load does.

A design axis that carries a ``resonance`` (gains.json, docs/quiet_law.md "A flexible axis") is
validated on the two-mass plant its model identified (docs/method.md §12): the anti-resonance
``f_ar`` and resonance ``f_r`` at the model's rigid inertia J, their damping (the model's
``flexible`` block when the model is given, else the ratios the gains record). At a plant
inertia J' of the load range the extra inertia sits on the load side of the spring (a payload,
as the design rule takes it, :func:`~smcid.smc_design.design._resonance.lowest_anti_resonance`)::

    J_motor = J·(f_ar/f_r)²,   K = (J − J_motor)·(2π·f_ar)²,   c = 2·ζ_ar·sqrt(K·(J − J_motor)),
    J_load = J' − J_motor,

the motor carrying the identified viscous slope B and the friction curve the gains record. The
law reads the motor's encoder; the load's position is logged beside it.

**The load oscillation at rest.** Over the second half of the hold after the moves (the first
lets the swing the move excited decay), the load error's content above half the lowest
anti-resonance, ``f_ar_min/2`` (the loop's own band ends below it by the design rule): the RMS of
the load error less its zero-phase low-pass at ``f_ar_min/2``
(:func:`~smcid.smc_design.evaluation._lowpass.zero_phase_lowpass`). A loop that rings against
the spring at rest drives the load there.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid.identify._friction import FrictionCurve
from smcid.identify._model import IdentifiedModel
from smcid.identify._twomass_sim import TwoMassAxis
from smcid.smc_design.control._axis_baselines import model_values
from smcid.smc_design.design._gains import AxisGains, GainDesign
from smcid.smc_design.design._resonance import (
    RESONANCE_SHARE,
    loop_bandwidth,
    lowest_anti_resonance,
)
from smcid.smc_design.evaluation._lowpass import zero_phase_lowpass
from smcid.smc_design.plant._axes_loop import AxesRun

#: A flexible axis' load oscillation at rest above f_ar_min/2 is material beyond this many
#: encoder steps RMS (of the plant's measurement; 1 µrad or 1 µm without an encoder).
LOAD_OSCILLATION_STEPS = 1.0


@dataclass(frozen=True)
class FlexibleTruth:
    """The two-mass plant of one flexible design axis (module notes).

    Attributes
    ----------
    f_ar_hz, f_r_hz : float
        Anti-resonance and resonance at the inertia ``J``, Hz.
    zeta_ar : float
        The anti-resonance's damping ratio.
    J : float
        The rigid inertia they were identified at.
    f_ar_min_hz : float
        The anti-resonance at the design box's heaviest inertia, Hz.
    loop_bandwidth_hz : float
        The design's loop bandwidth ``max(c, ω_c)/(2π)``, Hz.
    margin : float
        ``1 − loop_bandwidth_hz/(RESONANCE_SHARE·f_ar_min_hz)``: < 0 when the loop reaches the
        resonance (gains.json ``resonance.margin`` on a flexible design).
    source : str
        ``"model"`` (its ``flexible`` block) or ``"gains"`` (the ``resonance`` they record).
    """

    f_ar_hz: float
    f_r_hz: float
    zeta_ar: float
    J: float
    f_ar_min_hz: float
    loop_bandwidth_hz: float
    margin: float
    source: str

    def plant(self, J: float, B: float, k: float, curve: FrictionCurve | None) -> TwoMassAxis:
        """The two-mass axis at inertia ``J`` (kg·m², kg), the motor's viscous slope ``B``."""
        j_motor = self.J * (self.f_ar_hz / self.f_r_hz) ** 2
        j_spring = self.J - j_motor
        if not J > j_motor:
            raise DataError(f"J={J:.4g} must exceed the motor's inertia {j_motor:.4g} of the model")
        stiffness = j_spring * (2.0 * math.pi * self.f_ar_hz) ** 2
        damping = 2.0 * self.zeta_ar * math.sqrt(stiffness * j_spring)
        fc, fs, vs = (0.0, None, None)
        if curve is not None:
            fc, fs, vs = curve.Fc_pos, curve.static_pos, curve.vs
        friction = FrictionCurve(fc, fc, B, B, Fs_pos=fs, Fs_neg=fs, vs=vs)
        return TwoMassAxis(j_motor, J - j_motor, stiffness, damping, friction, 0.0, k)

    def to_dict(self) -> dict[str, Any]:
        """validation.json's per-axis ``resonance`` entry: the attributes, plant ``two-mass``."""
        return {"plant": "two-mass", **{k: getattr(self, k) for k in self.__dataclass_fields__}}


def flexible_truths(
    gains: GainDesign, model: IdentifiedModel | None, *, flexible: bool = True
) -> tuple[FlexibleTruth | None, ...]:
    """Per design axis its two-mass truth (module notes), None for a rigid one (or all None
    when ``flexible`` is False: every axis on its rigid model).

    An axis is flexible when the model, if given, has a ``flexible`` block for it (gains
    designed on a rigid model are then validated on the flexible truth too), else when its
    gains carry a ``resonance``. The margin is the design's loop bandwidth against
    ``share·f_ar_min`` (:class:`~smcid.smc_design.design._resonance.ResonanceMargin`).

    Raises
    ------
    DataError
        A flexible axis whose gains record no damping ratio, without a model that has it.
    """
    out = []
    for axis in gains.axes:
        fit, r = _model_fit(model, axis), axis.resonance
        if not flexible or (fit is None and r is None):
            out.append(None)
            continue
        if fit is not None:
            p = fit.parameters
            f_ar, f_r, zeta, J, source = p.f_ar_hz, p.f_r_hz, p.zeta_ar, p.J, "model"
            low = lowest_anti_resonance(fit, axis.J_design_range[1])
        elif r.zeta_ar is not None:
            f_ar, f_r, zeta, source = r.f_ar_hz, r.f_r_hz, r.zeta_ar, "gains"
            J, low = model_values(axis)[0], r.f_ar_min_hz
        else:
            raise DataError(
                f"axis {axis.name!r}: the gains' resonance records no damping ratio (zeta_ar); "
                "give the model (--model model.json) to validate on the two-mass plant"
            )
        bandwidth = loop_bandwidth(axis) / (2.0 * math.pi)
        margin = 1.0 - bandwidth / (RESONANCE_SHARE * low)
        out.append(FlexibleTruth(f_ar, f_r, zeta, J, low, bandwidth, margin, source))
    return tuple(out)


def _model_fit(model: IdentifiedModel | None, axis: AxisGains) -> Any:
    if model is None or axis.name not in model.names:
        return None
    return model.axis(axis.name).flexible


@dataclass(frozen=True)
class LoadMetrics:
    """The load side of one run, per axis (None on a rigid axis), rad (m).

    Attributes
    ----------
    max_error, rms_error : tuple of float or None
        Largest and RMS load error ``q_load − q_d`` over the run.
    oscillation_rms : tuple of float or None
        RMS of the load error above ``f_ar_min/2`` over the second half of the hold at rest
        (module notes).
    """

    max_error: tuple[float | None, ...]
    rms_error: tuple[float | None, ...]
    oscillation_rms: tuple[float | None, ...]

    def to_dict(self) -> dict[str, Any]:
        """validation.json's run keys ``load_max_error``, ``load_rms_error``,
        ``load_oscillation_rms``."""
        return {
            "load_max_error": list(self.max_error),
            "load_rms_error": list(self.rms_error),
            "load_oscillation_rms": list(self.oscillation_rms),
        }


def load_metrics(
    run: AxesRun, truths: Sequence[FlexibleTruth | None], hold_s: float
) -> LoadMetrics | None:
    """The load figures of one run (series (n_axes, n)); None when no axis is flexible."""
    if run.q_load is None or all(t is None for t in truths):
        return None
    e = np.asarray(run.q_load) - run.qd
    rest = slice(int(np.searchsorted(run.t_s, run.t_s[-1] - 0.5 * hold_s)), None)
    peak, rms, swing = [], [], []
    for axis, truth in enumerate(truths):
        if truth is None:
            peak.append(None), rms.append(None), swing.append(None)
            continue
        peak.append(float(np.max(np.abs(e[axis]))))
        rms.append(float(np.sqrt(np.mean(e[axis] ** 2))))
        swing.append(_above(e[axis, rest], 0.5 * truth.f_ar_min_hz, 1.0 / run.ts_s))
    return LoadMetrics(tuple(peak), tuple(rms), tuple(swing))


def _above(x: np.ndarray, cutoff_hz: float, fs_hz: float) -> float:
    """RMS of ``x`` less its zero-phase low-pass at ``cutoff_hz``."""
    if cutoff_hz >= 0.5 * fs_hz:
        return 0.0
    pad = min(x.size - 1, 3 * max(1, round(fs_hz / cutoff_hz)))
    high = x - zero_phase_lowpass(x[None, :], cutoff_hz, fs_hz, pad)[0]
    return float(np.sqrt(np.mean(high**2)))


def flexible_checks(
    truths: Sequence[FlexibleTruth | None],
    loads: Sequence[LoadMetrics | None],
    axes: Sequence[Any],
) -> list[tuple[str, float]]:
    """(check text, measured) of the flexible axes, each passing at <= 1: the loop's bandwidth
    over ``RESONANCE_SHARE·f_ar_min`` (a hair over 1 for rounding counts as 1), and the worst
    load oscillation at rest of ``loads`` (runs over the plant ``axes``, their
    ``measurement``) in shares of ``LOAD_OSCILLATION_STEPS`` encoder steps; none without a
    flexible axis."""
    flexible = [t for t in truths if t is not None]
    if not flexible:
        return []
    share = max(1.0 - t.margin for t in flexible)
    out = [("flexible axes: loop bandwidth / (f_ar_min/2), worst axis (<= 1)",
            1.0 if abs(share - 1.0) <= 1e-6 else share)]  # fmt: skip
    worst = None
    for load in loads:
        if load is None:
            continue
        for axis, swing in zip(axes, load.oscillation_rms, strict=True):
            if swing is not None:
                step = axis.measurement.encoder_step
                value = swing / (LOAD_OSCILLATION_STEPS * (step if step > 0 else 1e-6))
                worst = value if worst is None else max(worst, value)
    if worst is not None:
        text = (
            "flexible axes, steady load: smc load oscillation above f_ar_min/2 at rest, RMS in "
            f"shares of {LOAD_OSCILLATION_STEPS:g} encoder step, worst axis and load (<= 1)"
        )
        out.append((text, worst))
    return out
