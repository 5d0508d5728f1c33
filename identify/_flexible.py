"""The rigid-or-two-mass step of a compression estimate (docs/method.md §12.3, §12.4).

A signal-compression estimate (a TSP log, :mod:`smcid.identify._tsp`, or a reciprocating
protocol's, :mod:`smcid.identify._closed_loop`) is judged by
:func:`smcid.identify._rigidity.check_rigidity` on the bins its rigid fit used. When the
two-mass model is chosen, the axis' J, B, delay and fit are the two-mass fit's (its rigid J
and B: a consumer of the rigid model keeps working), and the constant forces the compression
measured (the Coulomb level and offset of one velocity sign per period,
``F = k mean(u) - B mean(v)``) are re-balanced with that B.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from smcid.sigcomp._averaging import period_matrix

from ._parameters import ParameterEstimate
from ._quality import fit_percent
from ._rigidity import RigidityCheck, check_rigidity
from ._twomass import TwoMassFit

if TYPE_CHECKING:
    from smcid.sigcomp._protocol import ReciprocatingProtocol
    from smcid.sigcomp._signals import ExcitationSignal

    from ._closed_loop import ClosedLoopResult
    from ._logs import AxisLog
    from ._tsp import TspResult


@dataclass(frozen=True)
class FlexibleStep:
    """What the rigid-or-two-mass step makes of a compression estimate.

    Attributes
    ----------
    check : RigidityCheck
        The adequacy check and the choice.
    parameters : ParameterEstimate
        The axis' parameters: the estimate's own (rigid), or the two-mass J and B with the
        re-balanced friction.
    delay_s : float
        Delay, s.
    fit_percent : float
        NRMSE fit, %.
    flexible : TwoMassFit or None
        The two-mass model when chosen.
    notes : tuple of str
        Warnings to add to the axis.
    """

    check: RigidityCheck
    parameters: ParameterEstimate
    delay_s: float
    fit_percent: float
    flexible: TwoMassFit | None
    notes: tuple[str, ...]


def tsp_flexibility(
    log: AxisLog, excitation: ExcitationSignal, result: TspResult, *, k: float, model: str
) -> FlexibleStep:
    """The step for a TSP log's compression estimate (``result.estimator == "compression"``)."""
    comp = result.compression
    variance = None if comp.frequency_response_std is None else comp.frequency_response_std**2
    check = check_rigidity(
        comp.frequency_hz, comp.frequency_response, rigid=result.linear_fit, fs_hz=log.fs_hz,
        variance=variance, mask=comp.mask, k=k, kind=result.response_kind, model=model,
        axis=log.name,
    )  # fmt: skip
    if check.model == "rigid":
        return FlexibleStep(
            check, result.parameters, result.delay_s, result.fit_percent, None, _notes(check)
        )
    fit = check.two_mass
    segment = slice(result.match.start, result.match.start + excitation.total_samples)
    from ._tsp import response_signal

    velocity = response_signal(log, segment)
    shape = dict(periods=excitation.periods, warmup=excitation.warmup)
    u_periods = period_matrix(log.u[segment], excitation.n_samples, **shape, name="input")
    y_periods = period_matrix(velocity, excitation.n_samples, **shape)
    parameters = _two_mass_parameters(result.parameters, fit)
    if not result.velocity_reverses and result.parameters.Fc_stderr is not None:
        parameters = _rebalanced_one_sign(
            parameters, result.parameters, fit, mean_velocity=float(y_periods.mean())
        )
    score = _period_fit(
        fit, u_periods.mean(axis=0), y_periods.mean(axis=0), log.fs_hz, kind=result.response_kind
    )
    return FlexibleStep(check, parameters, fit.delay_s, score, fit, _notes(check))


def closed_loop_flexibility(
    log: AxisLog, protocol: ReciprocatingProtocol, result: ClosedLoopResult, *, k: float, model: str
) -> FlexibleStep:
    """The step for a reciprocating protocol's indirect compression estimate."""
    from ._closed_loop import measure_closed_loop

    f, g, std = result.frequency_hz, result.response, result.response_std
    check = check_rigidity(
        f, g, rigid=result.linear_fit, fs_hz=log.fs_hz, variance=std**2, mask=np.isfinite(std),
        k=k, kind=result.response_kind, smoothing_bins=0, model=model, axis=log.name,
    )  # fmt: skip
    if check.model == "rigid":
        return FlexibleStep(
            check, result.parameters, result.delay_s, result.fit_percent, None, _notes(check)
        )
    fit = check.two_mass
    parameters = _rebalanced_directions(_two_mass_parameters(result.parameters, fit), result, fit)
    measured = measure_closed_loop(log, protocol)
    n = protocol.n_samples
    u_mean = np.fft.irfft(measured.u_mean, n=n)
    y_mean = np.fft.irfft(measured.y_mean, n=n)
    score = _period_fit(fit, u_mean, y_mean, log.fs_hz, kind=result.response_kind)
    return FlexibleStep(check, parameters, fit.delay_s, score, fit, _notes(check))


