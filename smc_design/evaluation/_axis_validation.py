"""Validation of a gain design on a described plant (``smcid validate --plant plant.json``).

Each designed axis is simulated as the model it was designed on,
``J q'' + B q' + f(q') + F(t) = k u`` (an :class:`~smcid.smc_design.plant._axis.AxisPlant` whose
friction ``f`` is the identified curve the gains record, stick-slip exact; F(t) the rest of the
range, :func:`~smcid.smc_design.design._plant_design.load_range`), in one sampled loop over all
axes (:func:`simulate_axes`) at the gains' sampling period, read through each axis' measurement
and driven through its actuator (the plant's ``measurement`` and ``actuator``, by default;
``instruments=False`` for an ideal reading and drive), with the drive limit ``u_max`` and the
moves and disturbances of :mod:`smcid.smc_design.evaluation._plant_scenarios`:

* **nominal runs**: the identified B and, over the plant's load range (``J_range``), J at 0 %,
  50 % and 100 % of it (the identified J without one); every controller under each
  disturbance;
* **Monte Carlo** (``monte_carlo=N``): N plants whose J is uniform over the hull of the
  identified J and the plant's ``J_range`` (its load range) plus the identification's error,
  and whose B is the identified B plus its error, the errors ``σ·z`` with z standard normal
  truncated to ±3 (the identified standard errors, from the model when given, else the gains');
  each draw under the worst case and under its own random walk. One
  ``numpy.random.default_rng(seed)`` draws everything in a fixed order;
* **the existence grid** (:mod:`smcid.smc_design.evaluation._existence_grid`) over a box of
  ``GRID_FACTOR`` times the largest ``|e|`` and ``|s|`` any sliding-mode run reached.

The checks (:meth:`PlantValidationReport.checks`): no existence violation outside the band each
sliding-mode law claims (nominal, Monte Carlo, grid), and the recommended law's chattering
targets at rest with the real measurement (:mod:`smcid.smc_design.evaluation._checks`): input TV
at most 1/5 of plain switching's and at most 50 sign changes per second on every axis, at every
load and under both disturbances.

The metrics are those of the robot's validation (:func:`~smcid.smc_design.evaluation._metrics.
joint_metrics`, chattering over the ``hold_s`` at rest after the moves); there is no end
effector, so its figures are null, and a run's payload is null (the load range is in J and F).
The PD and computed-torque baselines are tuned from the model
(:mod:`smcid.smc_design.control._axis_baselines`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid._common.verdict import Verdict
from smcid.identify._model import IdentifiedModel
from smcid.identify._twomass_sim import TwoMassAxis
from smcid.smc_design.control._axis_baselines import (
    AXIS_CONTROLLER_NAMES,
    make_axis_controller,
    model_values,
)
from smcid.smc_design.control._smc import VARIANTS as SMC_VARIANTS
from smcid.smc_design.control._smc import claimed_band
from smcid.smc_design.design._gains import AxisGains, GainDesign
from smcid.smc_design.design._plant_design import friction_range, load_range
from smcid.smc_design.evaluation._checks import SIGN_CHANGES_MAX, TV_RATIO_MAX, tv_ratio
from smcid.smc_design.evaluation._existence_grid import GridCheck, existence_grid
from smcid.smc_design.evaluation._flexible_plant import (
    FlexibleTruth,
    LoadMetrics,
    flexible_checks,
    flexible_truths,
    load_metrics,
)
from smcid.smc_design.evaluation._metrics import RunMetrics, joint_metrics, sliding_variable
from smcid.smc_design.evaluation._plant_scenarios import (
    DISTURBANCES,
    WorstCaseDisturbance,
    plant_moves,
    random_walk_disturbance,
    steady_load_disturbance,
    tiled,
)
from smcid.smc_design.evaluation._stacking import StackedController, StackedDisturbance
from smcid.smc_design.evaluation._validation import SCHEMA, Distribution
from smcid.smc_design.plant._axes_loop import AxesRun, simulate_axes
from smcid.smc_design.plant._axis import AxisPlant
from smcid.smc_design.plant._description import PlantDescription
from smcid.smc_design.plant._instruments import Actuator, Measurement
from smcid.smc_design.plant._trajectory import Trajectory, load_axes_trajectory

DEFAULT_HOLD_S = 0.5
#: The grid's box is this many times the largest |e| and |s| of the sliding-mode runs.
GRID_FACTOR = 3.0
#: Monte-Carlo errors are truncated at this many standard errors.
TRUNCATION_SIGMA = 3.0
#: The per-axis metrics summarized over the Monte Carlo.
PLANT_MC_METRICS = (
    "max_error",
    "rms_error",
    "tv_rate",
    "sign_changes_per_s",
    "existence_violation_fraction",
)
SLIDING_MODE = ("smc", "smc-deadzone", "smc-plain")
#: Rows of one simulated batch at most (memory: four logs of rows x axes x samples).
MAX_BATCH_ROWS = 240
#: Shares of the load range (J_range) the nominal runs take.
LOAD_SHARES = (0.0, 0.5, 1.0)

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class PlantRun:
    """One controller under one disturbance on the nominal plant, and its metrics.

    Attributes
    ----------
    controller : str
        The controller run.
    trajectory : str
        The move's name.
    disturbance : str
        The disturbance applied.
    metrics : RunMetrics
        What the run measured.
    """

    controller: str
    trajectory: str
    disturbance: str
    metrics: RunMetrics
    load_share: float | None = None
    load: LoadMetrics | None = None

    def to_dict(self) -> dict[str, Any]:
        """The validation.json run entry: the contract keys in order, then ``disturbance`` and
        ``load_share`` (the share of the load range, null without one), and on a plant with a
        flexible axis the load's figures (``LoadMetrics`` of the flexible plant)."""
        out = {
            "controller": self.controller,
            "trajectory": self.trajectory,
            "payload_kg": None,
            **self.metrics.to_dict(),
            "disturbance": self.disturbance,
            "load_share": self.load_share,
        }
        if self.load is not None:
            out.update(self.load.to_dict())
        return out


