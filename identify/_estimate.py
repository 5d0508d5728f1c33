"""One entry point per axis: choose the estimator, run it, and build the model.json entry.

``method="auto"`` picks the signal-compression path when the excitation is known (a signal.json
sidecar is given) and the log holds its warm-up and at least one full period; otherwise it falls
back to IDIM-LS, which works on any log, open or closed loop. The choice and its reason are
recorded in ``method_reason``. A reciprocating protocol's log (its signal.json) goes to the
indirect closed-loop compression (:mod:`smcid.identify._closed_loop`). A fit through velocity
reversals records how much of the log the axis spent at rest (:mod:`smcid.identify._rest`): a
sticking axis fails the quality check.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

import numpy as np

from smcid._common.errors import DataError, InsufficientExcitationError

from ._bandwidth import MAX_CUTOFF_SHARE, choose_cutoff
from ._friction import FrictionCurve
from ._friction_families import friction_family
from ._idim import IdimResult, identify_idim, lowest_cutoff_hz
from ._logs import AxisLog
from ._loop import LoopEvidence, loop_evidence
from ._method_choice import check_time_unit, choose_method
from ._model import GAIN_RANGE, AxisModel, IdentifiedModel, parameter_units
from ._tolerance import Tolerance

if TYPE_CHECKING:
    from smcid.sigcomp._protocol import ReciprocatingProtocol
    from smcid.sigcomp._signals import ExcitationSignal

    from ._controller import Controller
    from ._idim_iv import IvResult
    from ._tsp import TspResult

METHODS = ("auto", "sigcomp", "idim")
#: The inverse model's estimators: ``auto`` takes instrumental variables (``iv``) for a
#: closed-loop position log with its reference, least squares (``ls``) otherwise;
#: ``output-error`` refines ``auto``'s estimate by output error (:mod:`._refinement`).
ESTIMATORS = ("auto", "iv", "ls", "output-error")
#: Axis models (:mod:`smcid.identify._rigidity`).
MODELS = ("auto", "rigid", "two-mass")


def identify_axis(
    log: AxisLog,
    *,
    method: str = "auto",
    gain: float | None = None,
    friction: bool | str = "auto",
    excitation: ExcitationSignal | ReciprocatingProtocol | None = None,
    cutoff_hz: float | None = None,
    zero_velocity: float | None = None,
    asymmetric: bool = False,
    max_delay_samples: int = 0,
    input_timing: str = "held",
    estimator: str = "auto",
    controller: Controller | None = None,
    loop: str = "auto",
    model: str = "auto",
    tolerance: Tolerance | None = None,
) -> AxisModel:
    """Identify ``J q'' + B q' + Fc sign(q') + offset = k u`` for one axis.

    Parameters
    ----------
    log : AxisLog
        Validated log (SI units).
    method : str
        ``"auto"``, ``"sigcomp"`` or ``"idim"``.
    gain : float, optional
        Drive gain k from u to force (N·m per input unit, or N); physical parameters when given,
        per unit input (k = 1) otherwise.
    friction : bool or str
        The friction family (docs/identification.md, "Friction families"): ``"auto"`` (the
        default: the family that predicts held-out blocks of the log best), ``"coulomb"``,
        ``"asymmetric"``, ``"stribeck"`` or ``"none"`` (Fc = offset = 0); True is
        ``"coulomb"`` and False ``"none"``, as before the families existed. The compression
        paths fit Coulomb friction (or none).
    excitation : ExcitationSignal or ReciprocatingProtocol, optional
        The ideal test signal played (from signal.json); a reciprocating protocol's log is
        identified by :func:`smcid.identify._closed_loop.identify_closed_loop` (unless
        ``method="idim"``).
    cutoff_hz : float, optional
        IDIM Butterworth cut-off, Hz. Default: chosen from the log
        (:func:`smcid.identify._bandwidth.choose_cutoff`), then narrowed on the decimated rows while
        J and B still move (:func:`smcid.identify._sensitivity.choose_band`).
    zero_velocity : float, optional
        IDIM zero-velocity exclusion threshold, rad/s or m/s; 0 keeps every row.
    asymmetric : bool
        Also fit the asymmetric friction model (IDIM; reported in diagnostics).
    max_delay_samples : int
        IDIM: input delays tried, 0..max_delay_samples samples (see
        :func:`smcid.identify._idim.identify_idim`).
    input_timing : str
        ``"held"`` (u[n] held over the sample: force (u[n-1] + u[n]) / 2 at t_n) or
        ``"sample"`` (force k u[n] at t_n, textbook IDIM); recorded in the model. The
        compression fit models the held input exactly, so it always records ``"held"``.
    estimator : str
        The inverse model's estimator: ``"auto"`` (instrumental variables for a closed-loop
        position log whose reference is logged, ``log.reference``; least squares otherwise),
        ``"iv"`` (:func:`smcid.identify._idim_iv.identify_idim_iv`; needs the reference),
        ``"ls"``, or ``"output-error"``: ``"auto"``'s estimate refined by output error on a
        position log, taken when it predicts held-out blocks of the log better
        (:func:`smcid.identify._refinement.refine`; an axis it cannot refine keeps its
        estimate with a warning). Recorded in the model (``estimator``: ``"output-error"``
        when the refinement is taken).
    controller : Controller, optional
        The loop's controller (:mod:`smcid.identify._controller`): the IV's instruments come
        from the model simulated in that loop; without it, from the reference itself.
    loop : str
        ``"auto"`` (closed with a reference or controller, else detected from the log,
        :mod:`smcid.identify._loop`), ``"open"`` or ``"closed"``; in ``diagnostics.loop``.
        IDIM-LS on a closed loop warns of the loop's bias and names the remedy.
    model : str
        ``"auto"`` (default), ``"rigid"`` or ``"two-mass"``: the axis model of a compressed
        response (a TSP or reciprocating-protocol log). ``"auto"`` takes the two-mass model
        (an anti-resonance/resonance pair) only when a likelihood-ratio test against the rigid
        fit finds the pair significant and material (:mod:`smcid.identify._rigidity`); the
        rigid fit's own adequacy (its chi-square, an acausal delay) is checked either way
        (``diagnostics.rigidity``; a failure is exit 3 in the CLI). An IDIM fit is rigid:
        ``"two-mass"`` with it is an error.
    tolerance : Tolerance, optional
        IDIM's sensitivity check: moves within it do not fail (default 1 % of J and B, and of
        the RMS force for Fc and offset; :class:`smcid.identify._tolerance.Tolerance`).

    Returns
    -------
    AxisModel
        The identified axis: its parameters with standard errors, the method and why, the
        fit, the warnings and the method's diagnostics (an axis of model.json).

    Raises
    ------
    DataError
        Invalid option or data unsuitable for the chosen method.

    Notes
    -----
    Every IDIM fit is checked by refits (:func:`smcid.identify.check_sensitivity`): a failed
    check adds warnings and ``diagnostics.sensitivity`` (exit 3 in the CLI); one failed near
    zero velocity on a position log names ``estimator="output-error"`` as a remedy to try.
    """
    if method not in METHODS:
        raise DataError(f"method={method!r} must be one of {', '.join(METHODS)}")
    if gain is not None and (not math.isfinite(gain) or gain == 0):
        raise DataError(f"gain={gain} must be a finite nonzero number")
    if gain is not None and not GAIN_RANGE[0] <= abs(gain) <= GAIN_RANGE[1]:
        low, high = GAIN_RANGE
        raise DataError(f"gain={gain} must be between {low:g} and {high:g} in size")
    # Bounded whichever method runs: the compression path may still fall back to IDIM.
    if cutoff_hz is not None and not 0 < cutoff_hz < 0.5 * log.fs_hz:
        raise DataError(f"cutoff_hz={cutoff_hz} must be in (0, fs/2 = {0.5 * log.fs_hz:g}) Hz")
    if zero_velocity is not None and not 0 <= zero_velocity < math.inf:
        raise DataError(f"zero_velocity={zero_velocity} must be a finite number >= 0")
    if estimator not in ESTIMATORS:
        raise DataError(f"estimator={estimator!r} must be one of {', '.join(ESTIMATORS)}")
    if model not in MODELS:
        raise DataError(f"model={model!r} must be one of {', '.join(MODELS)}")
    try:
        family = friction_family(friction)
    except ValueError as exc:
        raise DataError(str(exc)) from None
    fitted = family != "none"
    k = 1.0 if gain is None else float(gain)
    units = parameter_units(linear=log.linear, input_unit=log.input_unit, physical=gain is not None)
    if _is_protocol(excitation) and method != "idim":
        check_time_unit(log, excitation)
        axis = _closed_loop_axis(
            log, excitation, k=k, friction=fitted, family=family, units=units, model=model
        )
        return _refined(log, axis, estimator, tolerance)
    chosen, reason, match = choose_method(method, log, excitation)
    if chosen == "idim" and model == "two-mass":
        raise _no_two_mass(log, reason)
    choice = evidence = iv_fallback = None
    which = "ls"
    missing = None
    if method == "auto" and excitation is None:
        missing = _missing_excitation(log)
        if missing is not None:
            reason = "no excitation signal (signal.json) given, though the input looks like one"
    if chosen == "sigcomp":
        result, chosen, reason = _compression(
            log,
            excitation,
            reason,
            k=k,
            friction=fitted,
            match=match,
            cutoff_hz=cutoff_hz,
            zero_velocity=zero_velocity,
            input_timing=input_timing,
        )
        timing = input_timing if chosen == "idim" else "held"
    else:
        evidence = loop_evidence(
            log, loop, reference_given=log.reference is not None or controller is not None
        )
        start = "auto" if estimator == "output-error" else estimator
        which, why = _estimator(start, evidence, log, controller)
        if cutoff_hz is None:
            choice = choose_cutoff(
                log.y,
                log.u,
                fs_hz=log.fs_hz,
                output_kind=log.output_kind,
                lowest_hz=_lowest_data_cutoff_hz(log),
            )
        cut = cutoff_hz if choice is None else choice.cutoff_hz
        ls_options = dict(
            k=k,
            friction=family,
            cutoff_hz=cut,
            zero_velocity=zero_velocity,
            asymmetric=asymmetric,
            max_delay_samples=max_delay_samples,
            closed_loop_warning=False,
            input_timing=input_timing,
            sensitivity=True,
            band_search=choice is not None,
            tolerance=tolerance,
        )
        if which == "iv":
            result, fallback = _instrumental(
                log,
                controller,
                family=family,
                ls_options=ls_options,
                asymmetric=asymmetric,
                max_delay_samples=max_delay_samples,
            )
            if fallback is not None:
                which, why, iv_fallback = "ls", fallback, fallback
        else:
            result = identify_idim(log, **ls_options)
        reason = f"{reason}; {evidence.reason()}: {why}"
        timing = input_timing
    warnings = [*([] if missing is None else [missing]), *log.warnings, *result.warnings]
    if chosen == "idim" and evidence is not None and evidence.closed and which == "ls":
        warnings.append(_loop_bias_warning(evidence, log))
    if choice is not None and choice.limited_by == "log length":
        warnings.append(
            f"the log is short for the band its noise allows: the IDIM cut-off was raised to "
            f"{choice.cutoff_hz:g} Hz so that the filters leave rows to fit (noise-to-signal "
            f"{choice.noise_to_signal:.2g} in the band; a longer log gives a cleaner fit)"
        )
    if timing != input_timing:
        warnings.append(
            f"input_timing={input_timing!r} applies to the inverse-model fit; the compression "
            f"fit models the drive's held input exactly (ZOH), so the model is 'held'"
        )
    diagnostics = {**result.diagnostics(), **_doubts(log)}
    if choice is not None:
        diagnostics["cutoff_choice"] = choice.to_dict()
    if evidence is not None:
        diagnostics["loop"] = evidence.to_dict()
    if iv_fallback is not None:
        diagnostics["iv_fallback"] = iv_fallback
    _check_finite(log.name, result)
    step = None
    if chosen == "sigcomp":
        from ._flexible import tsp_flexibility

        step = tsp_flexibility(log, excitation, result, k=k, model=model)
        diagnostics["rigidity"] = step.check.to_dict()
        warnings += step.notes
    elif model == "two-mass":
        raise _no_two_mass(log, reason)
    friction_block = result.friction() if hasattr(result, "friction") else None
    if friction_block is None and fitted:
        friction_block = _coulomb_block(result.parameters if step is None else step.parameters)
        if family not in ("coulomb", "auto"):
            warnings.append(
                f"friction={family!r} applies to the inverse-model fit; the {chosen} fit "
                f"models Coulomb friction and offset only"
            )
    warnings = tuple(warnings)
    if chosen == "idim" or getattr(result, "velocity_reverses", False):
        warnings, diagnostics = _with_rest_check(
            log, result, k=k, friction=fitted, warnings=warnings, diagnostics=diagnostics
        )
    axis = AxisModel(
        name=log.name,
        method=chosen,
        k=k,
        parameters=result.parameters if step is None else step.parameters,
        delay_s=result.delay_s if step is None else step.delay_s,
        fit_percent=result.fit_percent if step is None else step.fit_percent,
        fs_hz=log.fs_hz,
        n_samples=log.n_samples,
        units=units,
        warnings=warnings,
        method_reason=reason,
        diagnostics=diagnostics,
        input_timing=timing,
        input_unit=log.input_unit,
        estimator=which if chosen == "idim" else None,
        flexible=None if step is None else step.flexible,
        friction=friction_block,
    )
    return _refined(log, axis, estimator, tolerance)


def _refined(
    log: AxisLog, axis: AxisModel, estimator: str, tolerance: Tolerance | None
) -> AxisModel:
    """``axis``, refined by output error when ``estimator`` asks for it."""
    if estimator != "output-error":
        return axis
    from ._refinement import refine

    return refine(log, axis, tolerance=tolerance)


def _missing_excitation(log: AxisLog) -> str | None:
    """The warning for an input that looks like a periodic test signal given without its
    signal.json (:mod:`smcid.identify._periodic`), else None."""
    from ._periodic import periodic_input

    found = periodic_input(log.u)
    return None if found is None else found.warning(log.fs_hz)


def _estimator(
    estimator: str, evidence: LoopEvidence, log: AxisLog, controller: Controller | None
) -> tuple[str, str]:
    """The inverse model's estimator (``"iv"`` or ``"ls"``) and why."""
    if controller is not None and log.reference is None:
        raise DataError(
            f"axis {log.name!r}: a controller needs the reference it tracks: give the "
            f"reference column (--reference-col)"
        )
    if estimator == "iv" and log.reference is None:
        raise DataError(
            f"axis {log.name!r}: estimator='iv' needs the loop's position reference: give the "
            f"reference column (--reference-col), and the controller (--controller) for "
            f"instruments simulated in the loop"
        )
    if estimator == "ls":
        return "ls", "inverse-model least squares (IDIM-LS), requested with estimator='ls'"
    if estimator == "auto" and not (evidence.closed and log.reference is not None):
        return "ls", "inverse-model least squares (IDIM-LS)"
    if controller is None:
        return "iv", (
            "instrumental variables (IDIM-IV), the instruments from the reference's filtered "
            "derivatives (no controller given)"
        )
    return "iv", (
        "instrumental variables (IDIM-IV), the instruments from the model simulated in the "
        "described loop driven by the logged reference, iterated"
    )


