"""What the report concludes, computed from the design and the validation runs.

Nothing here is written in advance: the sign-off checks, the verdict and every explanatory
sentence are built from the numbers of the runs they describe (errors, input total
variation, the plant's moved mass, the disturbance envelope), so a different design or robot
gets different sentences, and a sentence whose premise does not hold is left out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smcid.identify._quality import quality_failures
from smcid.smc_design.evaluation._metrics import end_effector_error_m
from smcid.smc_design.plant._params import AXIS_NAMES
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.reporting._formatting import (
    LINEAR_AXIS_INDEX,
    error_unit,
    fmt,
    percent,
    ratio,
    times,
)

#: The sliding-mode variants of the validation (the others are PD and computed torque).
SLIDING_MODE_LAWS = ("smc", "smc-deadzone", "smc-plain")
#: The law gains.json is meant to run on the robot (the paper's final law).
FINAL_LAW = "smc"
#: Largest acceptable end-effector error of the final law, mm: the paper's SMC reaches
#: 0.75 mm in simulation with 8 kg and stays below 0.8 mm in its experiment.
EE_ERROR_TARGET_MM = 1.0
#: A change of the error by less than this fraction is "about the same".
_SAME = 0.1


@dataclass(frozen=True)
class Check:
    """One sign-off check: what was asked, what was measured, and what to do if it fails."""

    name: str
    measured: str
    target: str
    passed: bool
    advice: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "check": self.name,
            "measured": self.measured,
            "target": self.target,
            "passed": bool(self.passed),
        }


@dataclass(frozen=True)
class _Run:
    metrics: Any
    sim: Any


def _index(validation: Any) -> dict[tuple[str, float, str], _Run]:
    return {
        (r.trajectory, float(r.payload_kg), r.controller): _Run(r.metrics, s)
        for r, s in zip(validation.runs, validation.simulations, strict=True)
    }


def trajectories(validation: Any) -> list[str]:
    """The validation's trajectories, in run order."""
    return list(dict.fromkeys(r.trajectory for r in validation.runs))


def payloads(validation: Any, trajectory: str) -> list[float]:
    """The payloads run on ``trajectory``, kg, ascending."""
    return sorted({float(r.payload_kg) for r in validation.runs if r.trajectory == trajectory})


# --- sign-off checks -------------------------------------------------------------------------


def sign_off_checks(
    design: Any, validation: Any, params: Any, *, model: Any = None, compare: Any = None
) -> tuple[Check, ...]:
    """The checks a gain design must pass before it goes on the robot.

    Parameters
    ----------
    design : GainDesign
        Its Eq. 15 inequalities must all hold with the required margin.
    validation : ValidationReport
        The sliding-mode runs must keep the sampled existence condition, the final law must
        reach the sliding band on every axis and stay within ``EE_ERROR_TARGET_MM``; with a
        Monte Carlo, also over every drawn robot.
    params : ScaraParams
        The robot validated on (which axis sets an end-effector error).
    model : IdentifiedModel, optional
        Each axis must pass identification's quality check (fit, relative standard errors).
    compare : CompareResult, optional
        ``smcid compare``'s residual test: every axis' residuals white.
    """
    checks = [margin_check(design), *_simulation_checks(design, validation, params)]
    if validation.monte_carlo is not None:
        checks += _monte_carlo_checks(validation.monte_carlo)
    return (*checks, *evidence_checks(model, compare))


def evidence_checks(model: Any = None, compare: Any = None) -> tuple[Check, ...]:
    """The sign-off checks of the identification behind a design, for every plant: each axis
    passes identification's quality check (exit 3 of ``smcid identify`` fails it, with the
    cause), and ``smcid compare``'s residuals are white on every axis."""
    checks = []
    if model is not None:
        failures = [f for axis in model.axes for f in quality_failures(axis)]
        fits = [a.fit_percent for a in model.axes if a.fit_percent is not None]
        checks.append(
            Check(
                "identification quality (fit ≥ 50 %, J and B standard errors ≤ 20 %)",
                f"worst fit {fmt(min(fits), 3)} %" if fits else "no fit figure",
                "every axis",
                not failures,
                "re-identify: " + "; ".join(failures) if failures else "",
            )
        )
    if compare is not None:
        coloured = [a.name for a in compare.axes if a.white is False]
        checks.append(
            Check(
                "residuals white (smcid compare, lags 1–25 inside the 99 % band)",
                "coloured on " + ", ".join(coloured) if coloured else "white on every axis",
                "every axis",
                not coloured,
                f"the model misses dynamics on {', '.join(coloured)}: look for a resonance or "
                "friction the model lacks before trusting its J and B",
            )
        )
    return tuple(checks)


