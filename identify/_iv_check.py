"""How much the IDIM-IV estimate moves with its own choices, and whether that matters.

The instrumental-variable estimate (:mod:`smcid.identify._idim_iv`) rests on two choices of
IDIM's: the band (the Butterworth cut-off on the output) and the rows left out near zero
velocity. Both are refitted with the same instruments (the final simulation, or the reference):

- **band**: the cut-off times :data:`BAND_RATIO`. The IV is not biased by the differentiated
  noise that moves IDIM-LS with the band, so a move here is structure the model lacks inside
  the band (an unmodelled pole, a delay, a resonance);
- **zero_velocity**: the threshold times :data:`ZERO_VELOCITY_FACTOR` (the default threshold
  when every row was used): more of the rows near zero velocity left out. A move says that the
  rows kept still hold friction the model does not describe (stiction, Stribeck friction).

A move fails the check only when it is both **significant**, more than :data:`MAX_MOVE_SIGMAS`
standard errors of the move, and **material**, more than :data:`TOLERANCE` of the parameter
(J and B: of their value; Fc and the offset: of ``|Fc| + |offset|``), so an accurate estimate on
a clean log is not failed for a move at the method's resolution. The standard error of the move:
the zero-velocity refit is the same IV on fewer rows, so its variance is the difference of the
two (Hausman's); a band refit is not nested, and its move is measured against the larger of the
two standard errors. The model-error term (``model_error``, added to the statistical standard
error in ``total_stderr``) is the largest *significant* move of a refit that kept at least
:data:`MIN_ROWS_SHARE` of the rows; an insignificant move adds nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ._parameters import PARAMETER_NAMES, ParameterEstimate
from ._tolerance import Tolerance

#: The band refit's cut-off, as a share of the fit's.
BAND_RATIO = 1.0 / math.sqrt(2.0)
#: The zero-velocity refit's threshold, as a multiple of the fit's.
ZERO_VELOCITY_FACTOR = 2.0
#: A move beyond this many standard errors of the move is significant.
MAX_MOVE_SIGMAS = 3.0
#: A move beyond this share is material (Fc and offset: of |Fc| + |offset|).
TOLERANCE = {"J": 0.01, "B": 0.01, "Fc": 0.05, "offset": 0.05}
#: A refit on fewer than this share of the fit's rows adds no model error.
MIN_ROWS_SHARE = 0.5

CAUSES = {
    "band": (
        "the IV estimate depends on the band (a narrower cut-off moves it materially): the "
        "axis has structure the model lacks inside the band (an unmodelled pole, a drive delay, "
        "a resonance); a lower --cutoff-hz keeps the fit below it"
    ),
    "zero_velocity": (
        "the IV estimate depends on the rows near zero velocity (leaving more of them out moves "
        "it materially): the friction at low speed is not the model's (stiction, Stribeck "
        "friction); a larger --zero-velocity leaves them out"
    ),
}


@dataclass(frozen=True)
class IvRefit:
    """One refit: its choice, rows and estimates, and the moves from the fit in sigmas."""

    kind: str
    cutoff_hz: float
    zero_velocity: float
    n_rows: int
    estimate: ParameterEstimate
    moved_sigmas: dict[str, float]

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "kind": self.kind,
            "cutoff_hz": self.cutoff_hz,
            "zero_velocity": self.zero_velocity,
            "n_rows": self.n_rows,
            "values": {name: getattr(self.estimate, name) for name in PARAMETER_NAMES},
            "moved_sigmas": dict(self.moved_sigmas),
        }


@dataclass(frozen=True)
class IvCheck:
    """The IV's refits and what they say (``diagnostics.sensitivity`` of an IV model).

    Attributes
    ----------
    refits : tuple of IvRefit
    moved_sigmas : dict
        Largest move of each parameter, in standard errors of the move.
    model_error : dict
        Largest significant move of each parameter, in its unit.
    causes : tuple of str
        Kinds of refit (``"band"``, ``"zero_velocity"``) whose move was significant and
        material.
    """

    refits: tuple[IvRefit, ...]
    moved_sigmas: dict[str, float]
    model_error: dict[str, float]
    causes: tuple[str, ...]
    #: The moves that failed (significant and material), the largest per (kind, parameter):
    #: ``{"kind", "name", "move", "sigmas", "limit", "relative_to"}`` as IDIM-LS's check.
    failures: tuple[dict[str, Any], ...] = ()
    #: The materiality shares per parameter (of ``relative_to``).
    shares: dict[str, float] | None = None

    @property
    def failed(self) -> bool:
        return bool(self.causes)

    def warnings(self) -> list[str]:
        """One warning per cause, naming the moves that failed with their figures."""
        out = []
        for cause in self.causes:
            moves = "; ".join(
                _describe(f, (self.shares or TOLERANCE)[f["name"]])
                for f in self.failures
                if f["kind"] == cause
            )
            out.append(
                f"sensitivity check failed ({moves}): {CAUSES[cause]}; the model-error term "
                f"in diagnostics.sensitivity widens the interval"
            )
        return out

    def to_dict(self, estimate: ParameterEstimate) -> dict[str, Any]:
        """JSON-safe figures, keyed as IDIM-LS's check (:mod:`smcid.identify._sensitivity`)."""
        total = {}
        for name in PARAMETER_NAMES:
            error = estimate.stderr(name)
            total[name] = None if error is None else math.hypot(error, self.model_error[name])
        return {
            "failed": self.failed,
            "causes": list(self.causes),
            "max_move_sigmas": MAX_MOVE_SIGMAS,
            "tolerance": dict(self.shares or TOLERANCE),
            "failures": [dict(f) for f in self.failures],
            "moved_sigmas": dict(self.moved_sigmas),
            "model_error": dict(self.model_error),
            "total_stderr": total,
            "friction_negligible": None,
            "refits": [refit.to_dict() for refit in self.refits],
        }