def _notes(check: RigidityCheck) -> tuple[str, ...]:
    """The warnings the step adds: the chosen pair, or why the rigid model was kept."""
    if check.model == "two-mass" and check.two_mass is not None:
        p = check.two_mass.parameters
        return (
            f"two-mass model: anti-resonance {p.f_ar_hz:.4g} Hz, resonance {p.f_r_hz:.4g} Hz "
            f"(likelihood ratio {check.lr_statistic:.4g} against the rigid fit; J and B are "
            f"the two-mass fit's, the rigid fit is in diagnostics.compression_fit)",
        )
    return ()


def _two_mass_parameters(rigid: ParameterEstimate, fit: TwoMassFit) -> ParameterEstimate:
    """``rigid`` with the two-mass fit's J and B (and their standard errors)."""
    p = fit.parameters
    return replace(rigid, J=p.J, B=p.B, J_stderr=fit.stderr.get("J"), B_stderr=fit.stderr.get("B"))


def _swap_b_error(
    old: float | None, speed: float, b_old: float | None, b_new: float | None
) -> float | None:
    """A constant force's standard error with B's share ``speed * stderr(B)`` replaced."""
    if old is None:
        return None
    rest = max(old**2 - (speed * (b_old or 0.0)) ** 2, 0.0)
    return math.sqrt(rest + (speed * (b_new or 0.0)) ** 2)


def _rebalanced_one_sign(
    parameters: ParameterEstimate,
    rigid: ParameterEstimate,
    fit: TwoMassFit,
    *,
    mean_velocity: float,
) -> ParameterEstimate:
    """Fc of a one-sign velocity, ``sign (k mean(u) - B mean(v))``, with the two-mass B."""
    sign = 1.0 if mean_velocity > 0 else -1.0
    shift = (rigid.B - fit.parameters.B) * mean_velocity
    error = _swap_b_error(rigid.Fc_stderr, mean_velocity, rigid.B_stderr, fit.stderr.get("B"))
    return replace(parameters, Fc=rigid.Fc + sign * shift, Fc_stderr=error)


def _rebalanced_directions(
    parameters: ParameterEstimate, result: ClosedLoopResult, fit: TwoMassFit
) -> ParameterEstimate:
    """Fc and offset of the protocol's two directions, ``F = k mean(u) - B speed``, with the
    two-mass B (one direction: its constant force as Fc)."""
    delta = fit.parameters.B - result.parameters.B
    rigid = result.parameters
    b_old, b_new = rigid.B_stderr, fit.stderr.get("B")
    speeds = {f.direction: f.speed for f in result.forces}
    if rigid.Fc_stderr is None and rigid.Fc == 0.0 and rigid.offset == 0.0:
        return parameters  # no friction estimated
    if len(speeds) == 2:
        half_diff = 0.5 * (speeds[1] - speeds[-1])
        half_sum = 0.5 * (speeds[1] + speeds[-1])
        return replace(
            parameters,
            Fc=rigid.Fc - delta * half_diff,
            Fc_stderr=_swap_b_error(rigid.Fc_stderr, half_diff, b_old, b_new),
            offset=rigid.offset - delta * half_sum,
            offset_stderr=_swap_b_error(rigid.offset_stderr, half_sum, b_old, b_new),
        )
    ((direction, speed),) = speeds.items()
    return replace(
        parameters,
        Fc=rigid.Fc - direction * delta * speed,
        Fc_stderr=_swap_b_error(rigid.Fc_stderr, speed, b_old, b_new),
    )


def _period_fit(
    fit: TwoMassFit, u_mean: np.ndarray, y_mean: np.ndarray, fs_hz: float, *, kind: str
) -> float:
    """NRMSE fit (%) of the two-mass model driven by the averaged input period against the
    averaged output period, compared as positions less their means, 0 Hz left out (as the
    closed-loop path scores the rigid model)."""
    n = u_mean.size
    freq = np.fft.rfftfreq(n, 1.0 / fs_hz)
    predicted = np.fft.rfft(u_mean)
    predicted[1:] *= fit.response(freq[1:], fs_hz=fs_hz, kind=kind)
    measured = np.fft.rfft(y_mean)
    predicted[0] = measured[0] = 0.0
    positions = [np.cumsum(np.fft.irfft(x, n=n)) for x in (measured, predicted)]
    return fit_percent(*(x - x.mean() for x in positions))


def diagnostics_of(step: FlexibleStep) -> dict[str, Any]:
    """model.json ``diagnostics.rigidity``."""
    return step.check.to_dict()
