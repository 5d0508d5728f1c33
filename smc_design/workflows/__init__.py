"""workflows: virtual identification experiments on the built-in robot, and the demo."""

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "AxisExperiment": "experiments",
    "run_axis_experiment": "experiments",
    "write_experiment": "experiments",
    "true_model": "experiments",
    "DemoResult": "demo",
    "run_demo": "demo",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
