"""Closed-loop validation of a gain design against PD and computed torque (``smcid validate``).

Every controller runs on the virtual SCARA robot (:mod:`smcid.smc_design.plant._scara`) along each
trajectory for each payload. Computed torque is built on the *nominal* robot (no payload): it
is not told about the payload, as in the paper's §3. Each run lasts the move plus
``hold_s`` at rest; the chattering metrics are taken over that hold (the steady window), the
tracking metrics over the whole run (definitions in :mod:`smcid.smc_design.evaluation._metrics`).
validation.json lists every run's joint extremes against the joint ranges (``joint_travel``,
beside ``runs`` so that the run entries keep their contract keys). Gains of some axes (named
``axis1`` .. ``axis4``, e.g. the paper's §4 experiment on axes 1 and 2) drive those axes while
a PD holds the others at the trajectory's start (:mod:`smcid.smc_design.control._held`).

Monte Carlo (``monte_carlo=N``): N virtual robots whose inertial parameters (link mass,
link inertia, rotor inertia) of axis i are scaled by ``a_i`` and whose damping parameters
(link viscosity, rotor damping, back-EMF constant, i.e. every term of B_i) by ``b_i``, with
``a_i ~ N(1, σ_J,i/J_i)`` and ``b_i ~ N(1, σ_B,i/B_i)`` truncated to ±3σ: the identified
uncertainty, from the model's standard errors when the model is given, else from the
identified standard errors the gains carry (gains.json ``"identified"``), else read from the
design's box (``J_range``, ``B_range``) as ±3σ (see :func:`uncertainty_sigmas`). The payload
is uniform over [min, max] of ``payloads_kg``. One ``numpy.random.default_rng(seed)`` draws
everything, in a fixed order, so the same inputs and seed give the same report.

Each sliding-mode law is scored for the discrete existence condition outside the band it claims
(:func:`~smcid.smc_design.control._smc.claimed_band`; PD and computed torque against the sampled
band). Before any run, every move is checked against the rates the gains' sampled-data band was
computed for, and after the runs the ``smc`` errors against the error it was sized for
(:func:`~smcid.smc_design.design._rates.rate_exceedances`); each exceedance is a warning of the
report (``smcid validate`` exits 3 on one).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid._common.verdict import Verdict
from smcid.identify._model import IdentifiedModel
from smcid.smc_design.control._factory import CONTROLLER_NAMES, make_controller
from smcid.smc_design.control._held import HeldAxesController
from smcid.smc_design.control._smc import VARIANTS as SMC_VARIANTS
from smcid.smc_design.control._smc import claimed_band
from smcid.smc_design.design._gains import GainDesign
from smcid.smc_design.design._rates import rate_exceedances
from smcid.smc_design.evaluation._checks import (
    ComparisonCheck,
    comparison_checks,
    monte_carlo_checks,
)
from smcid.smc_design.evaluation._metrics import RunMetrics, run_metrics
from smcid.smc_design.evaluation._robot_draws import (
    BOX_SIGMA,
    Uncertainty,
    draw_robots,
    uncertainty_sigmas,
)
from smcid.smc_design.plant._params import (
    AXIS_NAMES,
    POSITION_UNITS,
    ScaraParams,
    load_scara_params,
)
from smcid.smc_design.plant._ranges import TravelReport
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import Controller, SimulationResult, simulate, simulate_batch
from smcid.smc_design.plant._trajectory import Trajectory, hold_axes, load_trajectory

#: Most perturbed robots one validation simulates (each runs every controller and move).
MAX_MONTE_CARLO = 10_000
SCHEMA = "smcid.validation/1"
DEFAULT_PAYLOADS_KG = (0.0, 2.0, 4.0, 6.0, 8.0)


def validation_payloads(payload_max_kg: float) -> tuple[float, ...]:
    """The payloads a design for [0, ``payload_max_kg``] kg is validated at.

    Parameters
    ----------
    payload_max_kg : float
        The largest payload the design holds for, kg.

    Returns
    -------
    tuple of float
        The default grid's payloads below the maximum, then the maximum itself.

    Examples
    --------
    >>> validation_payloads(8.0)
    (0.0, 2.0, 4.0, 6.0, 8.0)
    >>> validation_payloads(5.0)
    (0.0, 2.0, 4.0, 5.0)
    """
    limit = float(payload_max_kg)
    return (*(m for m in DEFAULT_PAYLOADS_KG if m < limit), limit)


DEFAULT_HOLD_S = 0.5
#: Monte-Carlo robots simulated per batch call (bounds memory; one progress step each).
MC_CHUNK = 25
#: Monte-Carlo summary: these metrics, as median / 95th percentile / max over the draws.
MC_METRICS = (
    "ee_max_error_mm",
    "ee_rms_error_mm",
    "max_error",
    "rms_error",
    "tv_rate",
    "sign_changes_per_s",
    "existence_violation_fraction",
)

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class ValidationRun:
    """One controller on one trajectory with one payload, its metrics and its joint travel.

    ``final_error`` is ``|e|`` per axis at the last sample of the run (rad or m; not in
    validation.json), for the rest check.

    Attributes
    ----------
    controller, trajectory : str
        The controller and the move.
    payload_kg : float
        The payload, kg.
    metrics : RunMetrics
        What the run measured.
    travel : TravelReport or None
        The joints' travel against their ranges.
    final_error : tuple of float
        ``|e|`` per axis at the last sample, rad (m).
    """

    controller: str
    trajectory: str
    payload_kg: float
    metrics: RunMetrics
    travel: TravelReport | None = None
    final_error: tuple[float, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The validation.json run entry (contract keys, in contract order)."""
        return {
            "controller": self.controller,
            "trajectory": self.trajectory,
            "payload_kg": float(self.payload_kg),
            **self.metrics.to_dict(),
        }


