"""Physical parameters of the 4-axis SCARA robot: Table 1 of the paper plus documented assumptions.

The parameter file (``data/scara_params.json``) keeps Table 1 in the paper's own units; this module
converts it to SI in one place (:func:`table1_to_si`). The missing parameters (centres of mass,
link inertias, gear ratios, resistance, amplifier gain, friction, limits, joint ranges) are given
in SI in the file's ``assumed`` block, each with a one-line reason.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from smcid._common.errors import DataError
from smcid._common.jsonio import (
    NONNEGATIVE,
    POSITIVE,
    Bound,
    Fields,
    finite_float,
    read_document,
    read_json,
)
from smcid.smc_design.plant._ranges import check_ranges

#: The built-in robot's parameter file: ``data/scara_params.json`` in the repository, installed as
#: package data of ``smcid.data``.
DEFAULT_PARAMS_PATH = Path(str(resources.files("smcid.data") / "scara_params.json"))
SCHEMA = "smcid.scara_params/1"
AXIS_NAMES = ("axis1", "axis2", "axis3", "axis4")
#: The position unit of every axis: revolute joints in rad, the quill (axis 3) in m.
POSITION_UNITS = ("rad", "rad", "m", "rad")

KGF_N = 9.80665  # 1 kgf in N (standard gravity, by definition of the kilogram-force)
RPM_RAD_S = 2.0 * math.pi / 60.0  # 1 rpm in rad/s

# Table 1 key -> SI factor (value_SI = value * factor) and the SI unit it ends in.
TABLE1_SI = {
    "link_mass_kg": (1.0, "kg"),
    "link_length_m": (1.0, "m"),
    "link_viscosity_gf_cm_per_rpm": (1e-3 * KGF_N * 1e-2 / RPM_RAD_S, "N m s/rad"),
    "motor_inertia_g_cm_s2": (1e-3 * KGF_N * 1e-2, "kg m^2"),
    "motor_damping_kgf_cm_per_krpm": (KGF_N * 1e-2 / (1e3 * RPM_RAD_S), "N m s/rad"),
    "emf_constant_v_per_krpm": (1.0 / (1e3 * RPM_RAD_S), "V s/rad"),
    "torque_constant_kgf_cm_per_a": (KGF_N * 1e-2, "N m/A"),
}

#: Entry -> its shape: 0 a number, n a list of n, (4, 2) one [low, high] pair per axis.
ASSUMED_SHAPES: dict[str, Any] = {
    "com_distance_m": 2,
    "link_inertia_kgm2": 4,
    "gear_ratio": 4,
    "armature_resistance_ohm": 4,
    "amplifier_gain_v_per_v": 4,
    "voltage_limit_v": 4,
    "coulomb_friction": 4,
    "coulomb_smoothing_velocity": 4,
    "gravity_m_s2": 0,
    "z_top_m": 0,
    "joint_range": (4, 2),
}


@dataclass(frozen=True, eq=False)
class ScaraParams:
    """SI parameters of the SCARA robot; per-axis arrays have shape (4,) in axis order 1..4.

    Attributes
    ----------
    link_mass_kg : masses m1..m4, kg.
    link_length_m : lengths l1..l4, m (l3 is the quill stroke; l4 the tool disc radius).
    com_distance_m : (lc1, lc2), distance from joint i to the centre of mass of link i, m.
    link_inertia_kgm2 : I1..I4 about each link's centre of mass (vertical axis), kg m².
    link_viscosity : viscous friction at the motor shaft, N m s/rad (reflected by n²).
    motor_inertia_kgm2 : rotor inertia J_m, kg m².
    motor_damping : rotor viscous damping B_m, N m s/rad.
    emf_constant : back-EMF constant K_e, V s/rad.
    torque_constant : torque constant K_t, N m/A.
    armature_resistance_ohm : R, ohm.
    amplifier_gain : voltage amplifier gain K_a, V/V (motor volts per command volt).
    gear_ratio : n, motor rad per joint rad (axis 3: motor rad per metre of quill travel).
    coulomb_friction : Coulomb friction level at the joint, N m (axis 3: N).
    coulomb_smoothing_velocity : v_eps of Fc tanh(v / v_eps), rad/s (axis 3: m/s).
    voltage_limit_v : command saturation ``|u|`` <= limit, V.
    gravity_m_s2 : g, m/s².
    z_top_m : tool height at d3 = 0; z = z_top - d3, m.
    joint_range : (4, 2) position limits [low, high] per joint, rad (axis 3: m).
    """

    link_mass_kg: np.ndarray
    link_length_m: np.ndarray
    com_distance_m: np.ndarray
    link_inertia_kgm2: np.ndarray
    link_viscosity: np.ndarray
    motor_inertia_kgm2: np.ndarray
    motor_damping: np.ndarray
    emf_constant: np.ndarray
    torque_constant: np.ndarray
    armature_resistance_ohm: np.ndarray
    amplifier_gain: np.ndarray
    gear_ratio: np.ndarray
    coulomb_friction: np.ndarray
    coulomb_smoothing_velocity: np.ndarray
    voltage_limit_v: np.ndarray
    gravity_m_s2: float
    z_top_m: float
    joint_range: np.ndarray

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, np.ndarray):
                frozen = np.array(value, dtype=float)
                frozen.setflags(write=False)
                object.__setattr__(self, field.name, frozen)
                if not np.all(np.isfinite(frozen)):
                    raise DataError(f"ScaraParams.{field.name}={frozen.tolist()} must be finite")
            else:
                object.__setattr__(self, field.name, float(value))

    def replace(self, **changes: Any) -> ScaraParams:
        """Return a copy with some fields changed (arrays are copied, never shared for writing)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """All SI values as plain floats/lists (JSON-safe), keyed by field name."""
        out: dict[str, Any] = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            out[field.name] = value.tolist() if isinstance(value, np.ndarray) else float(value)
        return out


