"""identify: robot-axis logs -> ``J q'' + B q' + Fc sign(q') + offset = k u`` with error bars.

Logs: :func:`read_log` reads and validates a log into :class:`AxisLog` per axis
(:class:`AxisColumns` says which columns, :class:`OutputScale` their unit). Identification:
:func:`identify_axis` / :func:`identify_logs` choose signal compression or IDIM least squares
and return :class:`AxisModel` / :class:`IdentifiedModel` (model.json; :func:`load_model`),
whose parameters are a :class:`ParameterEstimate`; the estimators themselves are
:func:`identify_tsp`, :func:`identify_idim` and, for a reciprocating-protocol log,
:func:`identify_closed_loop`; :func:`rest_check` says whether an axis stuck through a log.
Evidence: :func:`empirical_response` (the measured frequency response), :func:`plot_bode` /
:func:`bode_plots`, :func:`quality_failures`; :func:`compare_axis` / :func:`compare_logs` (a
model against a fresh log, :func:`plot_compare`). IDIM's data-driven cut-off is
:func:`choose_cutoff`, its refits :func:`check_sensitivity`; :func:`merge_models` joins
per-axis models. ``.mat`` and Parquet logs read like CSV.
Each model gives ``transfer_function()`` (a ``control.TransferFunction``). Names load on use.
"""

from smcid_common.lazy import lazy_namespace

__all__, __getattr__, __dir__ = lazy_namespace(
    __name__,
    {
        "AxisColumns": "logs",
        "AxisLog": "logs",
        "OutputScale": "logs",
        "read_log": "logs",
        "ParameterEstimate": "parameters",
        "AxisModel": "model",
        "IdentifiedModel": "model",
        "load_model": "model",
        "identify_axis": "estimate",
        "identify_logs": "estimate",
        "identify_tsp": "tsp",
        "identify_idim": "idim",
        "identify_closed_loop": "closed_loop",
        "rest_check": "rest",
        "choose_cutoff": "bandwidth",
        "check_sensitivity": "sensitivity",
        "compare_axis": "compare",
        "compare_logs": "compare",
        "plot_compare": "compare",
        "merge_models": "merge",
        "fit_percent": "quality",
        "quality_failures": "quality",
        "EmpiricalResponse": "bode",
        "empirical_response": "bode",
        "plot_bode": "bode",
        "bode_plots": "bode",
    },
)
