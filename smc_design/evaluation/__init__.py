"""evaluation: closed-loop validation runs and their metrics.

:func:`validate` simulates the designed law against PD and computed torque over payloads,
moves and a Monte Carlo, returning a :class:`ValidationReport` (validation.json); the metrics
of one run are :func:`run_metrics` (:class:`RunMetrics`). On a described plant
:func:`validate_plant` runs each axis with worst-case and random-walk disturbances and checks
the existence condition over a state grid (:func:`existence_grid`). Method:
``docs/method.md`` §10.
"""

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "validate": "validation",
    "ValidationReport": "validation",
    "ValidationRun": "validation",
    "MonteCarloSummary": "validation",
    "comparison_checks": "checks",
    "ComparisonCheck": "checks",
    "RunMetrics": "metrics",
    "run_metrics": "metrics",
    "total_variation_rate": "metrics",
    "sign_changes_per_s": "metrics",
    "hf_energy_ratio": "metrics",
    "reaching_time": "metrics",
    "validate_plant": "axis_validation",
    "PlantValidationReport": "axis_validation",
    "PlantRun": "axis_validation",
    "existence_grid": "existence_grid",
    "GridCheck": "existence_grid",
    "plant_moves": "plant_scenarios",
    "WorstCaseDisturbance": "plant_scenarios",
    "random_walk_disturbance": "plant_scenarios",
    "joint_metrics": "metrics",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
