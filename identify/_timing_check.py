"""Does the force fit better at another instant? The sensitivity check's timing refits.

IDIM regresses the force at sample n on the motion at sample n, with the input timing the
user chose (``held``: the mean of u[n-1] and u[n]; ``sample``: u[n], docs/method.md §6.6) and
the drive delay found (none by default). A drive that applies u a sample or two late, or a
log whose input is a sample where the fit assumes a held command (or the reverse), shifts the
force against the motion: J absorbs about ``B`` times the shift, and no band or row refit
sees it, since the bias does not change with them.

The residual does: the same regressor fitted to the force at the other input timing and at
one to three samples more delay (:func:`check_timing`). An alternative *fits better* when the
rows' paired differences of squared residuals favour it by more than
:data:`MAX_MOVE_SIGMAS` standard errors of their mean (the rows of the decimated grid are close
to independent) and it leaves at most :data:`MAX_RESIDUAL_RATIO` of the residual; it *matters*
when it moves J or B beyond their tolerance; and it is a *best instant* when a later shift fits
worse again. All together fail the check (cause ``"timing"``), naming the alternative; the
refits are in ``diagnostics.sensitivity.timing``. The last two conditions are what tell a
timing error from a closed loop: there the force disturbance fed back into u makes every later
force fit a little better (measured: 7-10 standard errors, but 3-8 % of the residual, growing
with the delay, on logs without a delay). A drive delay in a noisy closed loop is therefore
not caught: the disturbance hides it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ._leastsq import LeastSquaresFit, least_squares
from ._tolerance import Tolerance

#: An alternative fits better beyond this many standard errors of the mean difference...
MAX_MOVE_SIGMAS = 3.0
#: ... and leaves at most this share of the fit's residual RMS: a timing error leaves a large
#: residual the right instant removes (a wrong input timing on a clean log: 0.02; a 2-sample
#: delay: 0.4-0.5), while a loop's fed-back disturbance, or a model-class log's noise, makes
#: another instant fit only a few per cent better (measured 0.92-0.97).
MAX_RESIDUAL_RATIO = 0.9
#: Parameters whose moves make a better-fitting timing matter.
JUDGED = ("J", "B")


@dataclass(frozen=True)
class TimingRefit:
    """One alternative timing of the force and what it does.

    Attributes
    ----------
    label : str
        ``"input timing sample"``, ``"1 sample more delay"``, ...
    shift_samples : float
        How much later the alternative's force is than the fit's, samples.
    better_sigmas : float
        How much better it fits, in standard errors of the mean paired difference of the
        rows' squared residuals (negative: worse).
    moves : dict
        Relative moves of J and B (alternative over fit, minus 1).
    failed : bool
        It fits better beyond MAX_MOVE_SIGMAS and moves J or B beyond its tolerance.
    """

    label: str
    shift_samples: float
    better_sigmas: float
    moves: dict[str, float]
    failed: bool
    residual_ratio: float = 1.0

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "shift_samples": self.shift_samples,
            "better_sigmas": self.better_sigmas,
            "moves": dict(self.moves),
            "failed": self.failed,
            "residual_ratio": self.residual_ratio,
        }

    def describe(self) -> str:
        """``"the force fits better with 2 samples more delay (12.3 standard errors), which
        moves J by +4.1 %"``."""
        moved = ", ".join(f"{name} by {100 * move:+.2g} %" for name, move in self.moves.items())
        return (
            f"the force fits better with {self.label} ({self.better_sigmas:.1f} standard "
            f"errors), which moves {moved}"
        )


def check_timing(
    regressor: Sequence[np.ndarray],
    names: Sequence[str],
    target: np.ndarray,
    fit: LeastSquaresFit,
    alternatives: Sequence[tuple[str, float, np.ndarray]],
    axis: str,
    tolerance: Tolerance,
) -> tuple[TimingRefit, ...]:
    """Refit ``regressor`` to each alternative force and judge it against ``fit``.

    Parameters
    ----------
    regressor : sequence of numpy.ndarray
        The fit's columns at its rows.
    names : sequence of str
        Their parameters.
    target : numpy.ndarray
        The fit's force at the rows.
    fit : LeastSquaresFit
        The fit.
    alternatives : sequence of (str, float, numpy.ndarray)
        Label, shift (samples) and the alternative force at the rows.
    axis : str
        Axis name (messages).
    tolerance : Tolerance
        The materiality of J's and B's moves.
    """
    residual = _residual(regressor, target, fit)
    out = []
    for label, shift, force in alternatives:
        try:
            other = least_squares(regressor, force, names, axis)
        except (ValueError, ArithmeticError):
            continue
        other_residual = _residual(regressor, force, other)
        difference = residual**2 - other_residual**2
        ratio = float(np.sqrt(np.sum(other_residual**2) / max(np.sum(residual**2), 1e-300)))
        spread = float(np.std(difference, ddof=1)) if difference.size > 1 else 0.0
        mean = float(np.mean(difference))
        sigmas = mean / (spread / math.sqrt(difference.size)) if spread > 0 else 0.0
        moves = {
            name: other.value(name) / fit.value(name) - 1.0
            for name in JUDGED
            if name in fit.names and fit.value(name) != 0
        }
        material = any(
            abs(fit.value(name) * move) > tolerance.limit(name, fit.value(name), 0.0)
            for name, move in moves.items()
        )
        failed = sigmas > MAX_MOVE_SIGMAS and ratio < MAX_RESIDUAL_RATIO and material
        out.append(TimingRefit(label, shift, sigmas, moves, failed, ratio))
    return _with_a_minimum(out)


def _with_a_minimum(refits: list[TimingRefit]) -> tuple[TimingRefit, ...]:
    """Keep ``failed`` only for a refit that a later shift fits worse again: a drive delay or
    a timing error has a best instant; a closed loop's fed-back disturbance makes every later
    force fit a little better (docs/method.md §6.8), with no best instant among those tried."""
    ordered = sorted(refits, key=lambda r: r.shift_samples)
    out = []
    for i, refit in enumerate(ordered):
        later = [r.residual_ratio for r in ordered[i + 1 :]]
        minimum = bool(later) and max(later) > refit.residual_ratio
        out.append(dataclasses.replace(refit, failed=refit.failed and minimum))
    return tuple(out)


def _residual(regressor: Sequence[np.ndarray], target: np.ndarray, fit: LeastSquaresFit):
    predicted = np.zeros_like(target)
    for column, value in zip(regressor, fit.theta, strict=True):
        predicted += value * column
    return target - predicted
