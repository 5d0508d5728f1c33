"""When ``identify`` takes the output-error refinement of an inverse-model estimate.

IDIM's sensitivity check (docs/identification.md, "The sensitivity check") fails with the cause
``zero_velocity`` when the estimates depend on the rows near zero velocity: the friction curve
is not what the axis does at low speed, and the force-error fit weighs that error where the
position integrates it. Exactly then, on a position log, the IDIM estimate is refined by output
error (:mod:`smcid.identify._output_error`, docs/identification.md, "Output-error
refinement"), whose simulation carries the stops exactly. The refinement is *taken* only when
its block cross-validation predicts the held-out windows of the log significantly better than
the IDIM estimate and its own checks pass (no bound reached, no material move on half-length
windows); the model then carries its values with their cluster-robust standard errors, records
``estimator: output-error`` and keeps the IDIM check under ``diagnostics.sensitivity``
(``start_failed``) as the start's. Either way ``diagnostics.output_error`` holds both
candidates' scores. Elsewhere (a sound IDIM estimate, a velocity log, a Stribeck curve, an
axis that failed the rest check: friction, not inertia and damping, shapes its motion and the
remedy is another excitation) the model is returned as it is: the refinement costs many
simulations of the log.
"""

from __future__ import annotations

import dataclasses

from smcid._common.errors import DataError

from ._logs import AxisLog
from ._model import AxisModel
from ._tolerance import Tolerance

#: The friction families the refinement fits (:data:`smcid.identify._output_error.PARAMETERS`).
FAMILIES = ("none", "coulomb", "asymmetric")


def refine_doubtful(
    log: AxisLog, model: AxisModel, *, tolerance: Tolerance | None = None
) -> AxisModel:
    """``model``, refined by output error on ``log`` where its IDIM estimate is doubtful at
    low speed and the refinement predicts better (see the module).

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
        ``model`` itself, or with ``diagnostics.output_error`` and, when taken, the refined
        parameters.
    """
    sensitivity = (model.diagnostics or {}).get("sensitivity") or {}
    if (
        model.method != "idim"
        or log.output_kind != "position"
        or not sensitivity.get("failed")
        or "zero_velocity" not in (sensitivity.get("causes") or ())
        or model.friction_family not in FAMILIES
        or ((model.diagnostics or {}).get("rest_check") or {}).get("failed")
    ):
        return model
    from ._output_error import refine_output_error  # scipy: loaded only when it runs

    try:
        fit = refine_output_error(log, model, tolerance=tolerance)
    except DataError as exc:
        record = {"taken": False, "reason": f"not tried: {exc}"}
        diagnostics = {**model.diagnostics, "output_error": record}
        return dataclasses.replace(model, diagnostics=diagnostics)
    refined = fit.apply(model)
    if not fit.taken:
        note = f"output-error refinement {fit.reason}"
        return dataclasses.replace(refined, warnings=(*refined.warnings, note))
    diagnostics = dict(refined.diagnostics)
    diagnostics["sensitivity"] = {
        **sensitivity, "failed": False, "start_failed": True, "superseded_by": "output_error"
    }  # fmt: skip
    note = (
        f"the IDIM estimate's sensitivity failure is the start's: the model carries the "
        f"output-error refinement, which {fit.reason} (diagnostics.output_error)"
    )
    return dataclasses.replace(
        refined,
        estimator="output-error",
        method_reason=f"{model.method_reason}; refined by output error",
        diagnostics=diagnostics,
        warnings=(*refined.warnings, note),
    )
