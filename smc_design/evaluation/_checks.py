"""The comparison checks of a validation: the paper's figures and the chattering targets.

From the runs of a :class:`~smcid.smc_design.evaluation._validation.ValidationReport`, per
trajectory (docs/method.md §10.5):

* the paper's simulation figures: with the lightest payload m0 and the heaviest m1 of the
  report, SMC end-effector max error ≤ 1 mm (at every payload) and, at m1, ≤ 1.5 × its error
  at m0; computed torque at m1 ≥ 5 × worse than SMC; per payload, the dead zone's input TV rate
  (summed over axes) ≤ 1/5 of plain switching's, the recommended law's ≤ the dead zone's, with
  an end-effector error ≤ 2 × plain's;
* the recommended law's chattering (docs/method.md §9.9): per payload and axis, its TV rate
  ≤ 1/5 of ``smc-plain``'s and ≤ 50 sign changes per second, and on every axis that carries a
  load at rest (gravity) an error at the end of the hold ≤ 0.02 mm (mrad on a revolute axis);
* the same chattering targets over the Monte-Carlo draws (each draw against ``smc-plain`` on
  the same robot), when the report has them.

A check whose controllers were not run is left out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

#: The recommended law's chattering targets: TV rate against plain switching, per axis.
TV_RATIO_MAX = 0.2
#: Sign changes of u per second, per axis.
SIGN_CHANGES_MAX = 50.0
#: End-effector max error, mm.
EE_ERROR_MAX_MM = 1.0
#: Error at the end of the hold on an axis with a load at rest, mm (mrad).
REST_ERROR_MAX_MM = 0.02


@dataclass(frozen=True)
class ComparisonCheck:
    """One comparison figure measured against its target.

    ``measured`` and ``target`` are in the unit the description names (mm, 1/s, or a ratio).

    Attributes
    ----------
    trajectory : str
        The move the runs compared followed.
    payload_kg : float
        Their payload, kg.
    description : str
        What is compared, naming the unit.
    measured, target : float
        The figure and its target.
    passed : bool
        The figure meets its target.
    """

    trajectory: str
    payload_kg: float
    description: str
    measured: float
    target: float
    passed: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "trajectory": self.trajectory,
            "payload_kg": float(self.payload_kg),
            "check": self.description,
            "measured": float(self.measured) if math.isfinite(self.measured) else None,
            "target": float(self.target),
            "passed": bool(self.passed),
        }


def comparison_checks(report: Any) -> tuple[ComparisonCheck, ...]:
    """Every check of the module docstring the report's runs allow, in trajectory order.

    Parameters
    ----------
    report : ValidationReport
        The validation: its ``runs`` (trajectory, payload in kg, controller) and, when it ran,
        its ``monte_carlo`` summary.

    Returns
    -------
    tuple of ComparisonCheck
        The paper's and the chattering checks of each trajectory (payloads in increasing order),
        then the Monte-Carlo checks; a check whose runs are missing is left out.
    """
    by_key = {(r.trajectory, r.payload_kg, r.controller): r for r in report.runs}
    checks: list[ComparisonCheck] = []
    for traj in dict.fromkeys(r.trajectory for r in report.runs):
        payloads = sorted({r.payload_kg for r in report.runs if r.trajectory == traj})

        def get(payload: float, name: str, traj: str = traj) -> Any:
            return by_key.get((traj, payload, name))

        checks += _paper_checks(traj, payloads, get)
        for payload in payloads:
            checks += _chattering_checks(
                traj, payload, get(payload, "smc"), get(payload, "smc-plain"), report
            )
    monte_carlo = getattr(report, "monte_carlo", None)
    if monte_carlo is not None:
        checks += list(monte_carlo.checks)
    return tuple(checks)


def _paper_checks(traj: str, payloads: list[float], get: Any) -> list[ComparisonCheck]:
    """The paper's simulation figures (module docstring, first item)."""
    checks: list[ComparisonCheck] = []

    def add(payload: float, text: str, measured: float, target: float, ok: bool) -> None:
        checks.append(ComparisonCheck(traj, payload, text, measured, target, ok))

    light, heavy = payloads[0], payloads[-1]
    for payload in payloads:
        smc = get(payload, "smc")
        if smc is not None:
            e = smc.metrics.ee_max_error_mm
            add(payload, "smc end-effector max error (mm) <= 1", e, 1.0, e <= EE_ERROR_MAX_MM)
    smc_h, smc_l, ct_h = get(heavy, "smc"), get(light, "smc"), get(heavy, "ct")
    if smc_h is not None:
        e = smc_h.metrics.ee_max_error_mm
        if smc_l is not None and heavy != light:
            ratio = _ratio(e, smc_l.metrics.ee_max_error_mm)
            text = f"smc error ratio {heavy:g} kg / {light:g} kg <= 1.5"
            add(heavy, text, ratio, 1.5, ratio <= 1.5)
        if ct_h is not None:
            ratio = _ratio(ct_h.metrics.ee_max_error_mm, e)
            add(heavy, "ct / smc end-effector max error >= 5", ratio, 5.0, ratio >= 5.0)
    for payload in payloads:
        plain, dead, smc = (get(payload, n) for n in ("smc-plain", "smc-deadzone", "smc"))
        if plain is not None and dead is not None:
            ratio = _ratio(sum(plain.metrics.tv_rate), sum(dead.metrics.tv_rate))
            add(payload, "TV rate smc-plain / smc-deadzone >= 5", ratio, 5.0, ratio >= 5.0)
        if smc is not None and dead is not None:
            ratio = _ratio(sum(smc.metrics.tv_rate), sum(dead.metrics.tv_rate))
            add(payload, "TV rate smc / smc-deadzone <= 1", ratio, 1.0, ratio <= 1.0)
        if smc is not None and plain is not None:
            ratio = _ratio(smc.metrics.ee_max_error_mm, plain.metrics.ee_max_error_mm)
            add(payload, "end-effector error smc / smc-plain <= 2", ratio, 2.0, ratio <= 2.0)
    return checks