#: The friction families the IV estimator fits (:mod:`smcid.identify._idim_iv`); with another
#: one (the Stribeck family's nonlinear vs search has no IV form here) least squares run, said
#: in the warnings, ``method_reason`` and ``diagnostics.iv_fallback``.
IV_FAMILIES = ("none", "coulomb", "asymmetric")


def _instrumental(
    log: AxisLog,
    controller: Controller | None,
    *,
    family: str,
    ls_options: dict[str, Any],
    asymmetric: bool,
    max_delay_samples: int,
) -> tuple[IdimResult | IvResult, str | None]:
    """The IDIM-IV estimate (:mod:`smcid.identify._idim_iv`) with the friction family asked
    for, or chosen (``"auto"``) by IDIM-LS's selection on the same log; IDIM-LS's estimate for
    a family the IV does not fit, with the reason (None when the IV ran)."""
    from ._idim_iv import identify_idim_iv

    if asymmetric:
        raise DataError(
            f"axis {log.name!r}: the asymmetric friction fit is a diagnostic of least squares; "
            f"give estimator='ls' (--estimator ls) with it, or --friction asymmetric"
        )
    if max_delay_samples:
        raise DataError(
            f"axis {log.name!r}: the input-delay search (max_delay_samples="
            f"{max_delay_samples}) is for open-loop logs; in closed loop the IV estimator "
            f"takes no delay"
        )
    selection = None
    chosen = family
    if family == "auto":
        # The family is chosen by the least squares' cross-validation (the loop's bias moves
        # the levels a little, not which family predicts held-out blocks best).
        picked = identify_idim(log, **{**ls_options, "sensitivity": False})
        chosen = "coulomb" if picked.family is None else picked.family.family
        selection = picked.selection
    if chosen not in IV_FAMILIES:
        why = (
            f"the {chosen} friction family has no instrumental-variable fit: inverse-model "
            f"least squares (IDIM-LS), which the loop biases"
        )
        result = identify_idim(log, **{**ls_options, "friction": chosen})
        if selection is not None:
            result = dataclasses.replace(result, selection=selection)
        note = f"axis {log.name!r}: {why}; give --friction coulomb or asymmetric for IDIM-IV"
        return dataclasses.replace(result, warnings=(*result.warnings, note)), why
    result = identify_idim_iv(
        log,
        log.reference,
        controller=controller,
        k=ls_options["k"],
        friction=chosen,
        cutoff_hz=ls_options["cutoff_hz"],
        zero_velocity=ls_options["zero_velocity"],
        input_timing=ls_options["input_timing"],
        tolerance=ls_options["tolerance"],
        selection=selection,
    )
    return result, None