def check_iv(
    estimate: ParameterEstimate,
    n_rows: int,
    refit: Callable[[float, float], tuple[ParameterEstimate, int] | None],
    *,
    cutoff_hz: float,
    zero_velocity: float,
    default_zero_velocity: float | None,
    tolerance: Tolerance | None = None,
    force_rms: float = 0.0,
) -> IvCheck:
    """Refit with a narrower band and more rows near zero velocity left out, and judge.

    Parameters
    ----------
    estimate : ParameterEstimate
        The IV estimate.
    n_rows : int
        Its rows.
    refit : callable
        ``refit(cutoff_hz, zero_velocity)`` -> (estimate, rows), or None where the refit is
        impossible (too few rows, singular).
    cutoff_hz : float
        The fit's cut-off, Hz.
    zero_velocity : float
        The fit's zero-velocity threshold (0: every row), rad/s or m/s.
    default_zero_velocity : float or None
        The default threshold (None without friction: no zero-velocity refit).
    tolerance : Tolerance, optional
        The user's materiality (:class:`smcid.identify._tolerance.Tolerance`: J and B of their
        value, Fc and offset of ``force_rms``); default :data:`TOLERANCE`.
    force_rms : float
        The RMS force at the fit's rows (k u's unit), for ``tolerance``.
    """
    plans = [("band", cutoff_hz * BAND_RATIO, zero_velocity)]
    if default_zero_velocity is not None:
        wider = ZERO_VELOCITY_FACTOR * zero_velocity if zero_velocity > 0 else default_zero_velocity
        plans.append(("zero_velocity", cutoff_hz, wider))
    refits, causes = [], []
    failures: dict[tuple[str, str], dict[str, Any]] = {}
    moved: dict[str, float] = {}
    model_error = {name: 0.0 for name in PARAMETER_NAMES}
    for kind, cut, threshold in plans:
        outcome = refit(cut, threshold)
        if outcome is None:
            continue
        other, rows = outcome
        sigmas = {}
        for name in PARAMETER_NAMES:
            error, refit_error = estimate.stderr(name), other.stderr(name)
            if not (error and refit_error):
                continue
            move = abs(getattr(other, name) - getattr(estimate, name))
            if kind == "band":
                spread = max(error, refit_error)
            else:
                spread = math.sqrt(abs(refit_error**2 - error**2))
            sigmas[name] = move / spread if spread > 0 else 0.0
            moved[name] = max(moved.get(name, 0.0), sigmas[name])
            significant = sigmas[name] > MAX_MOVE_SIGMAS
            if significant and rows >= MIN_ROWS_SHARE * n_rows:
                model_error[name] = max(model_error[name], move)
            if tolerance is None:
                limit = TOLERANCE[name] * _scale(estimate, name)
                relative_to = "|Fc| + |offset|" if name in ("Fc", "offset") else name
            else:
                limit = tolerance.limit(name, getattr(estimate, name), force_rms)
                relative_to = "the RMS force" if name in ("Fc", "offset") else name
            if significant and move > limit:
                if kind not in causes:
                    causes.append(kind)
                key = (kind, name)
                if key not in failures or move > failures[key]["move"]:
                    failures[key] = {
                        "kind": kind,
                        "name": name,
                        "move": move,
                        "sigmas": sigmas[name],
                        "limit": limit,
                        "relative_to": relative_to,
                    }
        refits.append(IvRefit(kind, cut, threshold, rows, other, sigmas))
    shares = dict(TOLERANCE) if tolerance is None else tolerance.to_dict()
    return IvCheck(
        tuple(refits), moved, model_error, tuple(causes), tuple(failures.values()), shares
    )


def _describe(failure: dict[str, Any], share: float) -> str:
    """``"B moved by 14.8 (7.2 % of B, 13.7 standard errors; tolerance 1 %)"``."""
    scale = failure["limit"] / share
    return (
        f"{failure['name']} moved by {failure['move']:.3g} ({100 * failure['move'] / scale:.2g} "
        f"% of {failure['relative_to']}, {failure['sigmas']:.1f} standard errors; tolerance "
        f"{100 * share:g} %)"
    )


def _scale(estimate: ParameterEstimate, name: str) -> float:
    """What a move of ``name`` is measured against for materiality."""
    if name in ("Fc", "offset"):
        return abs(estimate.Fc) + abs(estimate.offset)
    return abs(getattr(estimate, name))
