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

from smcid_common.lazy import lazy_namespace

_EXPORTS = {
    "ScaraParams": "params",
    "load_scara_params": "params",
    "table1_to_si": "params",
    "ScaraModel": "scara",
    "AxisTruth": "scara",
    "Pose": "kinematics",
    "forward_kinematics": "kinematics",
    "inverse_kinematics": "kinematics",
    "jacobian": "kinematics",
    "Trajectory": "trajectory",
    "load_trajectory": "trajectory",
    "paper_trajectory": "trajectory",
    "quintic_joint": "trajectory",
    "cartesian_line": "trajectory",
    "hold_axes": "trajectory",
    "PlantAxis": "description",
    "PlantDescription": "description",
    "load_plant": "description",
    "plant_from_dict": "description",
    "Controller": "simulate",
    "SimulationOptions": "simulate",
    "SimulationResult": "simulate",
    "BatchSimulationResult": "simulate",
    "simulate": "simulate",
    "simulate_batch": "simulate",
    "encoder_quantization": "simulate",
    "AxisTravel": "ranges",
    "TravelReport": "ranges",
    "travel_report": "ranges",
    "AxisPlant": "axis",
    "PositionLoop": "axis",
    "AxisRun": "axis",
    "simulate_axis": "axis",
    "simulate_axis_batch": "axis",
    "simulate_axes": "axes_loop",
    "AxesRun": "axes_loop",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
