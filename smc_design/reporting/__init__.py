"""reporting: validation figures and files, and the gain-design report (HTML + Markdown).

``plots`` draws each figure from computed results (:func:`validation_figures`, one at a
time through :func:`validation_figure_makers`), ``style`` is their shared look (report
width, one colour per controller); :func:`write_validation_dir` writes validation.json and
its figures; :func:`write_report` the report, from ``findings`` (the sign-off checks and the
sentences the results need), ``identification`` (per-axis evidence: :class:`AxisEvidence`,
:class:`TruthValue`, the ``smcid compare`` residual test, :func:`smcid.identify.load_compare`) and
``design_tables`` (gains, inequalities, the sign convention), rendered by ``document``. A
design on a described plant: :func:`write_plant_report` (with the histogram of a measured F,
:func:`plot_disturbance_histogram`), :func:`write_plant_validation_dir`; a sweep:
:func:`write_sweep_dir` (:func:`plot_sweep_tradeoff`).
"""

from smcid._common.lazy import lazy_namespace

_EXPORTS = {
    "PlotHandle": "_plots",
    "plot_tracking_errors": "_plots",
    "plot_end_effector_error": "_plots",
    "plot_control_input": "_plots",
    "plot_phase_plane": "_plots",
    "plot_envelope_series": "_plots",
    "validation_figures": "_plots",
    "validation_figure_makers": "_plots",
    "write_validation_dir": "_outputs",
    "ReportFiles": "_report",
    "write_report": "_report",
    "write_design_report": "_report",
    "AxisEvidence": "_identification",
    "TruthValue": "_identification",
    "sign_off_checks": "_findings",
    "write_plant_validation_dir": "_outputs",
    "write_plant_report": "_plant_report",
    "plot_disturbance_histogram": "_plant_plots",
    "plot_sweep_tradeoff": "_plant_plots",
    "plant_validation_figures": "_plant_plots",
    "write_sweep_dir": "_sweep_report",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