def margin_check(design: Any) -> Check:
    rows = [r for r in design.inequalities() if r.margin is not None]
    worst = min(rows, key=lambda r: r.margin, default=None)
    short = [r for r in rows if r.margin < design.margin * (1.0 - 1e-9)]
    measured = "–" if worst is None else f"{percent(worst.margin)} % ({worst.axis} {worst.term})"
    return Check(
        "Eq. 15: every sufficient inequality holds with the required margin",
        f"smallest margin {measured}",
        f"≥ {percent(design.margin)} %",
        not short,
        "re-run smcid design with a smaller --slope on "
        + ", ".join(sorted({r.axis for r in short}))
        + " (c must stay below B/J)",
    )


def _simulation_checks(design: Any, validation: Any, params: Any) -> list[Check]:
    runs = list(zip(validation.runs, validation.simulations, strict=True))
    sliding = [(r, s) for r, s in runs if r.controller in SLIDING_MODE_LAWS]
    final = [(r, s) for r, s in runs if r.controller == FINAL_LAW]
    checks = []
    if sliding:
        worst = max(
            (
                (r, i, v)
                for r, _ in sliding
                for i, v in enumerate(r.metrics.existence_violation_fraction)
            ),
            key=lambda item: -1.0 if item[2] is None else item[2],
        )
        run, axis, value = worst
        names = run_axis_names(design, len(run.metrics.max_error))
        where = f"{run.controller}, {names[axis]}, {run.payload_kg:g} kg"
        checks.append(
            Check(
                "sampled existence condition in simulation: |s[k+1]| < |s[k]| outside the band",
                f"worst {percent(value or 0.0)} % of samples ({where})",
                "0 % (sliding-mode laws)",
                not value,
                f"the switching does not shrink |s| on {names[axis]}: lower its "
                "slope c or raise --margin, then validate again",
            )
        )
    if final:
        unreached = [
            f"{name} at {r.payload_kg:g} kg"
            for r, _ in final
            for name, t in zip(
                run_axis_names(design, len(r.metrics.reaching_time_s)),
                r.metrics.reaching_time_s,
                strict=True,
            )
            if t is None and name in design.names
        ]
        checks.append(
            Check(
                f"{FINAL_LAW} reaches the sliding band |s| ≤ ε on every axis and payload",
                "reached" if not unreached else "not reached: " + ", ".join(unreached),
                "every axis",
                not unreached,
                "an axis that never slides is held by its proportional start-up gain only: "
                "check its ε and the gains above it in the hierarchy",
            )
        )
        run, sim = max(final, key=lambda item: item[0].metrics.ee_max_error_mm)
        error = run.metrics.ee_max_error_mm
        checks.append(
            Check(
                f"{FINAL_LAW} end-effector max error ≤ {EE_ERROR_TARGET_MM:g} mm at every payload",
                f"{fmt(error)} mm ({run.trajectory}, {run.payload_kg:g} kg)",
                f"≤ {EE_ERROR_TARGET_MM:g} mm",
                error <= EE_ERROR_TARGET_MM,
                f"the error is set by "
                f"{run_axis_names(design, len(sim.q))[_dominant_axis(sim, params)]}: "
                "a steeper slope c on that axis (still below B/J) narrows the error for the "
                "same sliding band",
            )
        )
    return checks


def run_axis_names(design: Any, n_axes: int) -> tuple[str, ...]:
    """The axis names of a run's rows: the design's, or the robot's for a design of some of its
    axes (the others held)."""
    return tuple(design.names) if len(design.axes) == n_axes else AXIS_NAMES[:n_axes]


def _monte_carlo_checks(mc: Any) -> list[Check]:
    checks = []
    for summary in mc.summaries:
        if summary.controller != FINAL_LAW:
            continue
        worst = summary.ee_max_error_mm.max
        checks.append(
            Check(
                f"Monte Carlo ({mc.n_draws} robots, {summary.trajectory}): {FINAL_LAW} "
                f"end-effector max error ≤ {EE_ERROR_TARGET_MM:g} mm on every robot",
                f"worst {fmt(worst)} mm",
                f"≤ {EE_ERROR_TARGET_MM:g} mm",
                worst is not None and worst <= EE_ERROR_TARGET_MM,
                "the gains do not cover the identified uncertainty: re-identify with more "
                "periods (smaller standard errors) or raise --margin",
            )
        )
    return checks


