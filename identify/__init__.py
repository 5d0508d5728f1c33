"""identify: robot-axis logs -> ``J q'' + B q' + Fc sign(q') + offset = k u`` with error bars.

Logs: :func:`read_log` reads and validates a log into :class:`AxisLog` per axis
(:class:`AxisColumns` says which columns, :class:`OutputScale` their unit). Identification:
:func:`identify_axis` / :func:`identify_logs` choose signal compression or IDIM least squares
and return :class:`AxisModel` / :class:`IdentifiedModel` (model.json; :func:`load_model`,
:func:`save_model`), whose
parameters are a :class:`ParameterEstimate` (a friction curve, in general form, is a
:class:`FrictionCurve`, drawn against a log by :func:`plot_friction`; the friction family is
chosen from the data, and the checks' materiality is a :class:`Tolerance`); the estimators
themselves are :func:`identify_tsp`, :func:`identify_idim`, for a closed-loop log
:func:`identify_idim_iv` (instrumental variables, the loop's :class:`Controller` from
:func:`parse_controller`; :func:`loop_evidence` says open or closed) and, for a
reciprocating-protocol log, :func:`identify_closed_loop`;
:func:`rest_check` says whether an axis stuck through a log. Evidence:
:func:`empirical_response` (the measured frequency response), :func:`plot_bode` /
:func:`bode_plots`, :func:`quality_failures`; :func:`compare_axis` / :func:`compare_logs` (a
model against a fresh log, :func:`plot_compare`; :func:`compare_models` ranks several on one
footing, :func:`log_prefilter`; compare.json through :func:`save_compare` and
:func:`load_compare`, its residual test a :class:`CompareResult`). IDIM's data-driven
cut-off is :func:`choose_cutoff`, its refits :func:`check_sensitivity`; :func:`merge_models`
joins per-axis models, :func:`pool_models` pools repeated runs of one axis (random effects).
``.mat`` and Parquet logs read like CSV. Each model gives ``transfer_function()`` (a
``control.TransferFunction``). Names load on use.
"""

from smcid._common.lazy import lazy_namespace

__all__, __getattr__, __dir__ = lazy_namespace(
    __name__,
    {
        "AxisColumns": "_logs",
        "AxisLog": "_logs",
        "OutputScale": "_logs",
        "read_log": "_logs",
        "axis_columns": "_logs",
        "assumed_units": "_logs",
        "DEFAULT_INPUT_UNIT": "_logs",
        "per_axis": "_axis_options",
        "output_scales": "_axis_options",
        "find_sidecar": "_sidecar",
        "excitation_for_log": "_sidecar",
        "ParameterEstimate": "_parameters",
        "FrictionCurve": "_friction",
        "plot_friction": "_friction_plot",
        "Tolerance": "_tolerance",
        "AxisModel": "_model",
        "IdentifiedModel": "_model",
        "load_model": "_model",
        "AxisCompare": "_compare_json",
        "CompareResult": "_compare_json",
        "compare_from_dict": "_compare_json",
        "load_compare": "_compare_json",
        "save_compare": "_compare_json",
        "save_model": "_model",
        "identify_axis": "_estimate",
        "identify_logs": "_estimate",
        "identify_tsp": "_tsp",
        "identify_idim": "_idim",
        "identify_idim_iv": "_idim_iv",
        "Controller": "_controller",
        "parse_controller": "_controller",
        "loop_evidence": "_loop",
        "identify_closed_loop": "_closed_loop",
        "rest_check": "_rest",
        "choose_cutoff": "_bandwidth",
        "check_sensitivity": "_sensitivity",
        "compare_axis": "_compare",
        "compare_logs": "_compare",
        "compare_models": "_compare",
        "log_prefilter": "_compare",
        "plot_compare": "_compare",
        "merge_models": "_merge",
        "pool_models": "_pool",
        "fit_percent": "_quality",
        "quality_failures": "_quality",
        "quality_verdict": "_quality",
        "pooled_verdict": "_quality",
        "EmpiricalResponse": "_bode",
        "empirical_response": "_bode",
        "plot_bode": "_bode",
        "bode_plots": "_bode",
    },
)
