"""The input delay of an inverse-model fit: searched both ways, and checked when not searched.

A drive may apply u a few samples after it is logged (a transport delay: the axis lags the
input, delay d > 0, the force at sample n is k u[n - d]); a logger may also write the input
late, so that the output seems to move before the input that drives it (d < 0: acausal, the
output leads). Either way the inverse model, fitted without the delay, is biased: J by about
-d B Ts for a delay of d samples, more where the loop's phase is steep.

:func:`search_delays` fits every delay in -D..D (``--max-delay-samples D``) and keeps the best.

:func:`check_delay` runs when no delay is searched (the default): one more regressor column,
the force's derivative k u', estimates the delay tau (s) in ``k u(t) = J q'' + B q' + ... +
tau k u'(t)``, to first order in tau. The check fails, and names the remedy, when the delay is
significant (more than :data:`DELAY_SIGMAS` of its standard error), at least half a sample,
the residual's main structure (it explains more than :data:`DELAY_EXPLAINED` of the residual
variance), and material: with it, J or B would move by more than :data:`DELAY_TOLERANCE` of
their value. A half-sample shift, the wrong input timing, is below that floor: the
input-timing check (:mod:`smcid.identify._timing`) compares the two conventions instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ._leastsq import LeastSquaresFit, least_squares

if TYPE_CHECKING:
    from ._logs import AxisLog

#: Standard errors by which the delay must differ from 0 to count. In a closed loop the
#: measurement noise fed back into u leans the derivative column: on 40 clean closed-loop logs
#: of the fleet's simulator (20 with stiction) the delay it pointed to reached 9.3 standard
#: errors and 23 % of the residual variance, where 2- and 5-sample delays without friction
#: reached 13 to 300 standard errors and 37 to 99 %.
DELAY_SIGMAS = 12.0
#: Relative move of J or B that a delay must cause to fail the check.
DELAY_TOLERANCE = 0.01
#: Share of the fit's residual variance the delay must explain (see DELAY_SIGMAS).
DELAY_EXPLAINED = 0.3


@dataclass(frozen=True)
class DelayCheck:
    """The delay the fit's residual points to, when no delay was searched.

    Attributes
    ----------
    delay_samples : float
        Estimated delay of the force behind the logged input, samples (negative: the output
        leads the input).
    delay_stderr_samples : float
        Its standard error, samples.
    moves : dict
        Relative change of J and B were the delay taken into account.
    failed : bool
        Significant, at least half a sample, the residual's main structure, and material (see
        the module notes).
    explained : float
        Share of the fit's residual variance the delay explains.
    """

    delay_samples: float
    delay_stderr_samples: float
    moves: dict[str, float]
    failed: bool
    explained: float = 0.0

    def warning(self) -> str:
        """The one-line warning of a failed check, naming the remedy."""
        n = round(abs(self.delay_samples))
        moved = ", ".join(f"{k} {100 * v:+.1f} %" for k, v in self.moves.items())
        if self.delay_samples > 0:
            return (
                f"the fit points to an input delay of {self.delay_samples:.1f} samples (the axis "
                f"lags the logged input: a transport delay); taking it into account moves "
                f"{moved}: give --max-delay-samples {max(n, 1)} to fit it"
            )
        return (
            f"the output leads the logged input by {-self.delay_samples:.1f} samples "
            f"(acausal: the input is logged late, or its time stamps are shifted); taking it "
            f"into account moves {moved}: give --max-delay-samples {max(n, 1)} to fit it "
            f"(a negative delay), or log the input at the time the drive applies it"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe fields."""
        return {
            "delay_samples": self.delay_samples,
            "delay_stderr_samples": self.delay_stderr_samples,
            "moves": dict(self.moves),
            "failed": self.failed,
            "explained": self.explained,
            "sigmas": DELAY_SIGMAS,
            "explained_min": DELAY_EXPLAINED,
            "tolerance": DELAY_TOLERANCE,
        }


def search_delays(
    log: AxisLog,
    forces: list[tuple[int, np.ndarray]],
    regressor: list[np.ndarray],
    grid: np.ndarray | slice,
    names: list[str],
) -> tuple[int, np.ndarray, LeastSquaresFit, np.ndarray]:
    """The delay (samples, of ``forces``: ``(d, force at every grid row)``) whose force the
    regressor explains best; that force at the rows, its fit, and the force itself."""
    fits = [
        (d, force[grid], least_squares(regressor, force[grid], names, log.name), force)
        for d, force in forces
    ]
    return min(fits, key=lambda item: (item[2].relative_error_norm, abs(item[0])))


def check_delay(
    log: AxisLog,
    derivative: np.ndarray,
    regressor: list[np.ndarray],
    target: np.ndarray,
    names: list[str],
    fit: LeastSquaresFit,
) -> DelayCheck:
    """The delay the residual of ``fit`` points to (``derivative``: the force's derivative
    k u', filtered as the force, at the fit's rows)."""
    augmented = least_squares([*regressor, derivative], target, [*names, "tau"], log.name)
    tau, error = augmented.value("tau"), augmented.error("tau")
    moves = {
        name: (augmented.value(name) - fit.value(name)) / abs(fit.value(name))
        for name in ("J", "B")
        if fit.value(name) != 0
    }
    explained = 1.0 - (augmented.relative_error_norm / fit.relative_error_norm) ** 2
    samples = tau * log.fs_hz
    error_samples = (error or 0.0) * log.fs_hz
    failed = bool(
        abs(samples) >= 0.5
        and error_samples > 0
        and abs(samples) > DELAY_SIGMAS * error_samples
        and explained > DELAY_EXPLAINED
        and any(abs(m) > DELAY_TOLERANCE for m in moves.values())
    )
    return DelayCheck(float(samples), float(error_samples), moves, failed, float(explained))


def delay_warnings(delay: int, check: DelayCheck | None) -> tuple[str, ...]:
    """The warnings about the input delay: a failed :func:`check_delay`, or a best delay that
    is negative (searched: the output leads the logged input, named as such)."""
    if check is not None and check.failed:
        return (check.warning(),)
    if delay < 0:
        return (
            f"the best input delay is {delay} samples: the output leads the logged input "
            f"(acausal: the input is logged late, or its time stamps are shifted); the fit "
            f"takes it into account, but log the input at the time the drive applies it",
        )
    return ()