@dataclass(frozen=True)
class Distribution:
    """Median, 95th percentile and maximum of one metric over the Monte-Carlo draws.

    Each is a number for a metric of the whole run (end-effector error, mm) and a tuple with
    one value per axis for a per-axis metric (units of the metric); None where no draw gave a
    value.
    """

    median: float | tuple[float | None, ...] | None
    p95: float | tuple[float | None, ...] | None
    max: float | tuple[float | None, ...] | None

    @classmethod
    def of(cls, values: Sequence[Any]) -> Distribution:
        """Over ``values``, one per draw (numbers, or per-axis lists; None counts as missing)."""
        arr = np.array(values, dtype=float)  # (n_draws,) or (n_draws, n_axes); None -> nan
        with warnings.catch_warnings():
            # an axis without the metric (a held axis' sliding metrics) is all NaN: None
            warnings.simplefilter("ignore", RuntimeWarning)
            return cls(
                median=_finite_or_none(np.nanmedian(arr, axis=0)),
                p95=_finite_or_none(np.nanpercentile(arr, 95.0, axis=0)),
                max=_finite_or_none(np.nanmax(arr, axis=0)),
            )

    def to_dict(self) -> dict[str, Any]:
        """``{"median", "p95", "max"}``: numbers or per-axis lists (null where missing)."""
        return {key: _listed(getattr(self, key)) for key in ("median", "p95", "max")}


@dataclass(frozen=True)
class ControllerSpread:
    """The spread of the key metrics of one controller on one trajectory over the draws.

    One :class:`Distribution` per metric of :data:`MC_METRICS` (definitions in
    :mod:`smcid.smc_design.evaluation._metrics`).
    """

    controller: str
    trajectory: str
    n_draws: int
    ee_max_error_mm: Distribution
    ee_rms_error_mm: Distribution
    max_error: Distribution
    rms_error: Distribution
    tv_rate: Distribution
    sign_changes_per_s: Distribution
    existence_violation_fraction: Distribution

    @classmethod
    def of(cls, controller: str, trajectory: str, runs: Sequence[RunMetrics]) -> ControllerSpread:
        """The distributions over the metrics of every draw."""
        spreads = {key: Distribution.of([getattr(m, key) for m in runs]) for key in MC_METRICS}
        return cls(controller, trajectory, len(runs), **spreads)

    def to_dict(self) -> dict[str, Any]:
        """``{"controller", "trajectory", "n_draws", <metric>: {"median", "p95", "max"}}``."""
        return {
            "controller": self.controller,
            "trajectory": self.trajectory,
            "n_draws": self.n_draws,
            **{key: getattr(self, key).to_dict() for key in MC_METRICS},
        }