def _loop_bias_warning(evidence: LoopEvidence, log: AxisLog) -> str:
    """The closed-loop warning of a least-squares fit, with the remedy this log allows."""
    if log.reference is not None:
        remedy = "the default estimator with the reference given (--estimator auto or iv)"
    else:
        remedy = (
            "the consistent estimator: give the loop's reference (--reference-col) and its "
            "controller (--controller) for IDIM-IV"
        )
    return (
        f"{evidence.reason()}: IDIM-LS regresses the force on the measured output, whose "
        f"noise the loop feeds back into u, so its estimates carry a loop bias (small when the "
        f"noise is small); {remedy}"
    )


def _no_two_mass(log: AxisLog, reason: str) -> DataError:
    """``model="two-mass"`` for an axis IDIM identifies (docs/identification.md)."""
    return DataError(
        f"axis {log.name!r}: --model two-mass needs a compressed response (a log of the "
        f"test signal or of the reciprocating protocol); this axis was identified by IDIM "
        f"({reason}), whose rows carry the motor's inverse dynamics only"
    )


def _coulomb_block(parameters: Any) -> dict[str, Any]:
    """model.json ``friction`` of a Coulomb fit made outside IDIM's families (compression)."""
    block: dict[str, Any] = {"family": "coulomb", "parameters": {}}
    block.update(at_bound=[], violations=[])
    for name in ("B", "Fc", "offset"):
        block["parameters"][name] = float(getattr(parameters, name))
        block["parameters"][f"{name}_stderr"] = parameters.stderr(name)
    try:
        block["curve"] = FrictionCurve.coulomb(
            B=parameters.B, Fc=parameters.Fc, offset=parameters.offset
        ).to_dict()
    except ValueError:
        block["curve"] = None
    return block


