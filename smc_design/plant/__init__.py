"""plant: the built-in SCARA robot and its simulator, and a user's plant by its limits.

Parameters (:func:`load_scara_params`, Table 1 in SI plus the documented assumptions), the
Lagrange-Euler model (:class:`ScaraModel`, Eq. 1-5 and 17; per-axis Eq. 6 values as
:class:`AxisTruth`), kinematics (:func:`forward_kinematics`, :func:`inverse_kinematics`),
trajectories (:func:`load_trajectory`, :func:`paper_trajectory`, :func:`quintic_joint`,
:func:`cartesian_line`) and the sampled-data simulator (:func:`simulate`,
:func:`simulate_batch`, the :class:`Controller` protocol), joint ranges (:class:`TravelReport`,
:func:`travel_report`), and one axis with exact stick-slip friction in a sampled position loop
(:class:`AxisPlant`, :class:`PositionLoop`, :func:`simulate_axis`, :func:`simulate_axis_batch`).
A user's machine is described by its limits per axis in plant.json (:func:`load_plant`,
:class:`PlantDescription`).
Method: ``docs/method.md`` §7.
"""

from smcid._common.lazy import lazy_namespace

_EXPORTS = {
    "ScaraParams": "_params",
    "load_scara_params": "_params",
    "AXIS_NAMES": "_params",
    "POSITION_UNITS": "_params",
    "table1_to_si": "_params",
    "ScaraModel": "_scara",
    "AxisTruth": "_scara",
    "Pose": "_kinematics",
    "forward_kinematics": "_kinematics",
    "inverse_kinematics": "_kinematics",
    "jacobian": "_kinematics",
    "Trajectory": "_trajectory",
    "load_trajectory": "_trajectory",
    "paper_trajectory": "_trajectory",
    "quintic_joint": "_trajectory",
    "cartesian_line": "_trajectory",
    "hold_axes": "_trajectory",
    "PlantAxis": "_description",
    "PlantDescription": "_description",
    "load_plant": "_description",
    "save_plant": "_description",
    "plant_from_dict": "_description",
    "plant_template": "_template",
    "parse_axes": "_template",
    "Controller": "_simulate",
    "SimulationOptions": "_simulate",
    "SimulationResult": "_simulate",
    "BatchSimulationResult": "_simulate",
    "simulate": "_simulate",
    "simulate_batch": "_simulate",
    "encoder_quantization": "_simulate",
    "AxisTravel": "_ranges",
    "TravelReport": "_ranges",
    "travel_report": "_ranges",
    "AxisPlant": "_axis",
    "PositionLoop": "_axis",
    "AxisRun": "_axis",
    "simulate_axis": "_axis",
    "simulate_axis_batch": "_axis",
    "simulate_axes": "_axes_loop",
    "AxesRun": "_axes_loop",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