@dataclass(frozen=True)
class MonteCarloSummary:
    """Distribution of the key metrics over randomly perturbed robots, per controller.

    Attributes
    ----------
    n_draws : int
        Robots drawn (the same robots for every controller).
    seed : int
        Seed of the draws.
    payload_range_kg : (float, float)
        Payloads are uniform over this range, kg.
    uncertainty : Uncertainty
        Relative one-sigma spread of each axis' J and B scale factors, and its source.
    summaries : tuple of ControllerSpread
        One per (trajectory, controller), in run order.
    checks : tuple of ComparisonCheck
        The chattering targets on the worst draw, per trajectory (when ``smc`` ran).
    """

    n_draws: int
    seed: int
    payload_range_kg: tuple[float, float]
    uncertainty: Uncertainty
    summaries: tuple[ControllerSpread, ...]
    checks: tuple[ComparisonCheck, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (the ``"monte_carlo"`` block of validation.json)."""
        return {
            "n_draws": self.n_draws,
            "seed": self.seed,
            "payload_range_kg": [float(v) for v in self.payload_range_kg],
            "j_sigma_rel": [float(v) for v in self.uncertainty.j_sigma_rel],
            "b_sigma_rel": [float(v) for v in self.uncertainty.b_sigma_rel],
            "uncertainty_source": self.uncertainty.source,
            "truncation_sigma": BOX_SIGMA,
            "summaries": [s.to_dict() for s in self.summaries],
        }


@dataclass(frozen=True, eq=False)
class ValidationReport:
    """Every validation run, the Monte-Carlo summary and the simulations behind them.

    ``simulations[i]`` is the run behind ``runs[i]`` (kept for plots; not in ``to_dict``).
    ``axis_names`` and ``rest_loaded`` (the axes whose design carries a load at rest) serve the
    rest check; ``warnings`` are the moves' and runs' rate exceedances (messages).

    Attributes
    ----------
    runs : tuple of ValidationRun
        Every nominal run.
    monte_carlo : MonteCarloSummary or None
        The Monte-Carlo summary (None without Monte Carlo).
    simulations : tuple of SimulationResult
        The run behind each of ``runs``.
    hold_s : float
        Time at rest after the moves, s.
    axis_names : tuple of str
        Axis names.
    rest_loaded : tuple of bool
        Per axis, whether its design carries a load at rest.
    warnings : tuple of str
        Rate exceedances of the moves and runs.
    """

    runs: tuple[ValidationRun, ...]
    monte_carlo: MonteCarloSummary | None
    simulations: tuple[SimulationResult, ...] = field(repr=False)
    hold_s: float = DEFAULT_HOLD_S
    axis_names: tuple[str, ...] = ()
    rest_loaded: tuple[bool, ...] = ()
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """validation.json: ``{"schema", "runs": [...]}`` plus ``"monte_carlo"`` if drawn and
        ``"warnings"`` if any."""
        out: dict[str, Any] = {"schema": SCHEMA, "runs": [r.to_dict() for r in self.runs]}
        out["joint_travel"] = [
            {
                "controller": r.controller,
                "trajectory": r.trajectory,
                "payload_kg": float(r.payload_kg),
                **r.travel.to_dict(),
            }
            for r in self.runs
            if r.travel is not None
        ]
        if self.monte_carlo is not None:
            out["monte_carlo"] = self.monte_carlo.to_dict()
        if self.warnings:
            out["warnings"] = list(self.warnings)
        return out

    def summary(self) -> dict[str, Any]:
        """A digest for stdout: errors per run, the comparison checks, the Monte-Carlo maxima."""
        out: dict[str, Any] = {
            "schema": SCHEMA,
            "runs": [
                {
                    "controller": r.controller,
                    "trajectory": r.trajectory,
                    "payload_kg": float(r.payload_kg),
                    "ee_max_error_mm": r.metrics.ee_max_error_mm,
                    "tv_rate_max": max(r.metrics.tv_rate),
                    "inside_joint_ranges": None if r.travel is None else r.travel.inside,
                }
                for r in self.runs
            ],
        }
        out["checks"] = [c.to_dict() for c in comparison_checks(self)]
        if self.warnings:
            out["warnings"] = list(self.warnings)
        if self.monte_carlo is not None:
            out["monte_carlo"] = [
                {
                    "controller": s.controller,
                    "trajectory": s.trajectory,
                    "ee_max_error_mm_p95": s.ee_max_error_mm.p95,
                    "ee_max_error_mm_max": s.ee_max_error_mm.max,
                }
                for s in self.monte_carlo.summaries
            ]
        return out

    def verdict(self) -> Verdict:
        """Failed when a comparison check fails or a move exceeds the rates the gains'
        sampled-data band was computed for (``smcid validate`` then exits 3)."""
        failed = []
        for check in comparison_checks(self):
            c = check.to_dict()
            if not c["passed"]:
                failed.append(
                    f"{c['check']} (measured {c['measured']}, {c['trajectory']}, "
                    f"{c['payload_kg']:g} kg)"
                )
        if self.warnings:
            failed.append(
                f"{len(self.warnings)} rate(s) above what the gains' sampled-data band was "
                "computed for (see the warnings); design over this move, or with --rate-headroom"
            )
        return Verdict(tuple(failed), "Validation check(s)")

    def simulation(
        self, controller: str, payload_kg: float, trajectory: str | None = None
    ) -> SimulationResult:
        """The simulation of ``controller`` at ``payload_kg`` (first trajectory by default).

        Raises
        ------
        DataError
            No such run (the available combinations are listed).
        """
        for run, sim in zip(self.runs, self.simulations, strict=True):
            if (
                run.controller == controller
                and run.payload_kg == payload_kg
                and (trajectory is None or run.trajectory == trajectory)
            ):
                return sim
        known = ", ".join(f"{r.controller}@{r.payload_kg:g}kg/{r.trajectory}" for r in self.runs)
        raise DataError(f"no run controller={controller!r}, payload_kg={payload_kg}; have {known}")


def check_payloads(payloads_kg: Sequence[float]) -> tuple[float, ...]:
    """Validate payloads (kg): at least one, each finite and >= 0, no repeats.

    Raises
    ------
    DataError
        Names the offending value.
    """
    values = tuple(float(p) for p in payloads_kg)
    if not values:
        raise DataError("payloads_kg is empty; give at least one payload in kg")
    for p in values:
        if not math.isfinite(p) or p < 0.0:
            raise DataError(f"payload_kg={p} must be a finite number >= 0")
    if len(set(values)) != len(values):
        raise DataError(f"payloads_kg={list(values)} lists a payload twice")
    return values


def check_controllers(controllers: Sequence[str]) -> tuple[str, ...]:
    """Validate controller names against :data:`CONTROLLER_NAMES` (no duplicates, not empty).

    Raises
    ------
    DataError
        Names the offending entry and lists the valid set.
    """
    names = tuple(str(c).strip() for c in controllers)
    valid = ", ".join(CONTROLLER_NAMES)
    if not names:
        raise DataError(f"controllers is empty; choose from {valid}")
    for name in names:
        if name not in CONTROLLER_NAMES:
            raise DataError(f"controller={name!r} must be one of {valid}")
    if len(set(names)) != len(names):
        raise DataError(f"controllers={','.join(names)} lists a controller twice")
    return names


def validate(
    gains: GainDesign,
    *,
    payloads_kg: Sequence[float] = DEFAULT_PAYLOADS_KG,
    controllers: Sequence[str] = CONTROLLER_NAMES,
    trajectories: Sequence[str | Trajectory] = ("paper-sim",),
    monte_carlo: int = 0,
    seed: int = 0,
    progress: Progress | None = None,
    params: ScaraParams | None = None,
    hold_s: float = DEFAULT_HOLD_S,
    model: IdentifiedModel | None = None,
    run_progress: Progress | None = None,
) -> ValidationReport:
    """Run every controller on every trajectory and payload; optionally a Monte Carlo.

    Parameters
    ----------
    gains : GainDesign
        The switching gains under test (also the yardstick c, ε, band for every controller).
    payloads_kg : sequence of float
        Payloads to run, kg (each >= 0).
    controllers : sequence of str
        Names from :data:`smcid.smc_design.control._factory.CONTROLLER_NAMES`.
    trajectories : sequence of str or Trajectory
        Built-in names (``"paper-sim"``, ``"paper-exp"``), trajectory files, or objects.
    monte_carlo : int
        Number of perturbed robots (0: none).
    seed : int
        Seed of the Monte-Carlo draws.
    progress : callable, optional
        ``progress(done, total)`` after every Monte-Carlo batch (robot-runs done so far).
    params : ScaraParams, optional
        The virtual robot (default: the project's parameter file).
    hold_s : float
        Time at rest after each move, s; the chattering window.
    model : IdentifiedModel, optional
        The identified model behind the gains: its J, B standard errors set the Monte-Carlo
        spread (see :func:`uncertainty_sigmas`; without it the gains' box is used).
    run_progress : callable, optional
        ``run_progress(done, total)`` after every nominal run (not the Monte Carlo's).

    Returns
    -------
    ValidationReport

    Raises
    ------
    DataError
        Bad payloads, controller names, trajectory, Monte-Carlo count, or gains whose axis
        count does not match the robot.
    SimulationError
        A run diverged.
    """
    payloads = check_payloads(payloads_kg)
    if isinstance(monte_carlo, bool) or int(monte_carlo) != monte_carlo or monte_carlo < 0:
        raise DataError(f"monte_carlo={monte_carlo} must be an integer >= 0")
    if monte_carlo > MAX_MONTE_CARLO:
        raise DataError(
            f"monte_carlo={monte_carlo} must be at most {MAX_MONTE_CARLO} perturbed robots "
            f"(each is a full set of simulations)"
        )
    plan = _Plan.of(gains, params, trajectories, check_controllers(controllers), hold_s)
    runs, sims = _nominal_runs(plan, payloads, run_progress)
    summary = None
    if monte_carlo > 0:
        summary = _monte_carlo(
            plan,
            n_draws=int(monte_carlo),
            payload_range_kg=(min(payloads), max(payloads)),
            seed=int(seed),
            progress=progress,
            model=model,
        )
    return ValidationReport(
        runs,
        summary,
        sims,
        hold_s=plan.hold_s,
        axis_names=gains.names,
        rest_loaded=tuple(a.F_rest_min != 0 or a.F_rest_max != 0 for a in gains.axes),
        warnings=_rate_warnings(plan, runs),
    )


def _rate_warnings(plan: _Plan, runs: Sequence[ValidationRun]) -> tuple[str, ...]:
    """Every move's rates, and the smc runs' largest errors, above the gains' record."""
    rows = None
    if len(plan.gains.axes) != len(AXIS_NAMES):  # gains of some axes, the others held
        rows = [AXIS_NAMES.index(name) for name in plan.gains.names]
    units = POSITION_UNITS
    found = []
    for move in plan.moves:
        found += rate_exceedances(plan.gains, move, position_units=units, rows=rows)
        errors = [
            r.metrics.max_error for r in runs if r.controller == "smc" and r.trajectory == move.name
        ]
        if errors:
            worst = np.max(np.array(errors), axis=0)
            source = f"the smc runs on {move.name}"
            found += rate_exceedances(
                plan.gains, None, position_units=units, max_error=worst, source=source, rows=rows
            )
    return tuple(f.message for f in found)


@dataclass(frozen=True, eq=False)
class _Plan:
    """What every run shares: the gains, the robot, the moves, the controllers, the hold."""

    gains: GainDesign
    params: ScaraParams
    nominal: ScaraModel
    moves: tuple[Trajectory, ...]
    controllers: tuple[str, ...]
    hold_s: float

    @classmethod
    def of(
        cls,
        gains: GainDesign,
        params: ScaraParams | None,
        trajectories: Sequence[str | Trajectory],
        controllers: tuple[str, ...],
        hold_s: float,
    ) -> _Plan:
        if not (math.isfinite(hold_s) and hold_s > 0.0):
            raise DataError(f"hold_s={hold_s} must be a finite number > 0")
        params = load_scara_params() if params is None else params
        held = _held_axes(gains, len(params.gear_ratio))
        moves = tuple(
            hold_axes(t if isinstance(t, Trajectory) else load_trajectory(t, params), held)
            for t in trajectories
        )
        names = [move.name for move in moves]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise DataError(f"trajectory {repeated[0]!r} is given twice; give each move once")
        return cls(gains, params, ScaraModel(params), moves, controllers, float(hold_s))

    def controller(self, name: str) -> Controller:
        """A fresh controller ``name`` (computed torque on the nominal robot).

        Gains of some axes drive those through :class:`HeldAxesController`, the others held.
        """
        if len(self.gains.axes) == len(AXIS_NAMES) or name not in SMC_VARIANTS:
            return make_controller(name, self.gains, self.nominal)
        active = [AXIS_NAMES.index(n) for n in self.gains.names]
        return HeldAxesController(make_controller(name, self.gains, self.nominal), active)

    def metrics(self, sim: SimulationResult, controller: str) -> RunMetrics:
        """The run's metrics, chattering over the hold at the end, existence outside the band
        ``controller`` claims."""
        variant = controller if controller in SMC_VARIANTS else "smc-plain"
        return run_metrics(
            sim,
            gains=self.gains,
            params=self.params,
            steady_window_s=self.hold_s,
            band=claimed_band(self.gains, variant),
        )


def _on_robot(uncertainty: Uncertainty, names: Sequence[str]) -> Uncertainty:
    """The spreads of gains of some axes on all the robot's axes (0 on the held ones)."""
    if len(names) == len(AXIS_NAMES):
        return uncertainty
    j, b = [0.0] * len(AXIS_NAMES), [0.0] * len(AXIS_NAMES)
    for name, sj, sb in zip(names, uncertainty.j_sigma_rel, uncertainty.b_sigma_rel, strict=True):
        j[AXIS_NAMES.index(name)], b[AXIS_NAMES.index(name)] = sj, sb
    return Uncertainty(tuple(j), tuple(b), uncertainty.source)


def _held_axes(gains: GainDesign, n_axes: int) -> list[int]:
    """The robot axes the gains leave out (held); DataError unless all or some are named."""
    if len(gains.axes) == n_axes:
        return []
    if not all(name in AXIS_NAMES for name in gains.names):
        raise DataError(
            f"gains have {len(gains.axes)} axes ({', '.join(gains.names)}), the robot has "
            f"{n_axes}; gains of some axes must name them {', '.join(AXIS_NAMES)}"
        )
    return [i for i, name in enumerate(AXIS_NAMES) if name not in gains.names]


def _nominal_runs(
    plan: _Plan, payloads: Sequence[float], progress: Progress | None = None
) -> tuple[tuple[ValidationRun, ...], tuple[SimulationResult, ...]]:
    """Every controller on every move and payload, on the unperturbed robot."""
    runs: list[ValidationRun] = []
    sims: list[SimulationResult] = []
    total = len(plan.moves) * len(payloads) * len(plan.controllers)
    for move in plan.moves:
        t_end_s = move.duration_s + plan.hold_s
        for payload in payloads:
            plant = ScaraModel(plan.params, payload_kg=payload)
            for name in plan.controllers:
                sim = simulate(plant, plan.controller(name), move, t_end_s=t_end_s)
                final = tuple(float(v) for v in np.abs(sim.error[:, -1]))
                metrics = plan.metrics(sim, name)
                runs.append(ValidationRun(name, move.name, payload, metrics, sim.travel(), final))
                sims.append(sim)
                if progress is not None:
                    progress(len(runs), total)
    return tuple(runs), tuple(sims)


def _monte_carlo(
    plan: _Plan,
    *,
    n_draws: int,
    payload_range_kg: tuple[float, float],
    seed: int,
    progress: Progress | None,
    model: IdentifiedModel | None,
) -> MonteCarloSummary:
    uncertainty = _on_robot(uncertainty_sigmas(plan.gains, model), plan.gains.names)
    robots = draw_robots(
        plan.params, uncertainty, n_draws=n_draws, payload_range_kg=payload_range_kg, seed=seed
    )
    total = n_draws * len(plan.controllers) * len(plan.moves)
    done = 0
    summaries = []
    checks: list[ComparisonCheck] = []
    for move in plan.moves:
        t_end_s = move.duration_s + plan.hold_s
        per_controller: dict[str, list[RunMetrics]] = {}
        for name in plan.controllers:
            metrics: list[RunMetrics] = []
            for start in range(0, n_draws, MC_CHUNK):
                chunk = robots[start : start + MC_CHUNK]
                batch = simulate_batch(chunk, plan.controller(name), move, t_end_s=t_end_s)
                metrics.extend(plan.metrics(batch.run(i), name) for i in range(len(chunk)))
                done += len(chunk)
                if progress is not None:
                    progress(done, total)
            summaries.append(ControllerSpread.of(name, move.name, metrics))
            per_controller[name] = metrics
        if "smc" in per_controller:
            top = float(payload_range_kg[1])
            plain = per_controller.get("smc-plain")
            checks += monte_carlo_checks(move.name, top, per_controller["smc"], plain)
    return MonteCarloSummary(
        n_draws=n_draws,
        seed=seed,
        payload_range_kg=(float(payload_range_kg[0]), float(payload_range_kg[1])),
        uncertainty=uncertainty,
        summaries=tuple(summaries),
        checks=tuple(checks),
    )


def _finite_or_none(value: np.ndarray) -> float | tuple[float | None, ...] | None:
    """A 0-d array as a float (None if not finite), a 1-d one as a tuple of those."""
    if value.ndim == 0:
        return float(value) if np.isfinite(value) else None
    return tuple(float(v) if np.isfinite(v) else None for v in value)


def _listed(value: Any) -> Any:
    """A tuple as a list (JSON), anything else as it is."""
    return list(value) if isinstance(value, tuple) else value
