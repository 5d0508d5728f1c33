"""reporting: validation figures and files, and the gain-design report (HTML + Markdown).

``plots`` draws each figure from computed results (:func:`validation_figures`, one at a
time through :func:`validation_figure_makers`), ``style`` is their shared look (report
width, one colour per controller); :func:`write_validation_dir` writes validation.json and
its figures; :func:`write_report` the report, from ``findings`` (the sign-off checks and the
sentences the results need), ``identification`` (per-axis evidence: :class:`AxisEvidence`,
:class:`TruthValue`, the ``smcid compare`` residual test read by :func:`read_compare`) and
``design_tables`` (gains, inequalities, the sign convention), rendered by ``document``.
"""

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "PlotHandle": "plots",
    "plot_tracking_errors": "plots",
    "plot_end_effector_error": "plots",
    "plot_control_input": "plots",
    "plot_phase_plane": "plots",
    "plot_envelope_series": "plots",
    "validation_figures": "plots",
    "validation_figure_makers": "plots",
    "write_validation_dir": "outputs",
    "ReportFiles": "report",
    "write_report": "report",
    "write_design_report": "report",
    "AxisEvidence": "identification",
    "TruthValue": "identification",
    "CompareResult": "identification",
    "read_compare": "identification",
    "sign_off_checks": "findings",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
