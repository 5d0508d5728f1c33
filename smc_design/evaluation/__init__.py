"""evaluation: closed-loop validation runs and their metrics.

:func:`validate` simulates the designed law against PD and computed torque over payloads
(:func:`validation_payloads` for a design's payload range),
moves and a Monte Carlo, returning a :class:`ValidationReport` (validation.json); the metrics
of one run are :func:`run_metrics` (:class:`RunMetrics`). On a described plant
:func:`validate_plant` runs each axis with worst-case and random-walk disturbances and checks
the existence condition over a state grid (:func:`existence_grid`). Method:
``docs/method.md`` §10.
"""

from smcid._common.lazy import lazy_namespace

_EXPORTS = {
    "validate": "_validation",
    "DEFAULT_PAYLOADS_KG": "_validation",
    "validation_payloads": "_validation",
    "ValidationReport": "_validation",
    "ValidationRun": "_validation",
    "MonteCarloSummary": "_validation",
    "comparison_checks": "_checks",
    "ComparisonCheck": "_checks",
    "RunMetrics": "_metrics",
    "run_metrics": "_metrics",
    "total_variation_rate": "_metrics",
    "sign_changes_per_s": "_metrics",
    "hf_energy_ratio": "_metrics",
    "reaching_time": "_metrics",
    "validate_plant": "_axis_validation",
    "PlantValidationReport": "_axis_validation",
    "PlantRun": "_axis_validation",
    "existence_grid": "_existence_grid",
    "GridCheck": "_existence_grid",
    "plant_moves": "_plant_scenarios",
    "WorstCaseDisturbance": "_plant_scenarios",
    "random_walk_disturbance": "_plant_scenarios",
    "joint_metrics": "_metrics",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
