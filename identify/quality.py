"""Goodness-of-fit figures and the quality checks behind exit code 3."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .model import AxisModel

#: Below this NRMSE fit (%) a model fails the quality check.
MIN_FIT_PERCENT = 50.0
#: Above this relative standard error a parameter fails the quality check.
MAX_RELATIVE_STDERR = 0.2


def fit_percent(measured: np.ndarray, predicted: np.ndarray) -> float:
    """NRMSE fit, % (as MATLAB ``compare``): ``100 (1 - |y - ŷ| / |y - mean(y)|)``.

    Parameters
    ----------
    measured, predicted : numpy.ndarray
        Same shape, same unit; time on the last axis (flattened).

    Returns
    -------
    float
        100 for a perfect fit, 0 for the mean, negative for worse than the mean.
    """
    y = np.ravel(np.asarray(measured, dtype=float))
    y_hat = np.ravel(np.asarray(predicted, dtype=float))
    if y.shape != y_hat.shape:
        raise ValueError(f"measured has {y.size} samples, predicted {y_hat.size}")
    spread = float(np.linalg.norm(y - y.mean()))
    if spread == 0.0:
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / spread))


def quality_failures(
    axis: AxisModel,
    *,
    min_fit_percent: float = MIN_FIT_PERCENT,
    max_relative_stderr: float = MAX_RELATIVE_STDERR,
) -> list[str]:
    """Reasons an identified axis fails the quality check; an empty list when it passes.

    Checks: ``fit_percent >= min_fit_percent`` (%; an unknown fit fails), ``J_stderr/J``,
    ``B_stderr/B`` at most ``max_relative_stderr`` (an unknown standard error passes), and
    the IDIM sensitivity check (``diagnostics.sensitivity``, :mod:`identify.sensitivity`), and
    that the axis did not stick through the log (``diagnostics["rest_check"]``,
    :mod:`identify.rest`).
    """
    failures = []
    fit = axis.fit_percent
    if fit is None or not fit >= min_fit_percent:
        failures.append(f"axis {axis.name!r}: fit_percent={fit} below {min_fit_percent} %")
    sensitivity = (axis.diagnostics or {}).get("sensitivity") or {}
    if sensitivity.get("failed"):
        moves = sensitivity.get("moved_sigmas", {})
        worst = ", ".join(f"{k} {v:.1f}" for k, v in moves.items())
        failures.append(
            f"axis {axis.name!r}: sensitivity check failed ({', '.join(sensitivity['causes'])}: "
            f"estimates moved by up to {worst} standard errors)"
        )
    for key in ("J", "B"):
        value, err = getattr(axis, key), axis.parameters.stderr(key)
        if err is not None and err > max_relative_stderr * abs(value):
            failures.append(
                f"axis {axis.name!r}: {key}_stderr={err:.3g} exceeds "
                f"{100 * max_relative_stderr:g} % of {key}={value:.6g}"
            )
    rest = (axis.diagnostics or {}).get("rest_check") or {}
    if rest.get("failed"):
        failures.append(
            f"axis {axis.name!r}: the axis sticks (at rest in {100 * rest['rest_share']:.0f} % "
            "of the log): J and B are unreliable; use the reciprocating protocol"
        )
    return failures