@dataclass(frozen=True)
class PlantSpread:
    """One controller under one disturbance over the Monte-Carlo draws: a
    :class:`~smcid.smc_design.evaluation._validation.Distribution` (per axis) of every metric of
    :data:`PLANT_MC_METRICS`."""

    controller: str
    disturbance: str
    n_draws: int
    distributions: dict[str, Distribution]

    def to_dict(self) -> dict[str, Any]:
        """``{"controller", "disturbance", "n_draws", <metric>: {"median", "p95", "max"}}``."""
        return {
            "controller": self.controller,
            "disturbance": self.disturbance,
            "n_draws": self.n_draws,
            **{key: d.to_dict() for key, d in self.distributions.items()},
        }


@dataclass(frozen=True)
class PlantCheck:
    """A pass/fail figure of the validation (``measured`` against ``target``)."""

    description: str
    measured: float
    target: float
    passed: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "check": self.description,
            "measured": float(self.measured),
            "target": float(self.target),
            "passed": bool(self.passed),
        }


@dataclass(frozen=True, eq=False)
class PlantValidationReport:
    """Every nominal run, the Monte-Carlo spreads, the existence grid and the checks.

    ``simulations[i]`` is the run behind ``runs[i]`` (for plots; not in ``to_dict``).

    Attributes
    ----------
    plant : PlantDescription
        The plant validated on.
    trajectory : Trajectory
        The moves run.
    runs : tuple of PlantRun
        Every nominal run.
    simulations : tuple of AxesRun
        The run behind each of ``runs``.
    monte_carlo : dict or None
        The Monte-Carlo spreads (None without Monte Carlo).
    grid : tuple of GridCheck
        The discrete existence condition per axis and law over the grid.
    hold_s : float
        Time at rest after the moves (the chattering window), s.
    flexible : tuple of FlexibleTruth or None
        Per axis the two-mass plant it ran on (None: its rigid model); empty: all rigid.
    """

    plant: PlantDescription
    trajectory: Trajectory
    runs: tuple[PlantRun, ...]
    simulations: tuple[AxesRun, ...] = field(repr=False)
    monte_carlo: dict[str, Any] | None
    grid: tuple[GridCheck, ...]
    hold_s: float
    flexible: tuple[FlexibleTruth | None, ...] = ()

    def checks(self) -> tuple[PlantCheck, ...]:
        """0 existence violations outside the band: nominal runs, Monte Carlo, grid."""
        nominal = _largest(
            r.metrics.existence_violation_fraction
            for r in self.runs
            if r.controller in SLIDING_MODE
        )
        checks = [
            PlantCheck("largest existence-violation share, sliding-mode runs", nominal, 0.0,
                       nominal == 0.0),
        ]  # fmt: skip
        if self.monte_carlo is not None:
            spread = _largest(
                s.distributions["existence_violation_fraction"].max
                for s in self.monte_carlo["summaries"]
                if s.controller in SLIDING_MODE
            )
            checks.append(
                PlantCheck("largest existence-violation share, Monte Carlo", spread, 0.0,
                           spread == 0.0)
            )  # fmt: skip
        violations = sum(c.n_violations for c in self.grid)
        checks.append(
            PlantCheck("existence violations over the state grid", violations, 0, violations == 0)
        )
        return (*checks, *self._chattering_checks())

    def _chattering_checks(self) -> list[PlantCheck]:
        """The recommended law's targets at rest, worst over loads and disturbances."""
        by = {(r.controller, r.disturbance, r.load_share): r.metrics for r in self.runs}
        smc = [(key, m) for key, m in by.items() if key[0] == "smc" and key[1] == "steady-load"]
        if not smc:
            return []
        checks = []
        plain = [(m, by.get(("smc-plain", *key[1:]))) for key, m in smc]
        if all(p is not None for _, p in plain):
            ratio = max(tv_ratio(m.tv_rate, p.tv_rate) for m, p in plain)
            text = (
                "steady load: input TV at rest, smc / smc-plain, worst axis and load "
                f"(<= {TV_RATIO_MAX:g})"
            )
            checks.append(PlantCheck(text, ratio, TV_RATIO_MAX, ratio <= TV_RATIO_MAX))
        changes = max(max(m.sign_changes_per_s) for _, m in smc)
        text = (
            "steady load: smc sign changes per s at rest, worst axis and load "
            f"(<= {SIGN_CHANGES_MAX:g})"
        )
        checks.append(PlantCheck(text, changes, SIGN_CHANGES_MAX, changes <= SIGN_CHANGES_MAX))
        return checks + self._load_checks()

    def _load_checks(self) -> list[PlantCheck]:
        """On the flexible axes: the loop's bandwidth against half of the anti-resonance, and
        the recommended law's load oscillation at rest (each passes at <= 1)."""
        steady = [r.load for r in self.runs
                  if r.controller == "smc" and r.disturbance == "steady-load"]  # fmt: skip
        found = flexible_checks(self.flexible, steady, self.plant.axes)
        return [PlantCheck(text, value, 1.0, value <= 1.0) for text, value in found]

    def to_dict(self) -> dict[str, Any]:
        """validation.json: schema, runs, then the plant, moves, Monte Carlo, grid and checks."""
        out: dict[str, Any] = {
            "schema": SCHEMA,
            "runs": [r.to_dict() for r in self.runs],
            "plant": self.plant.to_dict(),
            "trajectory": {
                "name": self.trajectory.name,
                "duration_s": float(self.trajectory.duration_s),
                "description": self.trajectory.description,
            },
        }
        if self.monte_carlo is not None:
            mc = dict(self.monte_carlo)
            mc["summaries"] = [s.to_dict() for s in mc["summaries"]]
            out["monte_carlo"] = mc
        out["existence_grid"] = [c.to_dict() for c in self.grid]
        if any(t is not None for t in self.flexible):
            out["resonance"] = [
                {"axis": axis.name, **({"plant": "rigid"} if t is None else t.to_dict())}
                for axis, t in zip(self.plant.axes, self.flexible, strict=True)
            ]
        out["checks"] = [c.to_dict() for c in self.checks()]
        return out

    def verdict(self, model: IdentifiedModel | None = None) -> Verdict:
        """Failed when one of :meth:`checks` fails (``smcid validate --plant`` exits 3).

        Parameters
        ----------
        model : IdentifiedModel, optional
            The model the design came from: one that failed its own quality check
            (:func:`smcid.identify.quality_verdict`) fails the sign-off too.

        Returns
        -------
        Verdict
            The failed checks, then the model's failures.
        """
        verdict = Verdict(tuple(c.description for c in self.checks() if not c.passed))
        if model is None:
            return verdict
        from smcid.identify._quality import quality_verdict

        return verdict + quality_verdict(model)

    def summary(self) -> dict[str, Any]:
        """A digest for stdout: per run the largest error and TV rate; the checks."""
        return {
            "schema": SCHEMA,
            "runs": [
                {
                    "controller": r.controller,
                    "disturbance": r.disturbance,
                    "max_error": list(r.metrics.max_error),
                    "tv_rate_max": max(r.metrics.tv_rate),
                }
                for r in self.runs
            ],
            "checks": [c.to_dict() for c in self.checks()],
        }


