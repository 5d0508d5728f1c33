"""Output-error refinement: the axis parameters whose open-loop simulation follows the log.

IDIM (docs/method.md §6) minimizes the *force* error of the inverse model; an open-loop
simulation of the position is dominated by what the force error weighs little: the viscous
slope and Coulomb levels that set the steady velocity, which the position integrates. The
output-error fit (Ljung, *System Identification*, 2nd ed., §7.3) minimizes the position error
of the model simulated from the logged input with the exact stick-slip of
:mod:`smcid.identify._stickslip`, started from an identified model (docs/identification.md,
"Output-error refinement").

A single simulation of a whole closed-loop log is a poor criterion: its position drifts, and
its cost has long flat valleys in which the fit stops where its start was. The fit is by
**multiple shooting** instead (Bock & Plitt 1984): the log is cut into contiguous windows of
about four mechanical time constants (:data:`WINDOW_TIME_CONSTANTS`), each simulated from its
own measured state (position and velocity of a least-squares parabola through the
:data:`INIT_SAMPLES` samples before it, the state the benchmark convention of ``smcid compare
--simulate`` takes), and the position errors of all windows are minimized together (bounded
least squares: J > 0, friction levels and slopes >= 0). Drift cannot build up over more than
a window. The window length is a choice, so a refit on windows half as long checks how much
the estimate depends on it.

Standard errors are cluster-robust (the sandwich estimate with each window a cluster, Liang &
Zeger 1986): a window's residuals are strongly correlated (a velocity error integrates), so
the textbook ``s^2 (J'J)^-1`` would claim far too much; the windows are taken as independent.

The position error of the exact stick-slip simulation is piecewise smooth in the parameters
(each stop moves with them) and a gradient method stalls on its kinks; the fit descends the
smoothed-sign model of :mod:`smcid.identify._smooth_shooting` instead, each window's initial
velocity a free parameter (a velocity measured from noisy positions, held fixed, biases J), and
everything the fit is judged by is scored with the exact simulation from the measured states.

Whether the refined parameters predict better is decided on the log itself by block
cross-validation: each of :data:`FOLDS` contiguous blocks of windows held out in turn, fitted on
the others, and scored against the starting model on the held-out windows; the refinement is
taken when the held-out squared error is lower by :data:`MIN_GAIN` and a one-sided paired
t-test over the windows (of the log of each window's error ratio) is significant at
:data:`ALPHA` (the rule of :mod:`smcid.identify._friction_selection`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize, sparse, stats

from smcid._common.errors import DataError

from ._friction import FrictionCurve
from ._logs import AxisLog
from ._model import AxisModel
from ._parameters import ParameterEstimate
from ._smooth_shooting import smoothing_speed
from ._tolerance import Tolerance

#: Duration of a shooting window in mechanical time constants J/B of the starting model: the
#: velocity settles within a window (98 % after 4 J/B), so each window weighs the steady
#: velocity balance (B, Fc), which the position integrates, and not only the inertia.
WINDOW_TIME_CONSTANTS = 4.0
#: Samples before a window its initial state is fitted on (the benchmark convention).
INIT_SAMPLES = 20
#: Most windows the default length makes (longer windows beyond it): the fit's cost grows
#: with their count, each carrying its initial velocity as a parameter.
MAX_WINDOWS = 24
#: Contiguous blocks of windows the cross-validation holds out in turn.
FOLDS = 4
#: Shooting windows the fit needs (the folds of at least 3).
MIN_WINDOWS = 3 * FOLDS
#: Smallest relative reduction of the held-out squared error for the refinement to be taken.
MIN_GAIN = 0.01
#: One-sided significance of the paired test over the held-out windows.
ALPHA = 0.01
#: Standard errors a refit on half-length windows may move a parameter by (with its tolerance).
MAX_MOVE_SIGMAS = 3.0
#: The parameters fitted for each friction family (the first is always J; the families are
#: :data:`smcid.identify._refinement.FAMILIES`).
PARAMETERS = {
    "none": ("J", "B"),
    "coulomb": ("J", "B", "Fc", "offset"),
    "asymmetric": ("J", "Fv_pos", "Fv_neg", "Fc_pos", "Fc_neg"),
}
#: The tolerance (:class:`~smcid.identify.Tolerance`) that applies to each parameter.
_TOLERANCE_OF = {"J": "J", "B": "B", "Fv_pos": "B", "Fv_neg": "B", "Fc": "Fc", "Fc_pos": "Fc",
                 "Fc_neg": "Fc", "offset": "offset"}  # fmt: skip
#: Parameters that may take any sign (the others are bounded below by 0, J above 0).
_FREE = ("offset",)


@dataclass(frozen=True)
class OutputErrorFit:
    """The output-error refinement of one axis model (:func:`refine_output_error`).

    Attributes
    ----------
    family : str
        The friction family refined (``"none"``, ``"coulomb"`` or ``"asymmetric"``).
    names : tuple of str
        The fitted parameters (J first).
    values, stderr : tuple of float
        Their refined values and cluster-robust one-sigma standard errors (units of the model:
        kg·m² or kg, N·m·s/rad or N·s/m, N·m or N).
    start : tuple of float
        The starting model's values of the same parameters.
    at_bound : tuple of str
        Parameters that ended at a physical bound (0).
    window_s : float
        Shooting-window duration, s.
    n_windows : int
        Windows the fit used.
    rmse, start_rmse : float
        RMS position error over the windows of the refined and of the starting model, in the
        output's unit (rad or m).
    cv_gain : float
        Relative reduction of the held-out windows' squared error against the start (two-fold
        block cross-validation).
    cv_t : float
        One-sided paired t statistic of that reduction over the windows (of the log of each
        window's ratio of squared errors).
    cv_critical_t : float
        The t it has to exceed (:data:`ALPHA`).
    window_moves : dict
        Per parameter, the move of a refit on windows half as long: ``move`` (its unit),
        ``sigmas`` (standard errors) and ``limit`` (the tolerance's immaterial move); empty
        when the cross-validation or a bound already rejects the refinement.
    taken : bool
        The refinement predicts the held-out windows better (gain >= :data:`MIN_GAIN` and t
        significant), no parameter is at a bound and none moves on half-length windows by
        more than :data:`MAX_MOVE_SIGMAS` standard errors and its tolerance together.
    reason : str
        Why it was taken or not, one sentence.
    """

    family: str
    names: tuple[str, ...]
    values: tuple[float, ...]
    stderr: tuple[float, ...]
    start: tuple[float, ...]
    at_bound: tuple[str, ...]
    window_s: float
    n_windows: int
    rmse: float
    start_rmse: float
    cv_gain: float
    cv_t: float
    cv_critical_t: float
    window_moves: dict[str, dict[str, float | None]]
    taken: bool
    reason: str

    def curve(self) -> FrictionCurve:
        """The refined friction curve."""
        return _curve(self.family, np.asarray(self.values))

    def to_dict(self) -> dict[str, Any]:
        """model.json ``diagnostics.output_error`` (docs/formats.md)."""
        return {
            "family": self.family,
            "parameters": {
                **{n: float(v) for n, v in zip(self.names, self.values, strict=True)},
                **{f"{n}_stderr": _finite(s) for n, s in zip(self.names, self.stderr, strict=True)},
            },
            "start": {n: float(v) for n, v in zip(self.names, self.start, strict=True)},
            "stderr_kind": "cluster-robust over the shooting windows",
            "at_bound": list(self.at_bound),
            "window_s": self.window_s,
            "n_windows": self.n_windows,
            "rmse": self.rmse,
            "start_rmse": self.start_rmse,
            "cv_gain": self.cv_gain,
            "cv_t": _finite(self.cv_t),
            "cv_critical_t": self.cv_critical_t,
            "window_moves": self.window_moves,
            "taken": self.taken,
            "reason": self.reason,
        }

    def apply(self, model: AxisModel) -> AxisModel:
        """``model`` with the refined parameters (J, B, Fc, offset and the friction block), and
        this record in ``diagnostics.output_error``; ``model`` itself when not :attr:`taken`
        (the record added all the same)."""
        diagnostics = {**(model.diagnostics or {}), "output_error": self.to_dict()}
        if not self.taken:
            return dataclasses.replace(model, diagnostics=diagnostics)
        value = dict(zip(self.names, self.values, strict=True))
        sigma = dict(zip(self.names, self.stderr, strict=True))
        curve = self.curve()
        if self.family == "asymmetric":
            # The identifiable combinations (docs/identification.md, "Friction families"):
            # B the mean slope, Fc and offset from the two levels C+ = Fc + offset and
            # C- = Fc - offset.
            B = 0.5 * (value["Fv_pos"] + value["Fv_neg"])
            Fc = 0.5 * (value["Fc_pos"] + value["Fc_neg"])
            offset = 0.5 * (value["Fc_pos"] - value["Fc_neg"])
            B_se = 0.5 * math.hypot(sigma["Fv_pos"], sigma["Fv_neg"])
            Fc_se = offset_se = 0.5 * math.hypot(sigma["Fc_pos"], sigma["Fc_neg"])
        else:
            B, B_se = value["B"], sigma["B"]
            Fc, Fc_se = value.get("Fc", 0.0), sigma.get("Fc")
            offset, offset_se = value.get("offset", 0.0), sigma.get("offset")
        parameters = ParameterEstimate(
            J=value["J"], B=B, Fc=Fc, offset=offset, J_stderr=sigma["J"], B_stderr=B_se,
            Fc_stderr=Fc_se, offset_stderr=offset_se,
        )  # fmt: skip
        friction = dict(model.friction or {"family": self.family})
        friction["parameters"] = {
            **{n: value[n] for n in self.names[1:]},
            **{f"{n}_stderr": _finite(sigma[n]) for n in self.names[1:]},
        }
        friction["curve"] = curve.to_dict()
        friction["at_bound"] = list(self.at_bound)
        return dataclasses.replace(model, parameters=parameters, friction=friction,
                                   diagnostics=diagnostics)  # fmt: skip


def refine_output_error(
    log: AxisLog,
    model: AxisModel,
    *,
    window_s: float | None = None,
    tolerance: Tolerance | None = None,
) -> OutputErrorFit:
    """Refine ``model`` on ``log`` by a multiple-shooting output-error fit (see the module).

    Parameters
    ----------
    log : AxisLog
        A position log (rad or m) of the axis, the one the model was identified on.
    model : AxisModel
        The starting model (an IDIM estimate); its friction family (``none``, ``coulomb`` or
        ``asymmetric``), gain k, delay and input timing are kept.
    window_s : float, optional
        Shooting-window duration, s (> 0; the log must hold :data:`MIN_WINDOWS` of them);
        default :data:`WINDOW_TIME_CONSTANTS` J/B of the model, lengthened to make at most
        :data:`MAX_WINDOWS` windows and shortened to make at least :data:`MIN_WINDOWS`.
    tolerance : Tolerance, optional
        The materiality of a parameter's move on half-length windows (default 1 %).

    Returns
    -------
    OutputErrorFit
        The refined parameters with cluster-robust standard errors, the cross-validation's
        verdict; :meth:`OutputErrorFit.apply` gives the model.

    Raises
    ------
    DataError
        A velocity log, a family without an output-error fit (stribeck), a log too short for
        the windows, a bad ``window_s``.
    """
    if log.output_kind != "position":
        raise DataError(
            f"axis {log.name!r}: the output-error refinement simulates the position; this log's "
            f"output is a {log.output_kind}"
        )
    family = model.friction_family
    if family not in PARAMETERS:
        raise DataError(
            f"axis {log.name!r}: the output-error refinement fits the families "
            f"{', '.join(PARAMETERS)}; the model's is {family!r}"
        )
    delay = max(0, round(model.delay_s * log.fs_hz))
    first = max(INIT_SAMPLES, delay)
    length, n_windows = _window_length(log, model, first, window_s)
    names = PARAMETERS[family]
    start = _start_vector(model, family)
    scale = np.maximum(np.abs(start), 1e-6 * abs(start[0]))
    lower = np.array([-np.inf if n in _FREE else 0.0 for n in names])
    lower[0] = 1e-6 * start[0]

    def fit(windows: _Windows, rows: np.ndarray, begin: np.ndarray) -> tuple:
        return _fit(windows, family, rows, np.maximum(begin, lower), lower, scale)

    windows = _Windows(log, model, first, length, n_windows, delay)
    every = np.arange(n_windows)
    values, speeds = fit(windows, every, start)
    smooth_residual = windows.residuals(family, values, every, speeds, smooth=True)
    stderr = _cluster_stderr(windows, family, values, speeds, smooth_residual, scale)
    # Scored as compare --simulate scores: exact stick-slip, from the measured states.
    residual = windows.residuals(family, values, every)
    start_residual = windows.residuals(family, start, every)
    # Block cross-validation: each of FOLDS contiguous blocks of windows held out in turn,
    # both models scored from the measured states (the convention of compare --simulate).
    held_new = np.empty(n_windows)
    held_old = np.sum(start_residual**2, axis=1)
    for test in np.array_split(every, FOLDS):
        train = np.setdiff1d(every, test)
        trained, _ = fit(windows, train, values)
        held_new[test] = np.sum(windows.residuals(family, trained, test) ** 2, axis=1)
    gain = 1.0 - float(held_new.sum() / held_old.sum()) if held_old.sum() > 0 else 0.0
    t = _paired_t(held_old, held_new)
    critical = float(stats.t.ppf(1.0 - ALPHA, n_windows - 1))
    at_bound = tuple(
        n for n, v, lo in zip(names, values, lower, strict=True)
        if n not in _FREE and v <= lo + 1e-9 * scale[names.index(n)]
    )  # fmt: skip
    # The window length is a choice: refit on windows half as long (where it matters).
    half = length // 2
    window_failures = []
    window_moves = {}
    predicts = gain >= MIN_GAIN and t > critical and not at_bound
    if predicts:
        halves = _Windows(log, model, first, half, (log.n_samples - first) // half, delay)
        moved, _ = fit(halves, np.arange(halves.count), values)
    force_rms = float(np.sqrt(np.mean((model.k * np.asarray(log.u, dtype=float)) ** 2)))
    tolerance = tolerance or Tolerance()
    for i, name in enumerate(names if predicts else ()):
        move = float(moved[i] - values[i])
        sigmas = abs(move) / stderr[i] if stderr[i] > 0 else math.inf
        limit = tolerance.limit(_TOLERANCE_OF[name], values[i], force_rms)
        window_moves[name] = {"move": move, "sigmas": _finite(sigmas), "limit": limit}
        if sigmas > MAX_MOVE_SIGMAS and abs(move) > limit:
            window_failures.append(f"{name} by {abs(move):.3g} ({sigmas:.1f} standard errors)")
    taken = predicts and not window_failures
    reason = _reason(gain, t, critical, at_bound, window_failures, half / log.fs_hz)
    return OutputErrorFit(
        family=family,
        names=names,
        values=tuple(float(v) for v in values),
        stderr=tuple(float(s) for s in stderr),
        start=tuple(float(v) for v in start),
        at_bound=at_bound,
        window_s=length / log.fs_hz,
        n_windows=int(n_windows),
        rmse=float(np.sqrt(np.mean(residual**2))),
        start_rmse=float(np.sqrt(np.mean(start_residual**2))),
        cv_gain=gain,
        cv_t=t,
        cv_critical_t=critical,
        window_moves=window_moves,
        taken=bool(taken),
        reason=reason,
    )


def _fit(
    windows: _Windows,
    family: str,
    rows: np.ndarray,
    begin: np.ndarray,
    lower: np.ndarray,
    scale: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The parameters and the windows' initial velocities minimizing the smoothed model's
    position error over the windows ``rows`` (bounded trust-region least squares)."""
    # The windows' initial velocities are free (multiple shooting): a velocity measured
    # from noisy positions, held fixed, would bias J down (its error decays with J/B).
    n_par = begin.size
    speed_scale = max(float(np.max(np.abs(windows.v0))), 1e-12)
    solution = optimize.least_squares(
        lambda x: windows.residuals(family, x[:n_par], rows, x[n_par:], smooth=True).ravel(),
        np.concatenate([begin, windows.v0[rows]]),
        jac=lambda x: sparse.csr_matrix(
            _jacobian(windows, family, x[:n_par], x[n_par:], rows, scale)
        ),
        bounds=(np.concatenate([lower, np.full(rows.size, -np.inf)]), np.inf),
        x_scale=np.concatenate([scale, np.full(rows.size, speed_scale)]),
        method="trf",
        tr_solver="lsmr",
    )
    return solution.x[:n_par], solution.x[n_par:]


def _window_length(
    log: AxisLog, model: AxisModel, first: int, window_s: float | None
) -> tuple[int, int]:
    """The shooting windows' length (samples) and count (see :func:`refine_output_error`)."""
    if window_s is None:
        settle = WINDOW_TIME_CONSTANTS * model.J / model.B if model.B > 0 else math.inf
        span = (log.n_samples - first) / log.fs_hz
        window_s = min(max(settle, span / MAX_WINDOWS), span / MIN_WINDOWS)
    elif not (isinstance(window_s, int | float) and math.isfinite(window_s) and window_s > 0):
        raise DataError(f"window_s={window_s!r} must be a finite number > 0 (seconds)")
    length = int(window_s * log.fs_hz)
    n_windows = (log.n_samples - first) // max(length, 1)
    if length < 10 or n_windows < MIN_WINDOWS:
        raise DataError(
            f"axis {log.name!r}: {log.n_samples} samples hold {n_windows} windows of "
            f"{window_s:g} s; the output-error refinement needs {MIN_WINDOWS} of at least 10 "
            f"samples"
        )
    return length, n_windows


def _paired_t(held_old: np.ndarray, held_new: np.ndarray) -> float:
    """One-sided paired t of the held-out windows' error reduction, on the log of each
    window's ratio: a window's squared error scales with its motion, and one window far
    from rest would carry a difference of the errors alone."""
    tiny = 1e-300 + 1e-12 * float(np.max(held_old, initial=0.0))
    diff = np.log(held_old + tiny) - np.log(held_new + tiny)
    spread = float(np.std(diff, ddof=1))
    return float(np.mean(diff) / (spread / math.sqrt(diff.size))) if spread > 0 else math.inf


def _reason(
    gain: float, t: float, critical: float, at_bound: tuple, failures: list, half_s: float
) -> str:
    """Why the refinement was taken or not, one sentence."""
    if at_bound:
        return f"not taken: {', '.join(at_bound)} at the physical bound 0"
    if failures:
        return (
            f"not taken: the estimate depends on the window length (on {half_s:g} s "
            f"windows {'; '.join(failures)} moved beyond the tolerance)"
        )
    if gain >= MIN_GAIN and t > critical:
        return (
            f"predicts the held-out windows {100 * gain:.1f} % better than the start "
            f"(paired t = {t:.2f} > {critical:.3f})"
        )
    return (
        f"not taken: the held-out windows' squared error is {100 * gain:.1f} % lower than "
        f"the start's (paired t = {t:.2f}; needs {100 * MIN_GAIN:g} % and t > {critical:.3f})"
    )


class _Windows:
    """The shooting windows of a log: their held forces, measured positions and start states."""

    def __init__(
        self, log: AxisLog, model: AxisModel, first: int, length: int, count: int, delay: int
    ):
        force = model.k * np.asarray(log.u, dtype=float)
        if model.input_timing == "sample":
            # The "sample" convention of smcid compare --simulate: the force k u[n] taken half
            # a sample early (docs/identification.md, "Input timing").
            force = np.concatenate([0.5 * (force[:-1] + force[1:]), force[-1:]])
        begins = first + length * np.arange(count)
        self.ts_s = 1.0 / log.fs_hz
        self.count = int(count)
        self.length = int(length)
        self.force = np.stack([force[b - delay : b - delay + length] for b in begins])
        self.measured = np.stack([log.y[b : b + length] for b in begins])
        t = np.arange(INIT_SAMPLES, dtype=float) - INIT_SAMPLES
        q0, v0 = [], []
        for b in begins:
            c = np.polyfit(t, log.y[b - INIT_SAMPLES : b], 2)
            q0.append(c[2])
            v0.append(c[1] * log.fs_hz)
        self.q0 = np.asarray(q0)
        self.v0 = np.asarray(v0)
        self.eps = smoothing_speed(log.y, log.fs_hz)

    def residuals(
        self,
        family: str,
        p: np.ndarray,
        rows: np.ndarray,
        v0: np.ndarray | None = None,
        *,
        smooth: bool = False,
    ) -> np.ndarray:
        """Measured minus simulated position of the windows ``rows``, shape (len(rows), n);
        the windows start from their measured velocities, or from ``v0`` (one per row). The
        simulation is the exact stick-slip one, or with ``smooth`` the smoothed-sign model the
        fit descends (:mod:`smcid.identify._smooth_shooting`)."""
        from ._smooth_shooting import simulate_smooth_batch, substeps
        from ._stickslip import kernel_vector, simulate_held_batch

        speeds = self.v0[rows] if v0 is None else v0
        with np.errstate(all="ignore"):
            try:
                vec = kernel_vector(p[0], _curve(family, p))
            except ValueError:  # J not > 0: no motion to compare
                return np.full((rows.size, self.length), 1e6 * np.max(np.abs(self.measured)))
            if smooth:
                sub = substeps(vec, self.eps, self.ts_s)
                q = simulate_smooth_batch(
                    self.force[rows], vec, eps=self.eps, ts_s=self.ts_s, sub=sub,
                    q0=self.q0[rows], v0=speeds,
                )  # fmt: skip
            else:
                q, _ = simulate_held_batch(
                    self.force[rows], vec, ts_s=self.ts_s, q0=self.q0[rows], v0=speeds
                )
        out = self.measured[rows] - q
        return np.where(np.isfinite(out), out, 1e6 * np.max(np.abs(self.measured)) + 1.0)


def _curve(family: str, p: np.ndarray) -> FrictionCurve:
    if family == "asymmetric":
        return FrictionCurve(
            Fc_pos=float(p[3]), Fc_neg=float(p[4]), Fv_pos=float(p[1]), Fv_neg=float(p[2])
        )
    if family == "coulomb":
        return FrictionCurve.coulomb(B=float(p[1]), Fc=float(p[2]), offset=float(p[3]))
    return FrictionCurve.coulomb(B=float(p[1]), Fc=0.0, offset=0.0)


def _start_vector(model: AxisModel, family: str) -> np.ndarray:
    if family == "asymmetric":
        curve = model.friction_curve()
        # Levels carrying the offset (C± = Fc± ± offset), as the asymmetric fit reports them.
        return np.array(
            [model.J, curve.Fv_pos, curve.Fv_neg, curve.Fc_pos + curve.offset,
             curve.Fc_neg - curve.offset]
        )  # fmt: skip
    if family == "coulomb":
        return np.array([model.J, model.B, max(model.Fc, 0.0), model.offset])
    return np.array([model.J, model.B])


def _jacobian(
    windows: _Windows,
    family: str,
    p: np.ndarray,
    speeds: np.ndarray,
    rows: np.ndarray,
    scale: np.ndarray,
) -> np.ndarray:
    """d(residuals)/d(p, speeds) by forward differences (steps away from the lower bounds),
    shape (len(rows) * n, p.size + len(rows)); each initial velocity moves its own window
    only, so one perturbation of all of them gives their columns."""
    base = windows.residuals(family, p, rows, speeds, smooth=True)
    columns = []
    for i in range(p.size):
        h = 1e-6 * scale[i]
        up = p.copy()
        up[i] += h
        columns.append((windows.residuals(family, up, rows, speeds, smooth=True) - base) / h)
    h = 1e-6 * max(float(np.max(np.abs(speeds))), 1e-12)
    own = (windows.residuals(family, p, rows, speeds + h, smooth=True) - base) / h
    g, n = own.shape
    jac = np.zeros((g, n, p.size + g))
    jac[:, :, : p.size] = np.stack(columns, axis=-1)
    jac[np.arange(g), :, p.size + np.arange(g)] = own
    return jac.reshape(g * n, p.size + g)


def _cluster_stderr(
    windows: _Windows,
    family: str,
    p: np.ndarray,
    speeds: np.ndarray,
    residual: np.ndarray,
    scale: np.ndarray,
) -> np.ndarray:
    """Cluster-robust standard errors of ``p``, each window a cluster, its initial velocity a
    nuisance parameter of its own."""
    g, n = residual.shape
    flat = _jacobian(windows, family, p, speeds, np.arange(g), scale)
    try:
        bread = np.linalg.inv(flat.T @ flat)
    except np.linalg.LinAlgError:
        return np.full(p.size, math.nan)
    scores = np.einsum("wsp,ws->wp", flat.reshape(g, n, -1), residual)
    cov = bread @ (scores.T @ scores) @ bread * g / max(g - 1, 1)
    return np.sqrt(np.clip(np.diag(cov)[: p.size], 0.0, None))


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None
