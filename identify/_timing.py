"""Which input timing the log supports: the held input (ZOH) or the input sampled at t_n.

IDIM's force at the sample instant t_n is ``k (u[n-1] + u[n]) / 2`` for a drive that holds
u[n] over the sample (``--input-timing held``), or ``k u[n]`` for a force that is continuous
and sampled (``--input-timing sample``). The two differ by half a sample: on the wrong one,
the fit acts as if the input were delayed (or advanced) by Ts/2, J moving by about B Ts/2.
The delay check (:mod:`smcid.identify._delay`) does not catch it: half a sample is its
floor.

:func:`check_timing` refits the same regressor on the other convention's force (one more
filtered column of u; the rows and the regressor are the same) and compares the two
residuals (docs/identification.md, "The input-timing check"). With ``r`` the residual of the
fit used and ``d`` the other force minus the used one, projected out of the regressor, the
other fit's residual sum of squares is ``RSS + 2 <r, d> + |d|^2``; under the convention used
(``r`` noise of standard deviation sigma) the difference has mean ``|d|^2`` and standard
deviation ``2 sigma |d|``. The statistic

    z = (RSS_used - RSS_other) / (2 sigma |d|)

is about ``-|d| / (2 sigma)`` when the convention used is right and ``+|d| / (2 sigma)``
when the other one is. The data support the other convention when ``z`` exceeds
:data:`TIMING_SIGMAS`, the one used when ``z`` is below minus that, and neither otherwise
(a log that cannot tell them apart). The delay the residual points to (the delay check's
estimate) must also sit within :data:`TIMING_DELAY_WINDOW` samples of the other
convention's half-sample: a larger delay is the delay check's to name.

The check fails (exit 3) only when the data support the other convention *and* the move it
causes matters: J or B moves by more than its tolerance (:class:`Tolerance`, 1 % by default)
and by more than :data:`TIMING_MOVE_SIGMAS` total standard errors (the statistical one with
the sensitivity check's model error): a move inside the interval already stated, or below
what any use of the model notices, is no failure, though the supported convention is still
reported (``diagnostics.timing_check``). A log that tells neither apart while the move is
material is warned of (:meth:`TimingCheck.undecided_warning`), not failed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._leastsq import LeastSquaresFit, least_squares
from ._tolerance import Tolerance

#: The residual comparison's z (see the module notes) beyond which one convention is
#: supported by the data.
TIMING_SIGMAS = 3.0
#: The delay the residual points to (samples) must be within this of the other convention's
#: half sample (+-0.5) for the timing to explain it.
TIMING_DELAY_WINDOW = 0.25
#: A move between the conventions is material when beyond the tolerance and beyond this many
#: total standard errors (outside the stated 95 % interval).
TIMING_MOVE_SIGMAS = 2.0
#: J and B: the parameters whose moves decide materiality.
TIMING_CHECKED = ("J", "B")

OTHER = {"held": "sample", "sample": "held"}


@dataclass(frozen=True)
class TimingCheck:
    """The input timing the fit's residual supports, and what the other one would move.

    Attributes
    ----------
    used : str
        The convention fitted (``"held"`` or ``"sample"``).
    supported : str
        ``"held"``, ``"sample"``, or ``"either"`` (the log does not tell them apart).
    z : float
        The residual comparison (module notes): positive favours the other convention.
    separation : float
        ``|d| / sigma``, how far apart the two conventions' forces are, in noise units (the
        z of the right convention is about ``-separation / 2``).
    delay_samples : float
        The delay the residual points to (the delay check's estimate), samples; the other
        convention sits at -0.5 (used ``held``) or +0.5 (used ``sample``).
    other : dict
        J and B fitted with the other convention.
    moves : dict
        Relative move of J and B to the other convention (other / used - 1).
    move_sigmas : dict
        Those moves in total standard errors (None where no standard error is known).
    material : bool
        The move exceeds the tolerance and :data:`TIMING_MOVE_SIGMAS` total standard errors.
    failed : bool
        The data support the other convention and the move is material.
    tolerance : dict
        The relative tolerances of J and B used.
    """

    used: str
    supported: str
    z: float
    separation: float
    delay_samples: float
    other: dict[str, float]
    moves: dict[str, float]
    move_sigmas: dict[str, float | None]
    material: bool
    failed: bool
    tolerance: dict[str, float]

    @property
    def other_timing(self) -> str:
        """The convention not fitted."""
        return OTHER[self.used]

    def warning(self) -> str:
        """The one-line warning of a failed check, naming the remedy."""
        moved = ", ".join(f"{k} {100 * v:+.1f} %" for k, v in self.moves.items())
        return (
            f"the log supports --input-timing {self.supported}, not {self.used} (the residual "
            f"is smaller with it, z = {self.z:.1f}; a half-sample shift of the input): it "
            f"moves {moved}, beyond the tolerance and the stated intervals: give "
            f"--input-timing {self.supported}"
        )

    def undecided_warning(self) -> str | None:
        """The warning of a log that cannot tell the conventions apart although the choice
        matters (not a failure: the convention used may be right), else None."""
        if not (self.material and self.supported == "either"):
            return None
        moved = ", ".join(f"{k} {100 * v:+.1f} %" for k, v in self.moves.items())
        return (
            f"the log does not tell the input timings apart (z = {self.z:.1f}), and "
            f"--input-timing {self.other_timing} would move {moved}: confirm how the drive "
            f"applies its input (held over the sample, or sampled from a continuous force)"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe fields, with the thresholds."""
        return {
            "used": self.used,
            "supported": self.supported,
            "z": self.z,
            "separation": self.separation,
            "delay_samples": self.delay_samples,
            "other": dict(self.other),
            "moves": dict(self.moves),
            "move_sigmas": dict(self.move_sigmas),
            "material": self.material,
            "failed": self.failed,
            "sigmas": TIMING_SIGMAS,
            "delay_window_samples": TIMING_DELAY_WINDOW,
            "move_sigmas_min": TIMING_MOVE_SIGMAS,
            "tolerance": dict(self.tolerance),
        }


@dataclass(frozen=True)
class TimingEvidence:
    """The residual comparison of the two conventions on the first band (before the
    sensitivity check's choices): see :func:`timing_evidence`."""

    used: str
    z: float
    separation: float
    delay_samples: float
    other: dict[str, float]
    used_values: dict[str, float]

    def supported(self) -> str:
        """``"held"``, ``"sample"`` or ``"either"``."""
        if self.z < -TIMING_SIGMAS:
            return self.used
        expected = -0.5 if self.used == "held" else 0.5
        if self.z > TIMING_SIGMAS and abs(self.delay_samples - expected) < TIMING_DELAY_WINDOW:
            return OTHER[self.used]
        return "either"


def timing_evidence(
    used: str,
    regressor: list[np.ndarray],
    target: np.ndarray,
    other_force: np.ndarray,
    names: list[str],
    fit: LeastSquaresFit,
    delay_samples: float,
    axis: str,
) -> TimingEvidence:
    """Compare the fit ``fit`` (of convention ``used``) with the same regressor's fit of
    ``other_force`` (the other convention's force at the fit's rows).

    Parameters
    ----------
    used : str
        The convention of ``fit``.
    regressor : list of ndarray
        The fit's columns at its rows.
    target : ndarray
        The force of the convention used at those rows (force units).
    other_force : ndarray
        The other convention's filtered force at the same rows (force units).
    names : list of str
        The parameter names of the columns.
    fit : LeastSquaresFit
        The fit of the convention used.
    delay_samples : float
        The delay the residual points to (the delay check's), samples.
    axis : str
        The axis name (for errors).

    Returns
    -------
    TimingEvidence
        The statistic z, the separation and the other convention's J and B.
    """
    other = least_squares(regressor, other_force, names, axis)
    r_used, r_other = _residual(regressor, target, fit), _residual(regressor, other_force, other)
    rss_used, rss_other = float(r_used @ r_used), float(r_other @ r_other)
    sigma2 = rss_used / max(target.size - len(names), 1)
    # |d|^2 where d is the other force minus the used one, projected out of the regressor:
    # the two residuals differ by d.
    d = r_other - r_used
    d2 = float(d @ d)
    z = separation = 0.0
    if d2 > 0 and sigma2 > 0:
        z = (rss_used - rss_other) / (2.0 * math.sqrt(sigma2 * d2))
        separation = math.sqrt(d2 / sigma2)
    return TimingEvidence(
        used, float(z), float(separation), float(delay_samples), _jb(other), _jb(fit)
    )


def check_timing(
    evidence: TimingEvidence,
    values: dict[str, float],
    total_stderr: dict[str, float | None],
    tolerance: Tolerance | None,
) -> TimingCheck:
    """The timing check of ``evidence`` against the final estimates ``values`` and their
    total standard errors (module notes)."""
    tolerance = Tolerance() if tolerance is None else tolerance
    moves: dict[str, float] = {}
    sigmas: dict[str, float | None] = {}
    material = False
    for name in TIMING_CHECKED:
        value = values.get(name)
        if not value:
            continue
        # The move measured on the first band applies to the final estimate (a half-sample
        # shift moves J by about B Ts / 2 whatever the band).
        move = evidence.other[name] - evidence.used_values[name]
        moves[name] = float(move / abs(evidence.used_values[name]))
        error = total_stderr.get(name)
        sigmas[name] = None if not error else float(abs(move) / error)
        limit = tolerance.limit(name, value, 0.0)
        beyond = sigmas[name] is None or sigmas[name] > TIMING_MOVE_SIGMAS
        material = material or (abs(move) > limit and beyond)
    supported = evidence.supported()
    return TimingCheck(
        used=evidence.used,
        supported=supported,
        z=evidence.z,
        separation=evidence.separation,
        delay_samples=evidence.delay_samples,
        other=dict(evidence.other),
        moves=moves,
        move_sigmas=sigmas,
        material=bool(material),
        failed=bool(material and supported == OTHER[evidence.used]),
        tolerance={name: getattr(tolerance, name) for name in TIMING_CHECKED},
    )


def _residual(regressor: list[np.ndarray], target: np.ndarray, fit: LeastSquaresFit) -> np.ndarray:
    """``target`` minus the fit's prediction from ``regressor``."""
    prediction = np.zeros_like(target, dtype=float)
    for column, value in zip(regressor, fit.theta, strict=True):
        prediction += value * column
    return target - prediction


def _jb(fit: LeastSquaresFit) -> dict[str, float]:
    return {name: float(fit.value(name)) for name in TIMING_CHECKED if name in fit.names}