def _with_rest_check(
    log: AxisLog,
    result: TspResult | IdimResult | IvResult,
    *,
    k: float,
    friction: bool,
    warnings: tuple[str, ...],
    diagnostics: dict[str, Any],
) -> tuple[tuple[str, ...], dict[str, Any]]:
    """Add how much of the log the axis spent at rest (a sticking axis fails the quality check)."""
    from ._rest import rest_check

    fit = getattr(result, "friction_fit", result)
    excluded = negligible = None
    if friction and fit is not None:
        excluded = fit.excluded_rows / max(fit.excluded_rows + fit.n_rows, 1)
        if fit.near_zero_share is not None:
            # Rows near zero velocity, also where every row was fitted after all.
            excluded = max(excluded, fit.near_zero_share)
        negligible = fit.friction_negligible
    measured = result.rest if isinstance(result, IdimResult) else None
    check = rest_check(
        log, excluded_share=excluded, friction_negligible=negligible, measured=measured
    )
    diagnostics = {**diagnostics, "rest_check": check.to_dict()}
    if check.failed:
        rms_force = abs(k) * float(np.sqrt(np.mean(log.u**2)))
        warnings = (*warnings, check.warning(friction=result.Fc, drive_force=rms_force))
    return warnings, diagnostics


def _doubts(log: AxisLog) -> dict[str, Any]:
    """``{"log_doubts": [...]}`` when the log's figures are implausible (each fails the
    quality check, :func:`smcid.identify._quality.quality_failures`), else nothing."""
    return {"log_doubts": list(log.doubts)} if log.doubts else {}


