"""Rigid-body and actuator dynamics of the 4-axis SCARA robot (the paper's Eq. 1–5 and 17).

Joints q = (θ1, θ2, d3, θ4): θ in rad, d3 in m (positive downward, so gravity pulls d3 up:
G3 = −g (m3 + m4 + payload)). The tool's absolute angle is θ1 + θ2 − θ4, hence H14 = H24 = −I4.
Links 3 and 4 and the payload are point masses on the axis of joint 4, at distance l2 from joint 2;
link 4 (and only it) also spins with inertia I4.

Joint side (Eq. 1–4, appendix)::

    M(q) q'' + C(q, q') q' + G + n² ν q' + Fc tanh(q' / v_eps) = τ

Actuator (Eq. 5, DC motor behind gear n with voltage amplifier K_a, armature inductance neglected)::

    τ = n K_t i − n² (J_m q'' + B_m q'),   i = (K_a u − n K_e q') / R

so that  (M + n² J_m) q'' + ... + n² (ν + B_m + K_t K_e / R) q' = (n K_t K_a / R) u.
The appendix's H12 = ... + (m3 + m4)(l2² + 2 l1 l2 cos θ2) (and AH12 of Eq. 17) has a typo: the
Lagrangian (and the appendix's own h122 = −(m3 + m4) l1 l2 sin θ2) give l1 l2 cos θ2; Eq. 4's
"−k1 sgn(θ4')" is k4 sgn(θ4').
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smcid._common.errors import DataError
from smcid.smc_design.plant._params import AXIS_NAMES, ScaraParams

# Layout of the per-robot coefficient vector the compiled simulator reads (see dynamics_vector).
VEC_A1, VEC_A2, VEC_B, VEC_I4, VEC_M34, VEC_G = range(6)
VEC_JR, VEC_BV, VEC_K, VEC_FC, VEC_VEPS = 6, 10, 14, 18, 22
VEC_SIZE = 26


@dataclass(frozen=True)
class AxisTruth:
    """The "true" Eq. 6 values of one axis at a pose: J q'' + B q' + F = k u.

    Attributes
    ----------
    name : str
        "axis1" .. "axis4".
    J : float
        Inertia reflected to the joint, incl. motor and gear: kg·m² (axis 3: kg).
    B : float
        Viscous damping at the joint incl. motor, link viscosity and back-EMF: N·m·s/rad
        (axis 3: N·s/m).
    k : float
        Input gain n K_t K_a / R: N·m/V (axis 3: N/V).
    Fc : float
        Coulomb friction level: N·m (axis 3: N).
    """

    name: str
    J: float
    B: float
    k: float
    Fc: float

    @property
    def time_constant_s(self) -> float:
        """Mechanical time constant J / B, s."""
        return self.J / self.B

    def to_dict(self) -> dict[str, float | str]:
        """JSON-safe dict with the same keys as the attributes."""
        return {"name": self.name, "J": self.J, "B": self.B, "k": self.k, "Fc": self.Fc}


class ScaraModel:
    """Dynamics of the SCARA robot with a payload (Eq. 17).

    Parameters
    ----------
    params : ScaraParams
        SI robot parameters (see :func:`smcid.smc_design.plant._params.load_scara_params`).
    payload_kg : float, optional
        Point mass at the tool, kg (default 0).

    Notes
    -----
    Every method takes joint arrays of shape (4,) (one state) or (4, n) (time on the last axis)
    and returns the same layout: vectors (4,) / (4, n), matrices (4, 4) / (4, 4, n).
    Torques are N·m for axes 1, 2, 4 and N for axis 3; voltages in V.
    """

    def __init__(self, params: ScaraParams, *, payload_kg: float = 0.0) -> None:
        payload_kg = float(payload_kg)
        if not np.isfinite(payload_kg) or payload_kg < 0.0:
            raise DataError(f"payload_kg={payload_kg} must be a finite number >= 0")
        self.params = params
        self.payload_kg = payload_kg
        p = params
        m1, m2, m3, m4 = p.link_mass_kg
        l1, l2 = p.link_length_m[:2]
        lc1, lc2 = p.com_distance_m
        i1, i2, _, i4 = p.link_inertia_kgm2
        self._m34 = m3 + m4 + payload_kg
        self._i4 = i4
        # H11 = a1 + 2 b cos θ2, H12 = a2 + b cos θ2, H22 = a2
        self._a2 = m2 * lc2**2 + i2 + self._m34 * l2**2 + i4
        self._a1 = m1 * lc1**2 + i1 + m2 * l1**2 + self._m34 * l1**2 + self._a2
        self._b = m2 * l1 * lc2 + self._m34 * l1 * l2
        n = p.gear_ratio
        self.reflected_inertia = n**2 * p.motor_inertia_kgm2
        self.link_damping = n**2 * p.link_viscosity
        self.actuator_damping = n**2 * (
            p.motor_damping + p.torque_constant * p.emf_constant / p.armature_resistance_ohm
        )
        self.input_gain = n * p.torque_constant * p.amplifier_gain / p.armature_resistance_ohm
        for name in ("reflected_inertia", "link_damping", "actuator_damping", "input_gain"):
            getattr(self, name).setflags(write=False)

    def __repr__(self) -> str:
        return f"ScaraModel(payload_kg={self.payload_kg})"

    def with_payload(self, payload_kg: float) -> ScaraModel:
        """The same robot carrying ``payload_kg`` (kg) instead."""
        return ScaraModel(self.params, payload_kg=payload_kg)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Link-side inertia matrix M(q) (H_ij of the appendix plus Eq. 17), kg·m² / kg."""
        q = np.asarray(q, dtype=float)
        c2 = np.cos(q[1])
        m = np.zeros((4, 4, *q.shape[1:]))
        m[0, 0] = self._a1 + 2.0 * self._b * c2
        m[0, 1] = m[1, 0] = self._a2 + self._b * c2
        m[1, 1] = self._a2
        m[0, 3] = m[3, 0] = m[1, 3] = m[3, 1] = -self._i4
        m[3, 3] = self._i4
        m[2, 2] = self._m34
        return m

    def coriolis_matrix(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis/centrifugal matrix C(q, q') (Christoffel form, so Ṁ − 2C is skew), kg·m²/s."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        h = self._b * np.sin(q[1])
        c = np.zeros((4, 4, *np.broadcast_shapes(q.shape[1:], dq.shape[1:])))
        c[0, 0] = -h * dq[1]
        c[0, 1] = -h * (dq[0] + dq[1])
        c[1, 0] = h * dq[0]
        return c

    def coriolis_forces(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, q') q': the h_ijk terms of Eq. 1–2, N·m."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        h = self._b * np.sin(q[1])
        out = np.zeros(np.broadcast_shapes(q.shape, dq.shape))
        out[0] = -h * (2.0 * dq[0] * dq[1] + dq[1] ** 2)
        out[1] = h * dq[0] ** 2
        return out

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity forces G(q): only G3 = −g (m3 + m4 + payload) on the downward axis 3, N."""
        q = np.asarray(q, dtype=float)
        g = np.zeros(q.shape)
        g[2] = -self.params.gravity_m_s2 * self._m34
        return g

    def friction(self, dq: np.ndarray) -> np.ndarray:
        """Joint friction n² ν q' + Fc tanh(q' / v_eps) (viscous ν_i and Coulomb k_i), N·m / N."""
        dq = np.asarray(dq, dtype=float)
        p = self.params
        shape = (4,) + (1,) * (dq.ndim - 1)
        fc = p.coulomb_friction.reshape(shape)
        veps = p.coulomb_smoothing_velocity.reshape(shape)
        return self.link_damping.reshape(shape) * dq + fc * np.tanh(dq / veps)

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Joint torques/force τ that produce the motion (Eq. 1–4 incl. friction), N·m / N."""
        q, dq, ddq = (np.asarray(a, dtype=float) for a in (q, dq, ddq))
        return (
            np.einsum("ij...,j...->i...", self.mass_matrix(q), ddq)
            + self.coriolis_forces(q, dq)
            + self.gravity(q)
            + self.friction(dq)
        )

    def input_for(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Command voltages u (V) producing the motion through the full actuator model (Eq. 5)."""
        q, dq, ddq = (np.asarray(a, dtype=float) for a in (q, dq, ddq))
        shape = (4,) + (1,) * (q.ndim - 1)
        tau = self.inverse_dynamics(q, dq, ddq)
        motor = self.reflected_inertia.reshape(shape) * ddq
        motor = motor + self.actuator_damping.reshape(shape) * dq
        return (tau + motor) / self.input_gain.reshape(shape)

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Joint accelerations q'' (rad/s², m/s²) under command voltages ``u`` (V, unsaturated)."""
        q, dq, u = (np.asarray(a, dtype=float) for a in (q, dq, u))
        shape = (4,) + (1,) * (q.ndim - 1)
        rhs = (
            self.input_gain.reshape(shape) * u
            - self.actuator_damping.reshape(shape) * dq
            - self.coriolis_forces(q, dq)
            - self.gravity(q)
            - self.friction(dq)
        )
        m = self.mass_matrix(q) + np.diag(self.reflected_inertia).reshape((4, 4, *shape[1:]))
        m_last = np.moveaxis(m, (0, 1), (-2, -1))
        rhs_last = np.moveaxis(rhs, 0, -1)[..., None]
        return np.moveaxis(np.linalg.solve(m_last, rhs_last)[..., 0], -1, 0)

    def energy(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Mechanical energy ½ q'ᵀ (M + n² J_m) q' − g m34 d3, J (conserved when lossless)."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        shape = (4,) + (1,) * (q.ndim - 1)
        kinetic = 0.5 * np.einsum("i...,ij...,j...->...", dq, self.mass_matrix(q), dq)
        kinetic = kinetic + 0.5 * np.sum(self.reflected_inertia.reshape(shape) * dq**2, axis=0)
        return kinetic - self.params.gravity_m_s2 * self._m34 * q[2]

    def axis_models(self, q: np.ndarray) -> tuple[AxisTruth, ...]:
        """The true Eq. 6 values J_i, B_i, k_i, Fc_i of each axis at pose ``q`` (rad / m).

        J_i = M_ii(q) + n_i² J_mi (the diagonal of the reflected inertia), B_i the total viscous
        damping incl. back-EMF, k_i = n_i K_ti K_ai / R_i. Payload included.

        Everything else (coupling H_ij q_j'', Coriolis, gravity, friction) is Eq. 6's F. An
        experiment on one axis with the others held by a finite-bandwidth servo sees J_i only
        where the off-diagonal H_ij vanish; see
        :func:`smcid.smc_design.workflows._experiments.default_start_pose`.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (4,):
            raise DataError(f"q shape {q.shape} must be (4,) for axis_models")
        j = np.diag(self.mass_matrix(q)) + self.reflected_inertia
        b = self.link_damping + self.actuator_damping
        return tuple(
            AxisTruth(
                name=name,
                J=float(j[i]),
                B=float(b[i]),
                k=float(self.input_gain[i]),
                Fc=float(self.params.coulomb_friction[i]),
            )
            for i, name in enumerate(AXIS_NAMES)
        )

    def dynamics_vector(self) -> np.ndarray:
        """Coefficients the compiled simulator integrates (layout: the ``VEC_*`` constants).

        a1, a2, b, I4, m34, g, then per axis: reflected inertia n² J_m, total viscous damping,
        input gain, Coulomb level, smoothing velocity.
        """
        p = self.params
        vec = np.empty(VEC_SIZE)
        vec[:6] = (self._a1, self._a2, self._b, self._i4, self._m34, p.gravity_m_s2)
        vec[VEC_JR : VEC_JR + 4] = self.reflected_inertia
        vec[VEC_BV : VEC_BV + 4] = self.link_damping + self.actuator_damping
        vec[VEC_K : VEC_K + 4] = self.input_gain
        vec[VEC_FC : VEC_FC + 4] = p.coulomb_friction
        vec[VEC_VEPS : VEC_VEPS + 4] = p.coulomb_smoothing_velocity
        return vec
