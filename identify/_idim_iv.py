"""The closed-loop-consistent inverse model: instrumental variables (IDIM-IV).

In closed loop the measurement noise and the drive's disturbances reach the input through the
controller, and the filtered derivatives of the measured position carry them too, so the least
squares of IDIM-LS (:mod:`smcid.identify._idim`) regress the force on columns correlated with
their own residual: a bias that more data do not remove. The instrumental-variable estimate
replaces the regressor ``X`` by instruments ``Z`` in the normal equations,

    theta = (Z^T X)^-1 Z^T y,

which is consistent when ``Z`` is correlated with ``X`` but not with the residual (Janot,
Vandanjon & Gautier 2014, "A generic instrumental variable approach for industrial robot
identification", IEEE TCST 22(1)). Two kinds of instruments (docs/identification.md):

- **simulation** (with the controller described, :mod:`smcid.identify._controller`): the current
  model is simulated in the same loop, driven by the logged reference through the controller
  (:mod:`smcid.identify._loop_sim`), and its noise-free position goes through exactly the filters
  of the measured one, giving ``Z = [q''_s, q'_s, sign(q'_s), 1]`` at the same rows. The
  estimate then updates the model and the simulation is repeated until it no longer moves
  (Janot et al.'s iteration, started from the IDIM-LS estimate);
- **reference** (only the reference logged): the filtered derivatives of the reference itself,
  one IV step. They are weaker instruments where the loop tracks loosely.

The rows, the filters and the zero-velocity exclusion are IDIM-LS's, on the measured log, so
the two estimates are comparable row for row; the IDIM-LS estimate is reported beside the IV
one (``diagnostics.iv.ls``). The covariance is the IV sandwich
``sigma^2 (Z^T X)^-1 Z^T Z (X^T Z)^-1``, with the residual's autocorrelation over the rows taken
into account (a Bartlett-weighted sum of its lags, Newey & West 1987), since the filtered
residual is not white.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from smcid._common.errors import DataError, InsufficientExcitationError

from ._controller import Controller
from ._filterbank import butterworth_power
from ._friction import FrictionCurve
from ._friction_families import FamilyFit, friction_family, physical_violations
from ._friction_selection import Selection
from ._idim import (
    _check_range,
    _design,
    _exclusion_warnings,
    _Filters,
    _grid,
    _output_columns,
    _rows,
    one_sign_note,
)
from ._idim_rows import FrictionRows, check_rows, coulomb_column, friction_rows
from ._iv_check import IvCheck, check_iv
from ._leastsq import LeastSquaresFit, least_squares, norm_of, rms_of
from ._logs import AxisLog
from ._loop_sim import replay_law, simulate_loop, tracking_rms
from ._parameters import PARAMETER_NAMES, ParameterEstimate, ParameterView
from ._tolerance import Tolerance

#: The instruments' kinds.
INSTRUMENTS = ("simulation", "reference")
#: The friction families the IV fits (docs/identification.md, "Friction families"): the
#: asymmetric one by its ``|q'|`` column, instrumented by the noise-free ``|q'|``.
IV_FAMILIES = ("none", "coulomb", "asymmetric")
#: Iterations of the simulated instruments, at most.
MAX_ITERATIONS = 12
#: The iteration has converged when no parameter moves by more than this share of its
#: standard error (nor by more than CONVERGED_RELATIVE of its value).
CONVERGED_SIGMAS = 0.02
CONVERGED_RELATIVE = 1e-6
#: Above this RMS share of the logged input, the controller does not reproduce the log's
#: input (from the logged reference and position): warned, with the figure.
CONTROLLER_MISMATCH = 0.05
#: Below this correlation between an instrument and its regressor column, the instrument is
#: weak (the IV estimate's variance grows as 1/correlation^2): warned.
WEAK_INSTRUMENT = 0.3
#: Lags of the residual's autocorrelation in the covariance: this many parallel-FIR main-lobe
#: widths of rows (the filtered residual is correlated over about one).
HAC_LOBES = 2.0


@dataclass(frozen=True)
class IvSolution:
    """One IV solve: estimates, covariance and the fit figures."""

    names: tuple[str, ...]
    theta: np.ndarray
    stderr: np.ndarray
    condition_number: float
    relative_error_norm: float
    fit_percent: float
    correlation: dict[str, float]
    covariance: np.ndarray | None = None
    residual_variance: float = 0.0

    def value(self, name: str) -> float:
        return float(self.theta[self.names.index(name)])

    def error(self, name: str) -> float:
        return float(self.stderr[self.names.index(name)])

    def as_fit(self) -> LeastSquaresFit:
        """The solution in the form of a least-squares fit (for the friction family's
        parameters and curve, :class:`~smcid.identify._friction_families.FamilyFit`)."""
        return LeastSquaresFit(
            names=self.names,
            theta=self.theta,
            stderr=self.stderr,
            condition_number=self.condition_number,
            relative_error_norm=self.relative_error_norm,
            fit_percent=self.fit_percent,
            residual_variance=self.residual_variance,
            covariance=self.covariance,
        )


@dataclass(frozen=True)
class IvResult(ParameterView):
    """IDIM-IV estimates of one axis (parameters in the units of k·u).

    Attributes
    ----------
    parameters : ParameterEstimate
        J, B, Fc and offset with their one-sigma standard errors (IV sandwich covariance).
    instruments : str
        ``"simulation"`` or ``"reference"`` (see the module notes).
    iterations : int
        Simulations run (0 for reference instruments).
    converged : bool
        The last iteration moved no parameter by more than :data:`CONVERGED_SIGMAS` of its
        standard error (always True for reference instruments).
    ls : ParameterEstimate
        The IDIM-LS estimate on the same rows, for comparison.
    cutoff_hz, decimation, zero_velocity, input_timing, n_rows, excluded_rows
        As :class:`~smcid.identify._idim.IdimResult`.
    condition_number : float
        Condition number of the column-normalised ``Z^T X``.
    relative_error_norm, fit_percent : float
        Residual norm over the force's, and the force-prediction fit (%), of the IV estimate.
    correlation : dict
        Correlation of each instrument with its regressor column over the rows.
    controller : dict or None
        The controller (:meth:`Controller.to_dict`) and how well it reproduces the logged input
        (``mismatch``: RMS share of u), and the simulated tracking error against the logged one.
    warnings : tuple of str
    near_zero_share, friction_negligible, rest
        As :class:`~smcid.identify._idim.IdimResult` (for the rest check).
    velocity_sign : int or None
        +1 or -1 when the velocity keeps that sign (Fc holds the lumped ``Fc + sign offset``).
    sensitivity : dict or None
        The refits of :mod:`smcid.identify._iv_check`, JSON-safe; None when not run.
    family : FamilyFit or None
        The friction family fitted by the IV (``"coulomb"``, ``"asymmetric"`` or ``"none"``);
        None with one velocity sign (one constant force, no family).
    selection : Selection or None
        The family's selection (IDIM-LS's cross-validation) when it was chosen from the data.
    """

    parameters: ParameterEstimate
    instruments: str
    iterations: int
    converged: bool
    ls: ParameterEstimate
    cutoff_hz: float
    decimation: int
    zero_velocity: float
    input_timing: str
    n_rows: int
    excluded_rows: int
    condition_number: float
    relative_error_norm: float
    fit_percent: float
    correlation: dict[str, float]
    controller: dict[str, Any] | None
    warnings: tuple[str, ...]
    near_zero_share: float | None = None
    friction_negligible: bool | None = None
    rest: tuple[float, float, int] | None = None
    velocity_sign: int | None = None
    sensitivity: dict[str, Any] | None = None
    delay_s: float = 0.0
    family: FamilyFit | None = None
    selection: Selection | None = None
    zero_velocity_samples_share: float | None = None
    zero_velocity_rows_share: float | None = None

    def friction(self) -> dict[str, Any] | None:
        """model.json ``friction``: the family, its parameters with standard errors (the IV's),
        the curve and the selection when chosen from the data; None without a family."""
        if self.family is None:
            return None
        out = self.family.to_dict()
        try:
            out["curve"] = self.family.curve().to_dict()
        except ValueError:
            out["curve"] = None
        if self.selection is not None:
            out["selection"] = self.selection.to_dict()
        return out

    def diagnostics(self) -> dict[str, Any]:
        """JSON-safe figures for model.json ``diagnostics`` (the IV's under ``"iv"``)."""
        iv: dict[str, Any] = {
            "instruments": self.instruments,
            "iterations": self.iterations,
            "converged": self.converged,
            "instrument_correlation": dict(self.correlation),
            "ls": self.ls.to_dict(),
        }
        if self.controller is not None:
            iv["controller"] = self.controller
        sign = {} if self.velocity_sign is None else {"velocity_sign": self.velocity_sign}
        return {
            "fit_kind": "force_prediction",
            "cutoff_hz": self.cutoff_hz,
            "decimation": self.decimation,
            "zero_velocity": self.zero_velocity,
            "input_timing": self.input_timing,
            "n_rows": self.n_rows,
            "excluded_rows": self.excluded_rows,
            "condition_number": self.condition_number,
            "relative_error_norm": self.relative_error_norm,
            "iv": iv,
            **sign,
            **{
                key: value
                for key, value in (
                    ("zero_velocity_samples_share", self.zero_velocity_samples_share),
                    ("zero_velocity_rows_share", self.zero_velocity_rows_share),
                )
                if value is not None
            },
            **({} if self.sensitivity is None else {"sensitivity": self.sensitivity}),
        }


@dataclass(frozen=True)
class _Rows:
    """The fit's rows (IDIM-LS's, on the measured log) and what builds columns at them."""

    filters: _Filters
    friction: FrictionRows | None
    grid: np.ndarray | slice
    indices: np.ndarray
    n_rows: int
    names: tuple[str, ...]
    #: The parallel FIR's response on the bank's grid, for the ``|q'|`` column of the
    #: asymmetric family (None without it).
    parallel: np.ndarray | None = None

    @property
    def one_sign(self) -> bool:
        return self.friction is not None and self.friction.one_sign

    @property
    def asymmetric(self) -> bool:
        return self.parallel is not None

    def abs_velocity(self, velocity: np.ndarray) -> np.ndarray:
        """``|q'|`` of a full-rate velocity, parallel-filtered, at every grid row (as IDIM-LS's
        :meth:`~smcid.identify._friction_columns.FrictionColumns.abs_velocity`)."""
        bank = self.filters.bank
        return bank.filter(np.abs(velocity), [(self.parallel, bank.nd)])[0]

    def columns(
        self,
        acceleration: np.ndarray,
        velocity: np.ndarray,
        coulomb: np.ndarray | None,
        abs_velocity: np.ndarray | None = None,
    ) -> list[np.ndarray]:
        """``[q'', q', sign(q'), 1]`` at the rows, in the order of :attr:`names` (and ``|q'|``
        last for the asymmetric family); with one velocity sign ``[q'', q', |sign(q')|]``, the
        constant force acting while the axis moves (as IDIM-LS)."""
        out = [acceleration[self.grid], velocity[self.grid]]
        if self.friction is not None and self.one_sign:
            out.append(np.abs(coulomb))
        elif self.friction is not None:
            out += [coulomb, np.ones(self.n_rows)]
            if self.asymmetric:
                out.append(abs_velocity[self.grid])
        return out

    def noise_free(self, log: AxisLog, position: np.ndarray) -> _NoiseFree:
        """A noise-free position (simulated, or the reference) through the measured one's
        filters, on the whole grid: the instruments of any rows (:meth:`instruments`)."""
        noise_free = replace(log, y=np.asarray(position, dtype=float))
        columns = _output_columns(noise_free, self.filters, friction=self.friction is not None)
        full = columns.pop() if self.friction is not None else None
        speed = self.abs_velocity(full) if self.asymmetric else None
        sign = None if full is None else np.sign(full, out=full)
        return _NoiseFree(columns[0], columns[1], sign, speed)

    def instruments(self, source: _NoiseFree) -> list[np.ndarray]:
        """The instruments at these rows."""
        coulomb = None
        if self.friction is not None:
            f = self.filters
            coulomb = coulomb_column(source.sign, f.taps, self.indices, f.decimation, f.bank)
        return self.columns(source.acceleration, source.velocity, coulomb, source.abs_velocity)


@dataclass(frozen=True)
class _NoiseFree:
    """A noise-free position's filtered columns: acceleration and velocity on the grid, the
    full-rate sign of its velocity (None without friction)."""

    acceleration: np.ndarray
    velocity: np.ndarray
    sign: np.ndarray | None
    #: ``|q'|`` parallel-filtered on the grid (the asymmetric family), else None.
    abs_velocity: np.ndarray | None = None


def _measured(
    log: AxisLog,
    filters: _Filters,
    family: str,
    zero_velocity: float | None,
    columns: list[np.ndarray] | None = None,
) -> tuple[_Rows, list[np.ndarray]]:
    """The rows (with IDIM-LS's zero-velocity exclusion) and the measured regressor at them;
    ``columns`` are the output's filtered columns when already computed (left unchanged).
    ``family`` is one of :data:`IV_FAMILIES`; the asymmetric one falls to the Coulomb model on
    a log of one velocity sign (no direction-dependent term is identifiable there)."""
    friction = family != "none"
    if columns is None:
        columns = _output_columns(log, filters, friction=friction)
    else:
        columns = [*columns[:2], *(np.array(c) for c in columns[2:])]  # the velocity is overwritten
    kept, keep = _rows(log.n_samples, filters, 0)
    rows = None
    if friction:
        rows = friction_rows(
            columns.pop(),
            kept,
            keep,
            filters.taps,
            filters.bank,
            filters.main_lobe,
            zero_velocity=zero_velocity,
            keep_velocity=family == "asymmetric",
        )
        keep = rows.keep
    asymmetric = family == "asymmetric" and rows is not None and not rows.one_sign
    names = ("J", "B", *(rows.names if rows is not None else ()), *(("dB",) if asymmetric else ()))
    n_rows = check_rows(log.name, keep, len(names), rows)
    parallel = filters.bank.fir_response(filters.taps) if asymmetric else None
    fit_rows = _Rows(filters, rows, _grid(keep), np.flatnonzero(keep), n_rows, names, parallel)
    coulomb = None if rows is None else rows.coulomb
    speed = fit_rows.abs_velocity(rows.velocity) if asymmetric else None
    if rows is not None and rows.velocity is not None:
        rows = replace(rows, velocity=None)  # the |q'| column holds what the fit needs
        fit_rows = replace(fit_rows, friction=rows)
    return fit_rows, fit_rows.columns(columns[0], columns[1], coulomb, speed)


def _force(log: AxisLog, filters: _Filters) -> np.ndarray:
    """k·u through the force FIR and the output's zero-phase Butterworth, on the grid (as
    :func:`smcid.identify._idim._best_delay` with no delay)."""
    bank = filters.bank
    smoothing = butterworth_power(bank.n_fft, filters.cutoff_hz / log.fs_hz)
    force_filter = smoothing * bank.fir_response(filters.force_taps, filters.half - 1)
    (force,) = bank.filter(log.u, [(force_filter, filters.decimation)])
    return force


def iv_solve(
    regressor: list[np.ndarray],
    instruments: list[np.ndarray],
    target: np.ndarray,
    names: tuple[str, ...],
    axis: str,
    *,
    lags: int = 0,
) -> IvSolution:
    """The IV estimate ``(Z^T X)^-1 Z^T y`` and its sandwich covariance.

    Parameters
    ----------
    regressor, instruments : list of numpy.ndarray
        The columns of X and Z (equal lengths, in the order of ``names``).
    target : numpy.ndarray
        y, the force at the rows.
    names : tuple of str
        Parameter names.
    axis : str
        For messages.
    lags : int
        Lags of the residual's autocorrelation taken into the covariance (Bartlett weights).

    Raises
    ------
    InsufficientExcitationError
        A zero column, or ``Z^T X`` singular (the instruments do not excite every parameter).
    """
    scale = np.array([norm_of(c) for c in regressor])
    zscale = np.array([norm_of(c) for c in instruments])
    zero = [names[j] for j in range(len(names)) if not (scale[j] > 0 and zscale[j] > 0)]
    if zero:
        raise InsufficientExcitationError(
            f"axis {axis!r}: regressor or instrument column(s) {zero} are zero"
        )
    x = np.stack(regressor, axis=1) / scale
    z = np.stack(instruments, axis=1) / zscale
    a = z.T @ x
    singular = np.linalg.svd(a, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf
    if not condition < 1e10:
        raise InsufficientExcitationError(
            f"axis {axis!r}: the instruments do not excite {', '.join(names)} independently "
            f"(condition number of Z^T X {condition:.3g})"
        )
    theta_n = np.linalg.solve(a, z.T @ target)
    residual = target - x @ theta_n
    dof = max(target.size - len(names), 1)
    scores = z * residual[:, None]
    meat = scores.T @ scores
    for lag in range(1, min(lags, target.size - 1) + 1):
        weight = 1.0 - lag / (lags + 1.0)
        cross = scores[lag:].T @ scores[:-lag]
        meat += weight * (cross + cross.T)
    meat *= target.size / dof
    inverse = np.linalg.inv(a)
    covariance = inverse @ meat @ inverse.T
    theta = theta_n / scale
    stderr = np.sqrt(np.maximum(np.diag(covariance), 0.0)) / scale
    covariance = covariance / np.outer(scale, scale)
    if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(stderr))):
        raise DataError(
            f"axis {axis!r}: estimates {dict(zip(names, theta.tolist(), strict=True))} leave "
            f"the float range; rescale the input or output column (its unit)"
        )
    correlation = {}
    for j, name in enumerate(names):
        xc, zc = x[:, j] - x[:, j].mean(), z[:, j] - z[:, j].mean()
        spread = norm_of(xc) * norm_of(zc)
        # The constant column is its own instrument.
        correlation[name] = float(xc @ zc / spread) if spread > 0 else 1.0
    centred = norm_of(target - target.mean())
    return IvSolution(
        names=tuple(names),
        theta=theta,
        stderr=stderr,
        condition_number=condition,
        relative_error_norm=norm_of(residual) / norm_of(target),
        fit_percent=float(100.0 * (1.0 - norm_of(residual) / centred)),
        correlation=correlation,
        covariance=covariance,
        residual_variance=float(residual @ residual) / dof,
    )


def _estimate(solution: Any, rows: _Rows) -> ParameterEstimate:
    """The estimate of a least-squares or IV solution (``value(name)``, ``error(name)``).

    With one velocity sign the constant force is reported as Fc (of that sign), offset 0.
    """
    values = {
        "J": solution.value("J"),
        "B": solution.value("B"),
        "J_stderr": solution.error("J"),
        "B_stderr": solution.error("B"),
    }
    if rows.friction is None:
        return ParameterEstimate(**values)
    if rows.one_sign:
        sign = float(np.sign(rows.friction.coulomb[0]))
        return ParameterEstimate(
            **values, Fc=sign * solution.value("constant"), Fc_stderr=solution.error("constant")
        )
    return ParameterEstimate(
        **values,
        Fc=solution.value("Fc"),
        offset=solution.value("offset"),
        Fc_stderr=solution.error("Fc"),
        offset_stderr=solution.error("offset"),
    )


def _curve(estimate: ParameterEstimate, rows: _Rows, dB: float = 0.0) -> FrictionCurve:
    """The friction curve the model is simulated with: the estimate's (``dB``: the asymmetric
    family's half difference of the viscous slopes), its negative terms at 0 (a simulation of
    an intermediate estimate only needs to move like the axis)."""
    B = max(estimate.B, 0.0)
    if rows.one_sign:
        # F = B q' + constant in the one direction the log moves in.
        sign = float(np.sign(rows.friction.coulomb[0]))
        return FrictionCurve.coulomb(B=B, Fc=0.0, offset=sign * estimate.Fc)
    Fc = max(estimate.Fc, 0.0)
    return FrictionCurve(
        Fc_pos=Fc,
        Fc_neg=Fc,
        Fv_pos=max(estimate.B + dB, 0.0),
        Fv_neg=max(estimate.B - dB, 0.0),
        offset=estimate.offset,
    )


def _slope_difference(solution: Any) -> float:
    """The asymmetric family's dB of a solution, 0 without it."""
    return solution.value("dB") if "dB" in solution.names else 0.0


def _moved_sigmas(new: ParameterEstimate, old: ParameterEstimate) -> float:
    """The largest move of a parameter from ``old`` to ``new``, in ``new``'s standard errors."""
    moves = [0.0]
    for name in PARAMETER_NAMES:
        error = new.stderr(name)
        move = abs(getattr(new, name) - getattr(old, name))
        if error:
            relative = move / max(abs(getattr(new, name)), np.finfo(float).tiny)
            moves.append(0.0 if relative <= CONVERGED_RELATIVE else move / error)
    return max(moves)


def hac_lags(filters: _Filters, n_rows: int) -> int:
    """Lags of the residual's autocorrelation the covariance takes: :data:`HAC_LOBES` main
    lobes of the parallel FIR in rows, and at least Newey-West's ``4 (n/100)^(2/9)``."""
    lobe = math.ceil(HAC_LOBES * filters.main_lobe / filters.decimation)
    return max(lobe, math.floor(4.0 * (n_rows / 100.0) ** (2.0 / 9.0)))


def identify_idim_iv(
    log: AxisLog,
    reference: np.ndarray,
    *,
    controller: Controller | None = None,
    k: float = 1.0,
    friction: bool | str = True,
    cutoff_hz: float | None = None,
    zero_velocity: float | None = None,
    input_timing: str = "held",
    max_iterations: int = MAX_ITERATIONS,
    check: bool = True,
    tolerance: Tolerance | None = None,
    selection: Selection | None = None,
) -> IvResult:
    """Estimate J, B, Fc and offset from a closed-loop log by instrumental variables.

    Parameters
    ----------
    log : AxisLog
        Validated closed-loop log; position output (rad or m).
    reference : numpy.ndarray
        The loop's position reference at the log's samples, rad (m), in the output's unit.
    controller : Controller, optional
        The loop's controller: instruments from the model simulated in the loop (iterated);
        without it, instruments from the reference's own filtered derivatives.
    k : float
        Drive gain from u to force; 1 for parameters per unit input.
    friction : bool or str
        The friction family, one of :data:`IV_FAMILIES` (True: ``"coulomb"``, False:
        ``"none"``, both 0). ``"asymmetric"`` adds the column ``|q'|`` (viscous slopes
        ``B +- dB`` per direction); on a log of one velocity sign the Coulomb model is fitted.
    cutoff_hz : float, optional
        Butterworth cut-off on the output, Hz (default fs/10).
    zero_velocity : float, optional
        As :func:`smcid.identify._idim.identify_idim`.
    input_timing : str
        ``"held"`` or ``"sample"`` (as IDIM-LS).
    max_iterations : int
        Most simulations of the model in the loop.
    check : bool
        Refit with a narrower band and more rows near zero velocity left out
        (:mod:`smcid.identify._iv_check`): a significant and material move fails the check
        (``diagnostics.sensitivity``, exit 3 in the CLI) and widens the interval.
    tolerance : Tolerance, optional
        The check's materiality (default :data:`smcid.identify._iv_check.TOLERANCE`).
    selection : Selection, optional
        How the family was chosen (recorded in model.json ``friction.selection``).

    Returns
    -------
    IvResult

    Raises
    ------
    DataError
        A velocity log, a reference of the wrong length or not finite, invalid options.
    InsufficientExcitationError
        Too few rows, rank-deficient columns, or an estimate with J <= 0 to simulate.
    SimulationError
        The model runs away in the described loop.
    """
    reference = _checked_reference(log, reference)
    try:
        family = friction_family(friction)
    except ValueError as exc:
        raise DataError(str(exc)) from None
    if family not in IV_FAMILIES:
        raise DataError(
            f"axis {log.name!r}: the IV estimator fits the friction families "
            f"{', '.join(IV_FAMILIES)}, not {family!r}: give estimator='ls' for it"
        )
    fitted = family != "none"
    filters = _design(
        log, k=k, cutoff_hz=cutoff_hz, decimation=None, delays=0, input_timing=input_timing
    )
    _check_range(log, filters.derivative_taps[0], filters.force_taps)
    output = _output_columns(log, filters, friction=fitted)
    rows, regressor = _measured(log, filters, family, zero_velocity, output)
    force = _force(log, filters)[rows.grid]
    ls_fit = least_squares(regressor, force, rows.names, log.name)
    ls = _estimate(ls_fit, rows)
    lags = hac_lags(filters, rows.n_rows)
    warnings: list[str] = []
    info = None
    if controller is None:
        source = rows.noise_free(log, reference)
        instruments = rows.instruments(source)
        solution = iv_solve(regressor, instruments, force, rows.names, log.name, lags=lags)
        estimate, iterations, converged = _estimate(solution, rows), 0, True
    else:
        controller.check_rate(log.fs_hz)
        estimate, ls_start = ls, ls
        slope = _slope_difference(ls_fit)
        iterations, converged = 0, False
        run = None
        while iterations < max_iterations and not converged:
            if not estimate.J > 0:
                raise InsufficientExcitationError(
                    f"axis {log.name!r}: the estimate J={estimate.J:.4g} (from "
                    f"{'IDIM-LS' if estimate is ls_start else 'the last IV step'}) cannot be "
                    f"simulated in the loop: the log does not excite the inertia"
                )
            run = simulate_loop(
                estimate.J,
                _curve(estimate, rows, slope),
                controller,
                reference,
                k=k,
                fs_hz=log.fs_hz,
                q0=float(log.y[0]),
            )
            source = rows.noise_free(log, run.position)
            instruments = rows.instruments(source)
            solution = iv_solve(regressor, instruments, force, rows.names, log.name, lags=lags)
            new = _estimate(solution, rows)
            slope = _slope_difference(solution)
            iterations += 1
            converged = _moved_sigmas(new, estimate) <= CONVERGED_SIGMAS
            estimate = new
        logged = replay_law(controller, reference, log.y, fs_hz=log.fs_hz)
        mismatch = rms_of(log.u - logged) / max(rms_of(log.u), np.finfo(float).tiny)
        info = {
            **controller.to_dict(),
            "mismatch": mismatch,
            "tracking_rms_log": tracking_rms(reference, log.y),
            "tracking_rms_model": tracking_rms(reference, run.position),
        }
        del info["schema"]
        warnings += _controller_warnings(mismatch, converged, iterations)
    warnings += _instrument_warnings(solution)
    checked = None
    if check:
        position = reference if controller is None else run.position
        checked = _check(
            log, position, estimate, rows, k=k, family=family, input_timing=input_timing,
            reuse=(output, source), tolerance=tolerance, force_rms=rms_of(force),
        )  # fmt: skip
        warnings += checked.warnings()
    sign = int(np.sign(rows.friction.coulomb[0])) if rows.one_sign else None
    if sign is not None:
        warnings.append(one_sign_note(sign))
        if family == "asymmetric":
            warnings.append(
                "friction='asymmetric': the velocity keeps one sign, so no direction-dependent "
                "term is identifiable: the Coulomb model (one constant force) is fitted"
            )
    fitted_family = None
    if not rows.one_sign:
        kind = "asymmetric" if rows.asymmetric else "coulomb" if fitted else "none"
        as_fit = solution.as_fit()
        fitted_family = FamilyFit(kind, as_fit, violations=physical_violations(kind, as_fit))
    excluded = 0 if rows.friction is None else rows.friction.excluded
    candidates = int(np.count_nonzero(_rows(log.n_samples, filters, 0)[1]))
    samples_share = rows_share = None
    if rows.friction is not None and rows.friction.threshold > 0:
        samples_share = rows.friction.samples_share
        rows_share = excluded / max(candidates, 1)
        warnings += _exclusion_warnings(samples_share, rows_share, rows.friction.threshold)
    return IvResult(
        parameters=estimate,
        instruments="reference" if controller is None else "simulation",
        iterations=iterations,
        converged=converged,
        ls=ls,
        cutoff_hz=filters.cutoff_hz,
        decimation=filters.decimation,
        zero_velocity=0.0 if rows.friction is None else rows.friction.threshold,
        input_timing=input_timing,
        n_rows=rows.n_rows,
        excluded_rows=excluded,
        condition_number=solution.condition_number,
        relative_error_norm=solution.relative_error_norm,
        fit_percent=solution.fit_percent,
        correlation=solution.correlation,
        controller=info,
        warnings=tuple(warnings),
        near_zero_share=None if rows.friction is None else rows.friction.reach_share,
        velocity_sign=sign,
        sensitivity=None if checked is None else checked.to_dict(estimate),
        family=fitted_family,
        selection=selection,
        zero_velocity_samples_share=samples_share,
        zero_velocity_rows_share=rows_share,
    )


def _check(
    log: AxisLog,
    position: np.ndarray,
    estimate: ParameterEstimate,
    rows: _Rows,
    *,
    k: float,
    family: str,
    input_timing: str,
    reuse: tuple[list[np.ndarray], _NoiseFree],
    tolerance: Tolerance | None,
    force_rms: float,
) -> IvCheck:
    """The IV refitted with a narrower band and more rows near zero velocity left out, with
    the final instruments' noise-free ``position`` (:mod:`smcid.identify._iv_check`); at the
    fit's own band its filtered columns (``reuse``: the output's and the instruments') serve."""
    cutoff_hz = rows.filters.cutoff_hz

    def refit(cut: float, threshold: float) -> tuple[ParameterEstimate, int] | None:
        try:
            if cut == cutoff_hz:
                filters, (output, source) = rows.filters, reuse
            else:
                filters = _design(
                    log, k=k, cutoff_hz=cut, decimation=None, delays=0, input_timing=input_timing
                )
                output, source = None, None
            other, regressor = _measured(log, filters, family, threshold, output)
            if other.names != rows.names:
                return None
            if source is None:
                source = other.noise_free(log, position)
            force = _force(log, filters)[other.grid]
            solution = iv_solve(
                regressor,
                other.instruments(source),
                force,
                other.names,
                log.name,
                lags=hac_lags(filters, other.n_rows),
            )
        except DataError:  # too few rows, a cut-off too low for the log, singular
            return None
        return _estimate(solution, other), other.n_rows

    fr = rows.friction
    return check_iv(
        estimate,
        rows.n_rows,
        refit,
        cutoff_hz=cutoff_hz,
        zero_velocity=0.0 if fr is None else fr.threshold,
        default_zero_velocity=None if fr is None else fr.check_threshold,
        tolerance=tolerance,
        force_rms=force_rms,
    )


def _checked_reference(log: AxisLog, reference: np.ndarray) -> np.ndarray:
    """The reference as floats; DataError for a velocity log or a reference that does not fit."""
    reference = np.asarray(reference, dtype=float)
    if log.output_kind != "position":
        raise DataError(
            f"axis {log.name!r}: the IV estimator needs a position log (the loop's reference "
            f"is a position), got output_kind={log.output_kind!r}"
        )
    if reference.shape != log.y.shape:
        raise DataError(
            f"axis {log.name!r}: the reference has {reference.size} samples, the log "
            f"{log.n_samples}"
        )
    if not np.all(np.isfinite(reference)):
        row = int(np.flatnonzero(~np.isfinite(reference))[0])
        raise DataError(f"axis {log.name!r}: the reference is not finite at sample {row}")
    return reference


def _controller_warnings(mismatch: float, converged: bool, iterations: int) -> list[str]:
    """What the user should know about the controller and the iteration."""
    warnings = []
    if mismatch > CONTROLLER_MISMATCH:
        warnings.append(
            f"the controller reproduces the logged input only to {100 * mismatch:.3g} % RMS "
            f"(from the logged reference and position; above {100 * CONTROLLER_MISMATCH:g} %): "
            f"check its gains, units, velocity estimate and saturation, or whether an "
            f"excitation is added at the drive; the IV estimate stays consistent, but with "
            f"weaker instruments"
        )
    if not converged:
        warnings.append(
            f"the IV iteration did not settle in {iterations} simulations of the model in the "
            f"loop: the estimates are not final"
        )
    return warnings


def _instrument_warnings(solution: IvSolution) -> list[str]:
    """Weak instruments."""
    weak = [name for name, value in solution.correlation.items() if value < WEAK_INSTRUMENT]
    if not weak:
        return []
    listed = ", ".join(f"{name} {solution.correlation[name]:.2f}" for name in weak)
    return [
        f"weak instruments ({listed}: the correlation of each instrument with its column, "
        f"below {WEAK_INSTRUMENT:g}): those estimates are noisy; a reference that moves the "
        f"axis more, or the controller (--controller) for simulated instruments, helps"
    ]