def _is_protocol(excitation: Any) -> bool:
    """``excitation`` is a reciprocating protocol (without importing sigcomp otherwise)."""
    if excitation is None:
        return False
    from smcid.sigcomp._protocol import ReciprocatingProtocol

    return isinstance(excitation, ReciprocatingProtocol)


def _closed_loop_axis(
    log: AxisLog,
    protocol: ReciprocatingProtocol,
    *,
    k: float,
    friction: bool,
    family: str,
    units: dict[str, str],
    model: str,
) -> AxisModel:
    """The model of a reciprocating-protocol log (:mod:`smcid.identify._closed_loop`)."""
    from ._closed_loop import identify_closed_loop
    from ._flexible import closed_loop_flexibility

    result = identify_closed_loop(log, protocol, k=k, friction=friction)
    _check_finite(log.name, result)
    step = closed_loop_flexibility(log, protocol, result, k=k, model=model)
    used = result.used_periods
    reason = (
        f"reciprocating protocol found at sample {result.start}: indirect closed-loop "
        f"compression over {len(used)} of {len(result.periods)} periods in "
        f"{len({p.stroke for p in used})} strokes, each keeping one velocity sign"
    )
    warnings = (*log.warnings, *result.warnings)
    if family not in ("coulomb", "auto", "none"):
        warnings = (
            *warnings,
            f"friction={family!r} applies to the inverse-model fit; the reciprocating "
            f"protocol's compression models Coulomb friction and offset only",
        )
    return AxisModel(
        name=log.name,
        method="sigcomp",
        k=k,
        parameters=step.parameters,
        delay_s=step.delay_s,
        fit_percent=step.fit_percent,
        fs_hz=log.fs_hz,
        n_samples=log.n_samples,
        units=units,
        warnings=(*warnings, *step.notes),
        method_reason=reason,
        diagnostics={**result.diagnostics(), **_doubts(log), "rigidity": step.check.to_dict()},
        input_unit=log.input_unit,
        flexible=step.flexible,
        friction=_coulomb_block(step.parameters) if friction else None,
    )


