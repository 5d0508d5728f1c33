"""The output-error refinement of an inverse-model estimate, on request
(``estimator="output-error"``, ``--estimator output-error``).

IDIM fits the force error, which weighs the friction curve's error where the axis is slow;
the position integrates that error. On a position log, the IDIM estimate is refined by output
error (:mod:`smcid.identify._output_error`, docs/identification.md, "Output-error
refinement"), whose simulation carries the stops exactly. The refinement is *taken* only when
its block cross-validation predicts the held-out windows of the log significantly better than
the IDIM estimate and its own checks pass (no bound reached, no material move on half-length
windows); the model then carries its values with their cluster-robust standard errors, records
``estimator: output-error`` and keeps the IDIM check under ``diagnostics.sensitivity``
(``start_failed``) as the start's. Either way ``diagnostics.output_error`` holds both
candidates' scores. An axis it cannot refine keeps its estimate with a warning that says why:
a compression fit, a velocity log (nothing to integrate), a Stribeck curve, an axis that
failed the rest check (friction, not inertia and damping, shapes its motion: the remedy is
another excitation). It is opt-in because it costs many simulations of the log.
"""

from __future__ import annotations

import dataclasses

from smcid._common.errors import DataError

from ._logs import AxisLog
from ._model import AxisModel
from ._tolerance import Tolerance

#: The friction families the refinement fits (:data:`smcid.identify._output_error.PARAMETERS`).
FAMILIES = ("none", "coulomb", "asymmetric")


def refine(log: AxisLog, model: AxisModel, *, tolerance: Tolerance | None = None) -> AxisModel:
    """``model``, refined by output error on ``log`` where that predicts better (see the
    module), or with a warning saying why it cannot be.

    Parameters
    ----------
    log : AxisLog
        The log the model was identified on.
    model : AxisModel
        The identified axis (any method).
    tolerance : Tolerance, optional
        The materiality of the refinement's window-length check (that of the sensitivity
        check).

    Returns
    -------
    AxisModel
        ``model`` with a warning, or with ``diagnostics.output_error`` and, when taken, the
        refined parameters.
    """
    why = _cannot_refine(log, model)
    if why is not None:
        note = f"estimator='output-error' kept the {model.method} estimate: {why}"
        return dataclasses.replace(model, warnings=(*model.warnings, note))
    from ._output_error import refine_output_error  # scipy: loaded only when it runs

    sensitivity = (model.diagnostics or {}).get("sensitivity") or {}
    try:
        fit = refine_output_error(log, model, tolerance=tolerance)
    except DataError as exc:
        record = {"taken": False, "reason": f"not tried: {exc}"}
        diagnostics = {**model.diagnostics, "output_error": record}
        note = f"estimator='output-error' kept the IDIM estimate: {exc}"
        return dataclasses.replace(model, diagnostics=diagnostics, warnings=(*model.warnings, note))
    refined = fit.apply(model)
    diagnostics = dict(refined.diagnostics)
    if "remedy" in sensitivity:  # it was tried
        sensitivity = {k: v for k, v in sensitivity.items() if k != "remedy"}
        diagnostics["sensitivity"] = sensitivity
    if not fit.taken:
        note = f"output-error refinement {fit.reason}"
        return dataclasses.replace(
            refined, diagnostics=diagnostics, warnings=(*refined.warnings, note)
        )
    start_failed = bool(sensitivity.get("failed"))
    if sensitivity:
        diagnostics["sensitivity"] = {
            **sensitivity, "failed": False, "start_failed": start_failed,
            "superseded_by": "output_error",
        }  # fmt: skip
    start = "the IDIM estimate's sensitivity failure is the start's: " if start_failed else ""
    note = (
        f"{start}the model carries the output-error refinement, which {fit.reason} "
        f"(diagnostics.output_error)"
    )
    return dataclasses.replace(
        refined,
        estimator="output-error",
        method_reason=f"{model.method_reason}; refined by output error",
        diagnostics=diagnostics,
        warnings=(*refined.warnings, note),
    )


def _cannot_refine(log: AxisLog, model: AxisModel) -> str | None:
    """Why the refinement cannot run on ``model``, or None."""
    if model.method != "idim":
        return "the output-error refinement starts from an inverse-model (IDIM) estimate"
    if log.output_kind != "position":
        return "the output-error refinement simulates the position, and this is a velocity log"
    if model.friction_family not in FAMILIES:
        return (
            f"the output-error refinement fits the friction families {', '.join(FAMILIES)}, "
            f"not {model.friction_family!r}"
        )
    if ((model.diagnostics or {}).get("rest_check") or {}).get("failed"):
        return (
            "the axis failed the rest check: friction rather than inertia and damping shapes "
            "its motion, so no refinement of J and B helps (another excitation does)"
        )
    return None