def _chattering_checks(
    traj: str, payload: float, smc: Any, plain: Any, report: Any
) -> list[ComparisonCheck]:
    """The recommended law's chattering and rest targets at one payload (module docstring)."""
    if smc is None:
        return []
    checks = []
    if plain is not None:
        ratio = tv_ratio(smc.metrics.tv_rate, plain.metrics.tv_rate)
        text = f"TV rate smc / smc-plain <= {TV_RATIO_MAX:g} on every axis"
        checks.append(
            ComparisonCheck(traj, payload, text, ratio, TV_RATIO_MAX, ratio <= TV_RATIO_MAX)
        )
    changes = max(smc.metrics.sign_changes_per_s)
    text = f"smc sign changes per s <= {SIGN_CHANGES_MAX:g} on every axis"
    ok = changes <= SIGN_CHANGES_MAX
    checks.append(ComparisonCheck(traj, payload, text, changes, SIGN_CHANGES_MAX, ok))
    names = getattr(report, "axis_names", ())
    loaded = getattr(report, "rest_loaded", ())
    for name, has_load, error in zip(names, loaded, smc.final_error, strict=False):
        if has_load:
            measured = 1e3 * error
            text = f"smc {name} error at the end (mm, mrad) <= {REST_ERROR_MAX_MM:g}"
            ok = measured <= REST_ERROR_MAX_MM
            checks.append(ComparisonCheck(traj, payload, text, measured, REST_ERROR_MAX_MM, ok))
    return checks


def monte_carlo_checks(
    trajectory: str,
    payload_kg: float,
    smc: Sequence[Any],
    plain: Sequence[Any] | None,
) -> tuple[ComparisonCheck, ...]:
    """The chattering targets over Monte-Carlo draws: the worst draw of each.

    ``smc`` and ``plain`` are the RunMetrics of the same robots, in draw order (``plain`` None
    when ``smc-plain`` was not run); ``payload_kg`` labels the checks (the range's top).
    """
    prefix = f"Monte Carlo ({len(smc)} robots), worst draw:"
    checks = []
    if plain is not None:
        ratio = max(tv_ratio(a.tv_rate, b.tv_rate) for a, b in zip(smc, plain, strict=True))
        text = f"{prefix} TV rate smc / smc-plain <= {TV_RATIO_MAX:g} on every axis"
        checks.append(
            ComparisonCheck(trajectory, payload_kg, text, ratio, TV_RATIO_MAX, ratio <= 0.2)
        )
    changes = max(max(m.sign_changes_per_s) for m in smc)
    text = f"{prefix} smc sign changes per s <= {SIGN_CHANGES_MAX:g} on every axis"
    ok = changes <= SIGN_CHANGES_MAX
    checks.append(ComparisonCheck(trajectory, payload_kg, text, changes, SIGN_CHANGES_MAX, ok))
    error = max(m.ee_max_error_mm for m in smc)
    text = f"{prefix} smc end-effector max error (mm) <= {EE_ERROR_MAX_MM:g}"
    ok = error <= EE_ERROR_MAX_MM
    checks.append(ComparisonCheck(trajectory, payload_kg, text, error, EE_ERROR_MAX_MM, ok))
    return tuple(checks)


def tv_ratio(tv: Sequence[float], reference: Sequence[float]) -> float:
    """The largest per-axis TV-rate ratio; an axis where both are 0 does not chatter (0)."""
    ratios = [
        0.0 if a == 0 and b == 0 else _ratio(a, b) for a, b in zip(tv, reference, strict=True)
    ]
    return max(ratios)


def _ratio(numerator: float, denominator: float) -> float:
    """numerator / denominator; +inf for x / 0 with x > 0, and 1 for 0 / 0 (equal)."""
    if denominator > 0.0:
        return numerator / denominator
    return math.inf if numerator > 0.0 else 1.0