def table1_to_si(table1: Fields | dict[str, Any]) -> dict[str, np.ndarray]:
    """Convert Table 1 from the paper's units to SI.

    Parameters
    ----------
    table1 : Fields or dict
        The ``table1`` block of the parameter file: keys of :data:`TABLE1_SI`, 4 values each,
        in the units the key names (kg, m, gf·cm/rpm, g·cm·s², kgf·cm/krpm, V/krpm, kgf·cm/A).

    Returns
    -------
    dict
        Same keys, values as float arrays (4,) in SI (kg, m, N·m·s/rad, kg·m², N·m·s/rad,
        V·s/rad, N·m/A).

    Raises
    ------
    DataError
        A key is missing or a value list is not 4 finite positive numbers.
    """
    block = table1 if isinstance(table1, Fields) else Fields(table1, "table1")
    block.missing(*TABLE1_SI)
    return {
        key: _vector(block, key, 4, POSITIVE) * factor for key, (factor, _unit) in TABLE1_SI.items()
    }


def load_scara_params(path: str | Path | None = None) -> ScaraParams:
    """Read a SCARA parameter file and return SI parameters.

    Parameters
    ----------
    path : str or Path, optional
        JSON file with ``schema``, ``table1`` (paper units) and ``assumed`` (SI, each as
        ``{"value": ..., "reason": ...}``). Default: ``data/scara_params.json`` of this project.

    Returns
    -------
    ScaraParams

    Raises
    ------
    DataError
        The file is not valid JSON, has the wrong schema, or a key is missing or malformed
        (the message names the file and the key).
    """
    path = DEFAULT_PARAMS_PATH if path is None else Path(path)
    doc = read_document(read_json(path), schema=SCHEMA, source=str(path))
    doc.missing("table1", "assumed")
    t1 = table1_to_si(doc.obj("table1"))
    assumed = _assumed_values(doc.obj("assumed"))
    return ScaraParams(
        link_mass_kg=t1["link_mass_kg"],
        link_length_m=t1["link_length_m"],
        com_distance_m=assumed["com_distance_m"],
        link_inertia_kgm2=assumed["link_inertia_kgm2"],
        link_viscosity=t1["link_viscosity_gf_cm_per_rpm"],
        motor_inertia_kgm2=t1["motor_inertia_g_cm_s2"],
        motor_damping=t1["motor_damping_kgf_cm_per_krpm"],
        emf_constant=t1["emf_constant_v_per_krpm"],
        torque_constant=t1["torque_constant_kgf_cm_per_a"],
        armature_resistance_ohm=assumed["armature_resistance_ohm"],
        amplifier_gain=assumed["amplifier_gain_v_per_v"],
        gear_ratio=assumed["gear_ratio"],
        coulomb_friction=assumed["coulomb_friction"],
        coulomb_smoothing_velocity=assumed["coulomb_smoothing_velocity"],
        voltage_limit_v=assumed["voltage_limit_v"],
        gravity_m_s2=assumed["gravity_m_s2"],
        z_top_m=assumed["z_top_m"],
        joint_range=assumed["joint_range"],
    )


def _assumed_values(assumed: Fields) -> dict[str, Any]:
    """The ``assumed`` block: every entry has a value of its size, > 0 (inertias >= 0), a reason."""
    assumed.missing(*ASSUMED_SHAPES)
    out: dict[str, Any] = {}
    for key, size in ASSUMED_SHAPES.items():
        entry = assumed.obj(key)
        reason = entry.data.get("reason")
        if not isinstance(reason, str) or not reason.strip():
            raise entry.fail("reason", reason, "a one-line reason for the value")
        if key == "joint_range":
            entry.missing("value")
            out[key] = check_ranges(entry.data["value"], size[0], name=f"{entry.where}: value")
            continue
        bound = NONNEGATIVE if key == "link_inertia_kgm2" else POSITIVE
        out[key] = (
            entry.number("value", bound) if size == 0 else _vector(entry, "value", size, bound)
        )
    return out


def _vector(block: Fields, key: str, size: int, bound: Bound) -> np.ndarray:
    """``block[key]`` as ``size`` finite numbers within ``bound``, a float array."""
    block.missing(key)
    value = block.data[key]
    numbers = [finite_float(v) for v in value] if isinstance(value, list) else []
    if len(numbers) != size or None in numbers:
        raise block.fail(key, value, f"a list of {size} finite numbers")
    if not all(bound.test(v) for v in numbers):
        raise block.fail(key, value, bound.rule)
    return np.array(numbers, dtype=float)
