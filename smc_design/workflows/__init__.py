"""workflows: virtual identification experiments on the built-in robot, and the demo.

The reciprocating protocol on one axis, the others held: :func:`protocol_for_axis`,
:func:`run_protocol_experiment`, :func:`run_protocol_batch`. The torque-mode axis example of
the term in s: :class:`TorqueAxis`, :func:`torque_axis_example`. The dead zone's trade-off:
:func:`sweep` (M1d or D against chattering and error); :func:`load_for_replay` reads gains
the designer would not choose, with warnings.
"""

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "AxisExperiment": "experiments",
    "run_axis_experiment": "experiments",
    "write_experiment": "experiments",
    "true_model": "experiments",
    "protocol_for_axis": "reciprocating",
    "run_protocol_experiment": "reciprocating",
    "run_protocol_batch": "reciprocating",
    "TorqueAxis": "torque_axis",
    "torque_axis_example": "torque_axis",
    "DemoResult": "demo",
    "run_demo": "demo",
    "sweep": "sweep",
    "SweepResult": "sweep",
    "load_for_replay": "sweep",
    "replay_warnings": "sweep",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