def _compression(
    log: AxisLog, excitation: ExcitationSignal, reason: str, **options: Any
) -> tuple[TspResult, str, str]:
    """The signal-compression estimate, and the method and reason it amounts to.

    When the velocity reverses and Coulomb friction is significant, :func:`identify_tsp`
    answers with the joint time-domain fit: that is an IDIM regression, and is recorded so.
    """
    from ._tsp import identify_tsp

    try:
        result = identify_tsp(log, excitation, **options)
    except InsufficientExcitationError as exc:
        # The compression's own messages speak of the response; say whose it is.
        text = str(exc)
        if text.startswith("axis "):
            raise
        raise InsufficientExcitationError(f"axis {log.name!r}: {text}") from None
    if result.estimator != "joint_time_domain":
        return result, "sigcomp", reason
    return (
        result,
        "idim",
        reason + "; the velocity reverses and Coulomb friction is significant, so the joint "
        "time-domain fit (IDIM regression on this log) replaced the compression fit",
    )


def _check_finite(axis: str, result: TspResult | IdimResult | IvResult) -> None:
    """DataError for a non-finite estimate: model.json holds finite numbers or null only."""
    result.parameters.check_finite(axis)
    for key in ("delay_s", "fit_percent"):
        value = getattr(result, key)
        if not math.isfinite(value):
            raise DataError(f"axis {axis!r}: the estimate {key}={value} is not finite")