def validate_plant(
    gains: GainDesign,
    plant: PlantDescription,
    *,
    controllers: Sequence[str] = AXIS_CONTROLLER_NAMES,
    trajectory: str | Path | None = None,
    monte_carlo: int = 0,
    seed: int = 0,
    hold_s: float = DEFAULT_HOLD_S,
    model: IdentifiedModel | None = None,
    progress: Progress | None = None,
    source: str = "plant.json",
    instruments: bool = True,
    flexible: bool = True,
) -> PlantValidationReport:
    """Validate ``gains`` on the axes of ``plant`` (module notes).

    Parameters
    ----------
    gains : GainDesign
        The design (its identified J, B, k, slopes, bands, sampling period per axis).
    plant : PlantDescription
        The plant: every gains axis must be in it (rates, range, F range, drive limit).
    controllers : sequence of str
        From :data:`~smcid.smc_design.control._axis_baselines.AXIS_CONTROLLER_NAMES`.
    trajectory : path, optional
        A CSV ``time_s`` + one column per axis name instead of the plant's moves.
    monte_carlo : int
        Number of perturbed plants (0: none).
    seed : int
        Seed of every random draw (walks and plants).
    hold_s : float
        Time at rest after the moves, s: the chattering window.
    model : IdentifiedModel, optional
        Its J, B standard errors set the Monte-Carlo spread (default: the gains').
    progress : callable, optional
        ``progress(done, total)`` after each simulated batch.
    source : str
        The plant's file name for messages.
    instruments : bool
        Read each axis through the plant's measurement and drive it through its actuator
        (True, the default); False: the true state and an exact, instant drive.
    flexible : bool
        Run an axis whose gains carry a ``resonance`` on its two-mass plant (True, the default;
        :mod:`smcid.smc_design.evaluation._flexible_plant`); False: on its rigid model.

    Returns
    -------
    PlantValidationReport
        The plant, the trajectory, every nominal run with its simulation, the Monte-Carlo
        spreads (when run), the existence grid and the hold time (s).

    Raises
    ------
    DataError
        A gains axis missing from the plant, bad options, unknown controllers.
    SimulationError
        A run diverged.
    """
    plan = _Plan.of(gains, plant, controllers, trajectory, hold_s, source, instruments)
    plan = replace(plan, truths=flexible_truths(gains, model, flexible=flexible))
    if isinstance(monte_carlo, bool) or int(monte_carlo) != monte_carlo or monte_carlo < 0:
        raise DataError(f"monte_carlo={monte_carlo} must be an integer >= 0")
    total = len(plan.controllers) * len(DISTURBANCES) * (2 if monte_carlo else 1)
    steps = _Steps(total, progress)
    runs, sims = _nominal_runs(plan, int(seed), steps)
    mc, mc_sims = None, []
    if monte_carlo:
        mc, mc_sims = _monte_carlo(plan, int(monte_carlo), int(seed), model, steps)
    sliding = [sim for run, sim in zip(runs, sims, strict=True) if run.controller in SLIDING_MODE]
    grid = _grid(plan, [*sliding, *mc_sims] or sims)
    return PlantValidationReport(
        plant=plan.plant,
        trajectory=plan.move,
        runs=tuple(runs),
        simulations=tuple(sims),
        monte_carlo=mc,
        grid=grid,
        hold_s=plan.hold_s,
        flexible=plan.truths,
    )


