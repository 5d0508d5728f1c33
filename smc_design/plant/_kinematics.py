"""Forward and inverse kinematics of the SCARA robot (x, y, z in m, tool angle φ in rad).

Denavit–Hartenberg table (standard convention; base frame z axis up, at the height z = 0 of the
lowest tool position)::

    joint   θ          d              a     α
    1       θ1         0              l1    0
    2       θ2         0              l2    π
    3       0          d3 − z_top     0     0        (prismatic, d3 positive downward)
    4       θ4         0              0     0

The α = π of joint 2 flips the z axis, so joints 3 and 4 act downward: the tool sits at
z = z_top − d3 and its angle is φ = θ1 + θ2 − θ4 (the sign the appendix's H14 = −I4 implies).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smcid._common.errors import DataError
from smcid.smc_design.plant._params import ScaraParams

ELBOWS = ("right", "left")


@dataclass(frozen=True)
class Pose:
    """Tool pose: position in m, angle φ in rad; floats or arrays (time on the last axis).

    Attributes
    ----------
    x_m, y_m, z_m : float or numpy.ndarray
        Tool position, m.
    phi_rad : float or numpy.ndarray
        Tool angle φ, rad.
    """

    x_m: np.ndarray | float
    y_m: np.ndarray | float
    z_m: np.ndarray | float
    phi_rad: np.ndarray | float

    def as_array(self) -> np.ndarray:
        """(4,) or (4, n) array [x, y, z, φ]."""
        return np.stack(np.broadcast_arrays(self.x_m, self.y_m, self.z_m, self.phi_rad)).astype(
            float
        )

    def to_dict(self) -> dict[str, float | list[float]]:
        """JSON-safe dict (floats or lists)."""
        return {
            key: np.asarray(getattr(self, key), dtype=float).tolist()
            for key in ("x_m", "y_m", "z_m", "phi_rad")
        }

    @classmethod
    def from_mm_deg(cls, x_mm: float, y_mm: float, z_mm: float, phi_deg: float) -> Pose:
        """Pose from millimetres and degrees (the paper's units)."""
        return cls(x_mm * 1e-3, y_mm * 1e-3, z_mm * 1e-3, float(np.deg2rad(phi_deg)))


def forward_kinematics(params: ScaraParams, q: np.ndarray) -> Pose:
    """Tool pose of joint positions ``q`` (rad, rad, m, rad), shape (4,) or (4, n).

    Parameters
    ----------
    params : ScaraParams
        The robot's geometry (link lengths, m; ``z_top_m``, m).
    q : array_like
        Joint positions (rad, rad, m, rad), shape (4,) or (4, n).

    Returns
    -------
    Pose
        ``x_m``, ``y_m``, ``z_m`` (m) and ``phi_rad`` (rad): floats for q of shape (4,), arrays of
        shape (n,) for (4, n).
    """
    q = np.asarray(q, dtype=float)
    if q.shape[:1] != (4,):
        raise DataError(f"q shape {q.shape} must be (4,) or (4, n)")
    l1, l2 = params.link_length_m[:2]
    q12 = q[0] + q[1]
    return Pose(
        x_m=l1 * np.cos(q[0]) + l2 * np.cos(q12),
        y_m=l1 * np.sin(q[0]) + l2 * np.sin(q12),
        z_m=params.z_top_m - q[2],
        phi_rad=q12 - q[3],
    )


def dh_transform(params: ScaraParams, q: np.ndarray) -> np.ndarray:
    """Homogeneous base-to-tool transform (4, 4) from the DH table, for one pose ``q`` (4,)."""
    q = np.asarray(q, dtype=float)
    l1, l2 = params.link_length_m[:2]
    rows = (
        (q[0], 0.0, l1, 0.0),
        (q[1], 0.0, l2, np.pi),
        (0.0, q[2] - params.z_top_m, 0.0, 0.0),
        (q[3], 0.0, 0.0, 0.0),
    )
    t = np.eye(4)
    for theta, d, a, alpha in rows:
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        t = t @ np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0.0, sa, ca, d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
    return t


def inverse_kinematics(params: ScaraParams, pose: Pose, *, elbow: str = "right") -> np.ndarray:
    """Joint positions (rad, rad, m, rad) reaching ``pose``, shape (4,) or (4, n).

    Parameters
    ----------
    params : ScaraParams
    pose : Pose
        Target; x, y, z in m, φ in rad (floats or arrays over time).
    elbow : {"right", "left"}
        "right": θ2 > 0 (the elbow lies to the right of the base-to-tool line seen from above).

    Returns
    -------
    numpy.ndarray
        Joint positions (rad, rad, m, rad), shape (4,) for a pose of floats or (4, n) for
        arrays of n.

    Raises
    ------
    DataError
        ``elbow`` is not one of the valid names, or a target lies outside the reach
        ``|l1 − l2|`` ≤ r ≤ l1 + l2 or the quill stroke 0 ≤ d3 ≤ l3 (the message names the target).

    Examples
    --------
    The joints of a pose reached with the elbow right (θ2 > 0) come back:

    >>> import numpy as np
    >>> from smcid.smc_design import forward_kinematics, inverse_kinematics, load_scara_params
    >>> params = load_scara_params()
    >>> q = np.array([0.3, 0.8, 0.05, 0.2])
    >>> pose = forward_kinematics(params, q)
    >>> round(float(pose.z_m), 6), round(float(pose.phi_rad), 6)
    (0.35, 0.9)
    >>> bool(np.allclose(inverse_kinematics(params, pose), q))
    True
    """
    if elbow not in ELBOWS:
        raise DataError(f"elbow={elbow!r} must be one of {list(ELBOWS)}")
    target = pose.as_array()
    x, y, z, phi = target
    l1, l2, l3 = params.link_length_m[:3]
    r2 = x**2 + y**2
    c2 = (r2 - l1**2 - l2**2) / (2.0 * l1 * l2)
    d3 = params.z_top_m - z
    tol = 1e-12
    bad = (np.abs(c2) > 1.0 + tol) | (d3 < -tol) | (d3 > l3 + tol)
    if np.any(bad):
        idx = np.flatnonzero(np.atleast_1d(bad))[0]
        pt = np.atleast_2d(target.T)[idx] if target.ndim > 1 else target
        raise DataError(
            f"pose (x={pt[0] * 1e3:.1f} mm, y={pt[1] * 1e3:.1f} mm, z={pt[2] * 1e3:.1f} mm) "
            f"is unreachable: radius must lie in "
            f"[{abs(l1 - l2) * 1e3:.0f}, {(l1 + l2) * 1e3:.0f}] mm "
            f"and z in [{(params.z_top_m - l3) * 1e3:.0f}, {params.z_top_m * 1e3:.0f}] mm"
        )
    c2 = np.clip(c2, -1.0, 1.0)
    s2 = np.sqrt(1.0 - c2**2) * (1.0 if elbow == "right" else -1.0)
    q2 = np.arctan2(s2, c2)
    q1 = np.arctan2(y, x) - np.arctan2(l2 * s2, l1 + l2 * c2)
    q1 = np.mod(q1 + np.pi, 2.0 * np.pi) - np.pi
    q4 = q1 + q2 - phi
    return np.stack([q1, q2, np.clip(d3, 0.0, l3), q4])


def jacobian(params: ScaraParams, q: np.ndarray) -> np.ndarray:
    """d[x, y, z, φ]/dq at ``q`` (4,) or (4, n): shape (4, 4) or (4, 4, n).

    Parameters
    ----------
    params : ScaraParams
        The robot's geometry (link lengths, m).
    q : array_like
        Joint positions (rad, rad, m, rad), shape (4,) or (4, n).

    Returns
    -------
    numpy.ndarray
        Shape (4, 4) or (4, 4, n): rows x, y, z (m per rad or m per m) and φ (rad per rad),
        columns the joints.
    """
    q = np.asarray(q, dtype=float)
    l1, l2 = params.link_length_m[:2]
    q12 = q[0] + q[1]
    jac = np.zeros((4, 4, *q.shape[1:]))
    jac[0, 0] = -l1 * np.sin(q[0]) - l2 * np.sin(q12)
    jac[0, 1] = -l2 * np.sin(q12)
    jac[1, 0] = l1 * np.cos(q[0]) + l2 * np.cos(q12)
    jac[1, 1] = l2 * np.cos(q12)
    jac[2, 2] = -1.0
    jac[3, 0] = jac[3, 1] = 1.0
    jac[3, 3] = -1.0
    return jac
