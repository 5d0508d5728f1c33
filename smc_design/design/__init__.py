"""design: sliding-mode switching gains from the existence condition (Eq. 15).

The disturbance envelope over one or several moves (:func:`disturbance_envelope`,
:class:`AxisEnvelope`, :func:`with_friction_reversal`), the per-term bounds and terms of
Eq. 15 (:func:`term_bounds`, :func:`existence_terms`), the synthesis (:func:`design_gains`,
:func:`design_axis_gains`, :class:`DesignOptions`) with the boundary layer and load estimate
(:func:`design_layer`) and the term in s, the result (:class:`GainDesign`, :class:`AxisGains`,
:class:`BoundaryLayer`, :class:`LoadEstimate`, :class:`BandRates`; gains.json through
:func:`load_gains`), the check of a move against the recorded rates (:func:`rate_exceedances`),
the built-in robot's path (:func:`design_for_scara`), and the path of a plant described by its
limits (:func:`design_for_plant`, plant.json; :func:`scara_plant_description` describes the
built-in robot so). Method: ``docs/method.md`` §8-§9.
"""

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "AxisEnvelope": "envelope",
    "DisturbanceEnvelope": "envelope",
    "disturbance_envelope": "envelope",
    "with_friction_reversal": "envelope",
    "TermBounds": "existence",
    "term_bounds": "existence",
    "ExistenceTerms": "existence",
    "existence_terms": "existence",
    "Branches": "gains",
    "ContinuousDeadZone": "gains",
    "InequalityRow": "gains",
    "AxisGains": "gains",
    "GainDesign": "gains",
    "BoundaryLayer": "gains",
    "LoadEstimate": "gains",
    "BandRates": "gains",
    "design_layer": "layer",
    "RateExceedance": "rates",
    "rate_exceedances": "rates",
    "load_gains": "gains_json",
    "gains_from_dict": "gains_json",
    "DesignOptions": "options",
    "RelayCoupling": "zones",
    "design_axis_gains": "synthesis",
    "design_gains": "synthesis",
    "ScaraDesign": "scara_design",
    "design_for_scara": "scara_design",
    "PAPER_SLOPES": "scara_design",
    "PlantDesign": "plant_design",
    "design_for_plant": "plant_design",
    "plant_envelope": "plant_design",
    "scara_plant_description": "plant_design",
    "estimate_disturbance": "disturbance_log",
    "disturbance_plant": "disturbance_log",
    "DisturbanceEstimate": "disturbance_log",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
