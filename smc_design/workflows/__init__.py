"""workflows: virtual identification experiments on the built-in robot, the demo, and the
torque-mode axis example of the term in s."""

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "AxisExperiment": "experiments",
    "run_axis_experiment": "experiments",
    "write_experiment": "experiments",
    "true_model": "experiments",
    "TorqueAxis": "torque_axis",
    "torque_axis_example": "torque_axis",
    "DemoResult": "demo",
    "run_demo": "demo",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