# --- explanations ------------------------------------------------------------------------------


def axis_contributions_mm(sim: Any, params: Any) -> np.ndarray:
    """Per axis, the largest end-effector error (mm) its own tracking error alone would cause.

    Axis i's contribution is the tool distance between ``q_d`` and ``q_d`` with axis i moved
    by its error ``e_i(t)``, maximised over the run.
    """
    q, qd = np.asarray(sim.q, dtype=float), np.asarray(sim.qd, dtype=float)
    out = []
    for i in range(q.shape[0]):
        alone = qd.copy()
        alone[i] = q[i]
        out.append(1e3 * float(np.max(end_effector_error_m(params, alone, qd))))
    return np.array(out)


def _dominant_axis(sim: Any, params: Any) -> int:
    return int(np.argmax(axis_contributions_mm(sim, params)))


def _moved_inertia(params: Any, payload_kg: float, sim: Any, index: int) -> float:
    """J of axis ``index`` (kg·m², kg on the linear axis) with the payload, at the run's start."""
    model = ScaraModel(params, payload_kg=payload_kg)
    return float(model.axis_models(np.asarray(sim.q, dtype=float)[:, 0])[index].J)


def _rest_load(envelope: Any, name: str, payload_kg: float) -> float | None:
    """F of axis ``name`` at the end of the move (at rest) for ``payload_kg``, if computed."""
    if envelope is None or name not in envelope.names:
        return None
    for j, m in enumerate(envelope.payloads_kg):
        if math.isclose(float(m), payload_kg, abs_tol=1e-9):
            return float(np.asarray(envelope.axis(name).F_series[j])[-1])
    return None


def payload_effect(validation: Any, params: Any, names: Sequence[str]) -> list[str]:
    """Why the final law's end-effector error changes from the lightest to the heaviest payload.

    Names the axis that sets the error and, when the error falls as the moved mass grows,
    the mechanism: the same switching gains accelerate a heavier axis less per sample, so
    s = c·e + ė moves less per switching step. Nothing when either run is missing.
    """
    runs = _index(validation)
    sentences = []
    for trajectory in trajectories(validation):
        light, heavy = payloads(validation, trajectory)[0], payloads(validation, trajectory)[-1]
        a, b = runs.get((trajectory, light, FINAL_LAW)), runs.get((trajectory, heavy, FINAL_LAW))
        if a is None or b is None or light == heavy:
            continue
        e0, e1 = a.metrics.ee_max_error_mm, b.metrics.ee_max_error_mm
        change = ratio(e1, e0)
        verb = "falls" if change < 1 - _SAME else "rises" if change > 1 + _SAME else "stays"
        d = int(np.argmax(axis_contributions_mm(a.sim, params)))
        c0 = axis_contributions_mm(a.sim, params)[d]
        c1 = axis_contributions_mm(b.sim, params)[d]
        text = (
            f"On {trajectory}, {FINAL_LAW}'s end-effector error {verb} from {fmt(e0, 3)} mm "
            f"at {light:g} kg to {fmt(e1, 3)} mm at {heavy:g} kg ({times(change)}). "
            f"{names[d]} sets it: its error alone moves the tool by {fmt(c0, 3)} and "
            f"{fmt(c1, 3)} mm."
        )
        j0, j1 = (_moved_inertia(params, m, s.sim, d) for m, s in ((light, a), (heavy, b)))
        unit = "kg" if d == LINEAR_AXIS_INDEX else "kg·m²"
        if verb == "falls" and j1 > j0 * (1 + _SAME):
            ts_ms = 1e3 * float(a.sim.ts_s)
            text += (
                f" The switching gains are the same at both payloads, but with {heavy:g} kg "
                f"{names[d]} moves {times(j1 / j0)} the {'mass' if unit == 'kg' else 'inertia'} "
                f"({fmt(j0, 3)} → {fmt(j1, 3)} {unit}): each {ts_ms:g} ms switching step "
                "changes its velocity, and with it s = c·e + ė, that much less, so the "
                "sliding band narrows and the error it leaves shrinks."
            )
        elif verb != "stays":
            text += f" Its moved inertia goes from {fmt(j0, 3)} to {fmt(j1, 3)} {unit}."
        sentences.append(text)
    return sentences


