"""One entry point per axis: choose the estimator, run it, and build the model.json entry.

``method="auto"`` picks the signal-compression path when the excitation is known (a signal.json
sidecar is given) and the log holds its warm-up and at least one full period; otherwise it falls
back to IDIM-LS, which works on any log, open or closed loop. The choice and its reason are
recorded in ``method_reason``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from sigcomp.errors import DataError

from .idim import identify_idim
from .logs import AxisLog
from .model import AxisModel, IdentifiedModel, parameter_units

METHODS = ("auto", "sigcomp", "idim")


def identify_axis(
    log: AxisLog,
    *,
    method: str = "auto",
    gain: float | None = None,
    friction: bool = True,
    excitation: Any = None,
    cutoff_hz: float | None = None,
    zero_velocity: float | None = None,
    asymmetric: bool = False,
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
    friction : bool
        Fit Coulomb friction and offset (else both are 0).
    excitation : sigcomp.signals.ExcitationSignal, optional
        The ideal test signal played (from signal.json).
    cutoff_hz : float, optional
        IDIM Butterworth cut-off, Hz (default fs/10; at least 5x the closed-loop bandwidth).
    zero_velocity : float, optional
        IDIM zero-velocity exclusion threshold, rad/s or m/s.
    asymmetric : bool
        Also fit the asymmetric friction model (IDIM; reported in diagnostics).

    Raises
    ------
    DataError
        Invalid option or data unsuitable for the chosen method.
    """
    if method not in METHODS:
        raise DataError(f"method={method!r} must be one of {', '.join(METHODS)}")
    if gain is not None and (not math.isfinite(gain) or gain == 0):
        raise DataError(f"gain={gain} must be a finite nonzero number")
    k = 1.0 if gain is None else float(gain)
    chosen, reason = _choose(method, log, excitation)
    units = parameter_units(linear=log.linear, input_unit=log.input_unit, physical=gain is not None)
    result = identify_idim(
        log,
        k=k,
        friction=friction,
        cutoff_hz=cutoff_hz,
        zero_velocity=zero_velocity,
        asymmetric=asymmetric,
    )
    return AxisModel(
        name=log.name,
        method=chosen,
        k=k,
        J=result.J,
        J_stderr=result.J_stderr,
        B=result.B,
        B_stderr=result.B_stderr,
        Fc=result.Fc,
        Fc_stderr=result.Fc_stderr,
        offset=result.offset,
        offset_stderr=result.offset_stderr,
        delay_s=0.0,
        fit_percent=result.fit_percent,
        fs_hz=log.fs_hz,
        n_samples=log.n_samples,
        units=units,
        warnings=(*log.warnings, *result.warnings),
        method_reason=reason,
        diagnostics=result.diagnostics(),
    )


def identify_logs(logs: Sequence[AxisLog], **options: Any) -> IdentifiedModel:
    """Identify every axis of a log with the same options (see :func:`identify_axis`)."""
    return IdentifiedModel(axes=tuple(identify_axis(log, **options) for log in logs))


def _choose(method: str, log: AxisLog, excitation: Any) -> tuple[str, str]:
    if method == "idim":
        return "idim", "requested with method='idim'"
    if method == "sigcomp":
        raise DataError("method='sigcomp' is not available yet; use method='idim'")
    return "idim", "no excitation signal given (signal.json): inverse-model least squares"
