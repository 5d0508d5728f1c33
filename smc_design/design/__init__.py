"""design: sliding-mode switching gains from the existence condition (Eq. 15).

The disturbance envelope over one or several moves (:func:`disturbance_envelope`,
:class:`AxisEnvelope`, :func:`with_friction_reversal`), the per-term bounds and terms of
Eq. 15 (:func:`term_bounds`, :func:`existence_terms`), the synthesis (:func:`design_gains`,
:func:`design_axis_gains`, :class:`DesignOptions`) with the boundary layer and load estimate
(:func:`design_layer`) and the term in s, the result (:class:`GainDesign`, :class:`AxisGains`,
:class:`BoundaryLayer`, :class:`LoadEstimate`, :class:`BandRates`; gains.json through
:func:`load_gains`), the check of a move against the recorded rates (:func:`rate_exceedances`,
:func:`trajectory_exceedances`),
the built-in robot's path (:func:`design_for_scara`), and the path of a plant described by its
limits (:func:`design_for_plant`, plant.json; :func:`scara_plant_description` describes the
built-in robot so). Method: ``docs/method.md`` §8-§9.
"""

from smcid._common.lazy import lazy_namespace

_EXPORTS = {
    "AxisEnvelope": "_envelope",
    "DisturbanceEnvelope": "_envelope",
    "disturbance_envelope": "_envelope",
    "with_friction_reversal": "_envelope",
    "TermBounds": "_existence",
    "term_bounds": "_existence",
    "ExistenceTerms": "_existence",
    "existence_terms": "_existence",
    "Branches": "_gains",
    "ContinuousDeadZone": "_gains",
    "InequalityRow": "_gains",
    "AxisGains": "_gains",
    "GainDesign": "_gains",
    "BoundaryLayer": "_gains",
    "LoadEstimate": "_gains",
    "BandRates": "_gains",
    "design_layer": "_layer",
    "RateExceedance": "_rates",
    "rate_exceedances": "_rates",
    "trajectory_exceedances": "_rates",
    "load_gains": "_gains_json",
    "save_gains": "_gains_json",
    "gains_from_dict": "_gains_json",
    "DesignOptions": "_options",
    "RelayCoupling": "_zones",
    "design_axis_gains": "_synthesis",
    "design_gains": "_synthesis",
    "ScaraDesign": "_scara_design",
    "design_for_scara": "_scara_design",
    "PAPER_SLOPES": "_scara_design",
    "PlantDesign": "_plant_design",
    "design_for_plant": "_plant_design",
    "plant_envelope": "_plant_design",
    "scara_plant_description": "_scara_design",
    "estimate_disturbance": "_disturbance_log",
    "disturbance_plant": "_disturbance_log",
    "DisturbanceEstimate": "_disturbance_log",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
