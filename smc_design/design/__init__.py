"""design: sliding-mode switching gains from the existence condition (Eq. 15).

The disturbance envelope (:func:`disturbance_envelope`, :class:`AxisEnvelope`), the per-term
bounds and terms of Eq. 15 (:func:`term_bounds`, :func:`existence_terms`), the synthesis
(:func:`design_gains`, :func:`design_axis_gains`, :class:`DesignOptions`), the result
(:class:`GainDesign`, :class:`AxisGains`; gains.json through :func:`load_gains`) and the
built-in robot's path (:func:`design_for_scara`). Method: ``docs/method.md`` §8-§9.
"""

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "AxisEnvelope": "envelope",
    "DisturbanceEnvelope": "envelope",
    "disturbance_envelope": "envelope",
    "TermBounds": "existence",
    "term_bounds": "existence",
    "ExistenceTerms": "existence",
    "existence_terms": "existence",
    "Branches": "gains",
    "ContinuousDeadZone": "gains",
    "InequalityRow": "gains",
    "AxisGains": "gains",
    "GainDesign": "gains",
    "load_gains": "gains_json",
    "gains_from_dict": "gains_json",
    "DesignOptions": "synthesis",
    "RelayCoupling": "synthesis",
    "design_axis_gains": "synthesis",
    "design_gains": "synthesis",
    "ScaraDesign": "scara_design",
    "design_for_scara": "scara_design",
    "PAPER_SLOPES": "scara_design",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