@dataclass(frozen=True, eq=False)
class _Plan:
    """What every run shares: the gains, the plant axes in the gains' order, the move."""

    gains: GainDesign
    plant: PlantDescription
    controllers: tuple[str, ...]
    move: Trajectory
    hold_s: float
    instruments: bool = True
    truths: tuple[FlexibleTruth | None, ...] = ()

    @classmethod
    def of(
        cls,
        gains: GainDesign,
        plant: PlantDescription,
        controllers: Sequence[str],
        trajectory: str | Path | None,
        hold_s: float,
        source: str,
        instruments: bool = True,
    ) -> _Plan:
        if not (math.isfinite(hold_s) and hold_s > 0):
            raise DataError(f"hold_s={hold_s} must be a finite number > 0")
        names = [str(c).strip() for c in controllers]
        if not names or len(set(names)) != len(names):
            raise DataError(f"controllers={','.join(names)} must list controllers, each once")
        for name in names:
            if name not in AXIS_CONTROLLER_NAMES:
                valid = ", ".join(AXIS_CONTROLLER_NAMES)
                raise DataError(f"controller={name!r} must be one of {valid}")
        for name in gains.names:
            if name not in plant.names:
                raise DataError(
                    f"{source}: axis {name!r} of the gains is missing "
                    f"(plant axes: {', '.join(plant.names)})"
                )
        axes = PlantDescription(tuple(plant.axis(n) for n in gains.names))
        move = (
            plant_moves(axes)
            if trajectory is None
            else load_axes_trajectory(
                trajectory,
                gains.names,
                units=[a.length_unit for a in axes.axes],
                ranges=[a.range for a in axes.axes],
            )
        )
        return cls(gains, axes, tuple(names), move, float(hold_s), bool(instruments))

    @property
    def t_end_s(self) -> float:
        """The moves and the hold at rest, s."""
        return self.move.duration_s + self.hold_s

    @property
    def ts_s(self) -> float:
        """The gains' sampling period (the first axis'; a design has one), s."""
        return self.gains.axes[0].ts_s

    def simulate_cases(
        self, plants: list[list[AxisPlant]], disturbances: dict[str, Any], steps: _Steps
    ) -> dict[tuple[str, str], list[AxesRun]]:
        """Every controller under every disturbance on ``plants`` (one run per plant), as rows
        of few batches (:mod:`smcid.smc_design.evaluation._stacking`): at most
        ``MAX_BATCH_ROWS`` rows each; ``{(disturbance, controller): runs}``."""
        cases = [(kind, name) for kind in disturbances for name in self.controllers]
        per_batch = max(1, MAX_BATCH_ROWS // len(plants))
        out: dict[tuple[str, str], list[AxesRun]] = {}
        for start in range(0, len(cases), per_batch):
            chunk = cases[start : start + per_batch]
            rows = {case: np.arange(i * len(plants), (i + 1) * len(plants))
                    for i, case in enumerate(chunk)}  # fmt: skip
            names = list(dict.fromkeys(name for _, name in chunk))
            controller = StackedController(
                [(make_axis_controller(name, self.gains),
                  np.concatenate([r for (_, n), r in rows.items() if n == name]))
                 for name in names]
            )  # fmt: skip
            kinds = list(dict.fromkeys(kind for kind, _ in chunk))
            disturbance = StackedDisturbance(
                [(tiled(disturbances[kind], sum(k == kind for k, _ in chunk)),
                  np.concatenate([r for (k, _), r in rows.items() if k == kind]))
                 for kind in kinds]
            )  # fmt: skip
            batch = self.simulate(controller, plants * len(chunk), disturbance)
            for case, indices in rows.items():
                out[case] = [batch.run(int(i)) for i in indices]
                steps.step()
        return out

    def simulate(self, controller: Any, plants: list[list[AxisPlant]], disturbance: Any) -> AxesRun:
        """One batch: ``controller`` (a name or a controller) on ``plants``."""
        if isinstance(controller, str):
            controller = make_axis_controller(controller, self.gains)
        ideal = not self.instruments
        return simulate_axes(
            plants,
            controller,
            self.move,
            names=self.gains.names,
            disturbance=disturbance,
            ts_s=self.ts_s,
            t_end_s=self.t_end_s,
            u_limit=[a.u_max for a in self.plant.axes],
            measurements=[Measurement() if ideal else a.measurement for a in self.plant.axes],
            actuators=[Actuator() if ideal else a.actuator for a in self.plant.axes],
        )

    def true_axis(self, index: int, J: float, B: float) -> AxisPlant | TwoMassAxis:
        """Axis ``index`` with inertia J, damping B and the friction curve the gains record:
        its two-mass plant when it is flexible (:mod:`smcid.smc_design.evaluation.
        _flexible_plant`)."""
        axis = self.gains.axes[index]
        curve = axis.friction
        if curve is not None and (
            curve.Fc_pos != curve.Fc_neg or curve.static_pos != curve.static_neg
        ):
            raise DataError(
                f"{axis.name}: an asymmetric friction curve is not simulated yet; "
                "validate with a symmetric (coulomb or stribeck) model"
            )
        truth = self.truths[index] if self.truths else None
        if truth is not None:
            return truth.plant(J, B, axis.k, curve)
        if curve is None:
            return AxisPlant(J, B, k=axis.k)
        return AxisPlant(J, B, k=axis.k, Fc=curve.Fc_pos, Fs=curve.static_pos,
                         stribeck_velocity=curve.vs)  # fmt: skip

    def loads(self) -> tuple[list[float], list[float]]:
        """Per axis the range of F(t): the plant's F range (not the gains': gains checked on a
        harsher plant must meet its forces) less the friction the plant simulates."""
        lows, highs = [], []
        for axis, plant_axis in zip(self.gains.axes, self.plant.axes, strict=True):
            friction = (0.0, 0.0)
            if axis.friction is not None:
                friction = friction_range(axis.friction, model_values(axis)[1], plant_axis.qd_max)
            low, high = load_range((plant_axis.F_min, plant_axis.F_max), friction)
            lows.append(low)
            highs.append(high)
        return lows, highs

    def metrics(self, run: AxesRun, controller: str) -> RunMetrics:
        """The run's metrics, existence outside the band ``controller`` claims."""
        variant = controller if controller in SMC_VARIANTS else "smc-plain"
        band = claimed_band(self.gains, variant, measured=self.instruments)
        return joint_metrics(run, gains=self.gains, steady_window_s=self.hold_s, band=band)

    def disturbances(self, seeds: Sequence[int], shares: Sequence[float]) -> dict[str, Any]:
        """The worst case, one random walk per seed and one steady load per share of the load
        range, for runs of ``len(seeds) == len(shares)`` plants."""
        f_min, f_max = self.loads()
        n = round(self.t_end_s / self.ts_s) + 1
        return {
            "worst-case": WorstCaseDisturbance(f_min, f_max, [a.c for a in self.gains.axes]),
            "random-walk": random_walk_disturbance(
                f_min, f_max, n_samples=n, ts_s=self.ts_s, seeds=seeds
            ),
            "steady-load": steady_load_disturbance(f_min, f_max, shares, ts_s=self.ts_s),
        }


class _Steps:
    """Counts simulated batches for ``progress(done, total)``."""

    def __init__(self, total: int, progress: Progress | None):
        self.total, self.done, self.progress = total, 0, progress

    def step(self) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total)