def computed_torque_comparison(
    validation: Any, params: Any, envelope: Any, names: Sequence[str]
) -> list[str]:
    """Why computed torque (nominal model, no payload) beats or loses to the final law.

    Per payload with both runs: the ratio of their end-effector errors; at 0 kg the model is
    exact; with a payload, the load at rest it does not know about (from the envelope) and
    the error it leaves at rest on the axis that sets its error.
    """
    runs = _index(validation)
    sentences = []
    for trajectory in trajectories(validation):
        for payload in payloads(validation, trajectory):
            ct = runs.get((trajectory, payload, "ct"))
            smc = runs.get((trajectory, payload, FINAL_LAW))
            if ct is None or smc is None:
                continue
            e_ct, e_smc = ct.metrics.ee_max_error_mm, smc.metrics.ee_max_error_mm
            head = (
                f"{trajectory}, {payload:g} kg: ct {fmt(e_ct, 3)} mm, "
                f"{FINAL_LAW} {fmt(e_smc, 3)} mm"
            )
            outcome = (
                f"ct is {times(ratio(e_smc, e_ct))} better"
                if e_ct < e_smc
                else f"{FINAL_LAW} is {times(ratio(e_ct, e_smc))} better"
            )
            if payload == 0.0:
                sentences.append(
                    f"{head}: {outcome}. Computed torque's model is the nominal robot without "
                    "payload, exact here, so its feedforward cancels the dynamics before an "
                    "error appears; the sliding-mode law corrects the error after it appears, "
                    "by switching at every sample, and leaves the error of its sampled sliding "
                    "band."
                )
                continue
            d = int(np.argmax(axis_contributions_mm(ct.sim, params)))
            unit, scale = error_unit(d)
            e_rest = scale * abs(float(np.asarray(ct.sim.q)[d, -1] - np.asarray(ct.sim.qd)[d, -1]))
            text = f"{head}: {outcome}. Computed torque's model lacks the {payload:g} kg"
            loaded = _rest_load(envelope, names[d], payload)
            unloaded = _rest_load(envelope, names[d], 0.0)
            force = "N" if d == LINEAR_AXIS_INDEX else "N·m"
            if loaded is not None and unloaded is not None:
                text += (
                    f": on {names[d]} it meets {fmt(abs(loaded - unloaded), 3)} {force} more "
                    "load at rest than it expects, which only its feedback opposes"
                )
            text += (
                f"; {names[d]}'s error stays at {fmt(e_rest, 3)} {unit} at rest. The "
                "switching gains cover the whole payload range of the disturbance envelope, "
                "so the sliding mode holds without knowing the payload."
            )
            sentences.append(text)
    return sentences


def dead_zone_tradeoff(validation: Any, *, tv_unit: str = "V/s") -> list[str]:
    """What the dead zones cost in end-effector error and save in input chattering, per payload.

    Against plain switching (``smc-plain``): the total variation of u at rest summed over the
    axes, and the end-effector max error, for the discrete (``smc-deadzone``) and the
    continuous (``smc``) dead zone. ``tv_unit`` is the unit of that total variation (the
    drives' input unit per second).
    """
    runs = _index(validation)
    sentences = []
    for trajectory in trajectories(validation):
        for payload in payloads(validation, trajectory):
            plain = runs.get((trajectory, payload, "smc-plain"))
            if plain is None:
                continue
            tv_plain = float(sum(plain.metrics.tv_rate))
            e_plain = plain.metrics.ee_max_error_mm
            parts = []
            for law, name in (
                ("smc-deadzone", "the dead zone"),
                ("smc", "the continuous dead zone"),
            ):
                run = runs.get((trajectory, payload, law))
                if run is None:
                    continue
                tv = float(sum(run.metrics.tv_rate))
                delta = run.metrics.ee_max_error_mm - e_plain
                cost = (
                    f"costs {fmt(delta, 2)} mm of end-effector error"
                    if delta > 0
                    else f"also lowers the end-effector error by {fmt(-delta, 2)} mm"
                )
                parts.append(
                    f"{name} ({law}) cuts the input's total variation at rest from "
                    f"{fmt(tv_plain, 3)} to {fmt(tv, 3)} {tv_unit} "
                    f"({times(ratio(tv_plain, tv))} less) "
                    f"and {cost} ({fmt(e_plain, 3)} → {fmt(run.metrics.ee_max_error_mm, 3)} mm)"
                )
            if parts:
                sentences.append(f"{trajectory}, {payload:g} kg: " + "; ".join(parts) + ".")
    return sentences