def identify_logs(
    logs: Sequence[AxisLog],
    *,
    gains: Sequence[float | None] | None = None,
    controllers: Sequence[Controller | None] | None = None,
    **options: Any,
) -> IdentifiedModel:
    """Identify every axis of a log with the same options (see :func:`identify_axis`).

    ``gains`` gives each axis its drive gain k, in the order of ``logs`` (``gain=`` in
    ``options`` gives all axes the same one); ``controllers`` each axis its loop's controller
    likewise (``controller=`` all axes the same one).

    The axes are independent, so they run in a thread pool of up to one thread per CPU (the
    heavy parts, numpy's FFTs, einsum and ufunc passes, release the GIL), each with one BLAS
    thread while it runs. The results are the same as one after the other; a failing axis
    raises its error as it would alone (the first in axis order).

    Parameters
    ----------
    logs : sequence of AxisLog
        Validated logs, one per axis.
    gains : sequence of float or None, optional
        Drive gain k of each axis (N·m or N per input unit), in the order of ``logs``; None for
        an axis identified per unit input. Not with ``gain=`` in ``options``.
    **options
        Keyword options of :func:`identify_axis`, the same for every axis.

    Returns
    -------
    IdentifiedModel
        One :class:`AxisModel` per log, in the order of ``logs``; ``to_dict()`` is model.json.
    """
    if gains is not None:
        if len(gains) != len(logs):
            raise DataError(f"{len(gains)} gain(s) for {len(logs)} axes: give one per axis")
        if "gain" in options:
            raise DataError("give gain= (all axes) or gains= (one per axis), not both")
    if controllers is not None:
        if len(controllers) != len(logs):
            raise DataError(
                f"{len(controllers)} controller(s) for {len(logs)} axes: give one per axis"
            )
        if "controller" in options:
            raise DataError("give controller= (all axes) or controllers= (one per axis), not both")
    per_axis = [None] * len(logs) if gains is None else list(gains)
    laws = [None] * len(logs) if controllers is None else list(controllers)

    def one(log: AxisLog, gain: float | None, law: Controller | None) -> AxisModel:
        extra: dict[str, Any] = {} if gains is None else {"gain": gain}
        if controllers is not None:
            extra["controller"] = law
        return identify_axis(log, **options, **extra)

    workers = min(len(logs), os.cpu_count() or 1)
    if workers <= 1:
        return IdentifiedModel(axes=tuple(map(one, logs, per_axis, laws)))
    from threadpoolctl import threadpool_limits

    # One BLAS thread per axis thread: OpenBLAS's own threads, spinning beside the pool's,
    # oversubscribe the cores and slow the whole pool down (bench/bench_identify.py shows it).
    with threadpool_limits(limits=1, user_api="blas"), ThreadPoolExecutor(workers) as pool:
        axes = tuple(pool.map(one, logs, per_axis, laws))
    return IdentifiedModel(axes=axes)


def _lowest_data_cutoff_hz(log: AxisLog) -> float:
    """The lowest cut-off chosen from data for ``log``, Hz: its filters' edges take at most
    half the log; a log too short for it at the highest data-driven cut-off is refused."""
    lowest = 2.0 * lowest_cutoff_hz(log.n_samples, log.fs_hz)
    highest = MAX_CUTOFF_SHARE * log.fs_hz
    if lowest > highest:
        needed = math.ceil(2.0 * lowest_cutoff_hz(1, log.fs_hz) / highest)
        raise InsufficientExcitationError(
            f"axis {log.name!r}: {log.n_samples} samples are too short for IDIM: at its highest "
            f"cut-off chosen from data, {highest:g} Hz, the filters' edges would take more than "
            f"half the log; use a log of at least {needed} samples, or give the cut-off "
            f"(--cutoff-hz)"
        )
    return lowest