def _nominal_runs(plan: _Plan, seed: int, steps: _Steps) -> tuple[list[PlantRun], list[AxesRun]]:
    """Every controller under each disturbance, at each load share (one batch each)."""
    shares = LOAD_SHARES
    plants = [
        [plan.true_axis(i, _load_inertia(a, p, share), model_values(a)[1])
         for i, (a, p) in enumerate(zip(plan.gains.axes, plan.plant.axes, strict=True))]
        for share in shares
    ]  # fmt: skip
    runs, sims = [], []
    cases = plan.simulate_cases(plants, plan.disturbances([seed] * len(shares), shares), steps)
    for (kind, name), batch in cases.items():
        for sim, share in zip(batch, shares, strict=True):
            load = load_metrics(sim, plan.truths, plan.hold_s)
            runs.append(PlantRun(name, plan.move.name, kind, plan.metrics(sim, name), share, load))
            sims.append(sim)
    return runs, sims


def _load_inertia(axis: AxisGains, plant_axis: Any, share: float) -> float:
    """J at ``share`` of the plant's load range (the identified J without one)."""
    J = model_values(axis)[0]
    if plant_axis.J_range is None:
        return J
    low, high = plant_axis.J_range
    return low + share * (high - low)


def _monte_carlo(
    plan: _Plan, n_draws: int, seed: int, model: IdentifiedModel | None, steps: _Steps
) -> tuple[dict[str, Any], list[AxesRun]]:
    """The spreads over ``n_draws`` plants and the sliding-mode runs (for the grid's box)."""
    rng = np.random.default_rng(seed)
    sigmas = _sigmas(plan.gains, model)
    z = np.clip(rng.standard_normal((n_draws, 2, len(sigmas))), -TRUNCATION_SIGMA, TRUNCATION_SIGMA)
    share = rng.uniform(0.0, 1.0, (n_draws, len(sigmas)))
    walk_seeds = [int(v) for v in rng.integers(0, 2**31, n_draws)]
    steady_shares = rng.uniform(0.0, 1.0, n_draws)
    plants = []
    for d in range(n_draws):
        row = []
        for i, (axis, plant_axis) in enumerate(zip(plan.gains.axes, plan.plant.axes, strict=True)):
            J, B, _k = model_values(axis)
            lo, hi = (J, J) if plant_axis.J_range is None else plant_axis.J_range
            lo, hi = min(lo, J), max(hi, J)
            j_draw = lo + share[d, i] * (hi - lo) + sigmas[i][0] * z[d, 0, i]
            row.append(plan.true_axis(i, j_draw, B + sigmas[i][1] * z[d, 1, i]))
        plants.append(row)
    summaries, sliding = [], []
    cases = plan.simulate_cases(plants, plan.disturbances(walk_seeds, steady_shares), steps)
    for (kind, name), batch in cases.items():
        metrics = [plan.metrics(run, name) for run in batch]
        summaries.append(
            PlantSpread(
                name,
                kind,
                n_draws,
                {k: Distribution.of([getattr(m, k) for m in metrics]) for k in PLANT_MC_METRICS},
            )
        )
        if name in SLIDING_MODE:
            sliding.extend(batch)
    summary = {
        "n_draws": n_draws,
        "seed": seed,
        "J_stderr": [s[0] for s in sigmas],
        "B_stderr": [s[1] for s in sigmas],
        "uncertainty_source": "model" if model is not None else "gains_identified",
        "truncation_sigma": TRUNCATION_SIGMA,
        "summaries": summaries,
    }
    return summary, sliding


