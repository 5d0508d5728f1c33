"""workflows: virtual identification experiments on the built-in robot, and the demo.

The reciprocating protocol on one axis, the others held: :func:`protocol_for_axis`,
:func:`run_protocol_experiment`, :func:`run_protocol_batch`. The torque-mode axis example of
the term in s: :class:`TorqueAxis`, :func:`torque_axis_example`. The dead zone's trade-off:
:func:`sweep` (M1d or D against chattering and error) replays gains the designer would not
choose (read by ``load_gains(path, replay=True)``), with :func:`replay_warnings`.
"""

from smcid._common.lazy import lazy_namespace

_EXPORTS = {
    "AxisExperiment": "_experiments",
    "run_axis_experiment": "_experiments",
    "write_experiment": "_experiments",
    "true_model": "_experiments",
    "protocol_for_axis": "_reciprocating",
    "run_protocol_experiment": "_reciprocating",
    "run_protocol_batch": "_reciprocating",
    "TorqueAxis": "_torque_axis",
    "torque_axis_example": "_torque_axis",
    "DemoResult": "_demo",
    "run_demo": "_demo",
    "sweep": "_sweep",
    "SweepResult": "_sweep",
    "replay_warnings": "_sweep",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