def _sigmas(gains: GainDesign, model: IdentifiedModel | None) -> list[tuple[float, float]]:
    """(σ_J, σ_B) per axis: the model's standard errors, else the gains' identified ones."""
    out = []
    for axis in gains.axes:
        source = model.axis(axis.name).parameters if model is not None else axis.identified
        if source is None:
            out.append((0.0, 0.0))
            continue
        out.append((float(source.J_stderr or 0.0), float(source.B_stderr or 0.0)))
    return out


def _grid(plan: _Plan, sims: Sequence[AxesRun]) -> tuple[GridCheck, ...]:
    """The existence grid over ``GRID_FACTOR`` times the sliding-mode runs' largest ``|e|``
    and ``|s|``."""
    n_axes = len(plan.gains.axes)
    e_max, s_max = np.zeros(n_axes), np.zeros(n_axes)
    c = [a.c for a in plan.gains.axes]
    for sim in sims:
        e = np.asarray(sim.q) - sim.qd
        s = sliding_variable(e, np.asarray(sim.dq) - sim.dqd, c)
        e_max = np.maximum(e_max, np.max(np.abs(e), axis=-1))
        s_max = np.maximum(s_max, np.max(np.abs(s), axis=-1))
    return existence_grid(
        plan.gains, plan.plant.axes, e_max=GRID_FACTOR * e_max, s_max=GRID_FACTOR * s_max
    )


def _largest(values: Any) -> float:
    """The largest finite number among ``values`` (numbers or per-axis sequences), 0 if none."""
    flat = []
    for v in values:
        flat.extend(v if isinstance(v, list | tuple) else [v])
    finite = [float(x) for x in flat if x is not None and math.isfinite(float(x))]
    return max(finite, default=0.0)
