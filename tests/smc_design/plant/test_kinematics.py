"""Forward/inverse kinematics against the DH product and each other."""

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.plant._kinematics import (
    Pose,
    dh_transform,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
)
from smcid.smc_design.plant._params import load_scara_params


@pytest.fixture(scope="module")
def params():
    return load_scara_params()


def _joints(n, seed=0):
    rng = np.random.default_rng(seed)
    return np.vstack([rng.uniform(-3, 3, n), rng.uniform(0.2, 2.9, n), rng.uniform(0, 0.4, n),
                      rng.uniform(-3, 3, n)])  # fmt: skip


def test_forward_kinematics_matches_dh_table(params):
    q = _joints(30)
    pose = forward_kinematics(params, q)
    for k in range(q.shape[1]):
        t = dh_transform(params, q[:, k])
        assert t[:3, 3] == pytest.approx([pose.x_m[k], pose.y_m[k], pose.z_m[k]], abs=1e-14)
        # the tool's x axis, seen from above, points at angle φ
        assert np.arctan2(t[1, 0], t[0, 0]) == pytest.approx(
            np.angle(np.exp(1j * pose.phi_rad[k])), abs=1e-12
        )


@pytest.mark.parametrize("elbow", ["right", "left"])
def test_inverse_kinematics_round_trips(params, elbow):
    q = _joints(50, seed=1)
    if elbow == "left":
        q[1] = -q[1]
    back = inverse_kinematics(params, forward_kinematics(params, q), elbow=elbow)
    wrap = np.angle(np.exp(1j * (back - q)))
    np.testing.assert_allclose(wrap[[0, 1, 3]], 0.0, atol=1e-10)
    np.testing.assert_allclose(back[2], q[2], atol=1e-12)


def test_paper_points_are_reached_in_mm(params):
    pose = Pose.from_mm_deg(250.0, 100.0, 20.0, 40.0)
    q = inverse_kinematics(params, pose)
    back = forward_kinematics(params, q)
    assert [back.x_m, back.y_m, back.z_m] == pytest.approx([0.25, 0.10, 0.02], abs=1e-12)
    assert back.phi_rad == pytest.approx(np.deg2rad(40.0), abs=1e-12)
    assert q[2] == pytest.approx(0.38)  # z = z_top - d3


def test_jacobian_matches_finite_differences(params):
    q = _joints(5, seed=2)
    eps = 1e-7
    for k in range(q.shape[1]):
        num = np.empty((4, 4))
        for j in range(4):
            dq = np.zeros(4)
            dq[j] = eps
            hi = forward_kinematics(params, q[:, k] + dq).as_array()
            lo = forward_kinematics(params, q[:, k] - dq).as_array()
            num[:, j] = (hi - lo) / (2 * eps)
        np.testing.assert_allclose(jacobian(params, q[:, k]), num, atol=1e-7)


def test_unreachable_radius_names_the_target(params):
    with pytest.raises(
        DataError, match=r"pose \(x=700.0 mm, y=0.0 mm, z=100.0 mm\) is unreachable"
    ):
        inverse_kinematics(params, Pose.from_mm_deg(700.0, 0.0, 100.0, 0.0))


def test_unreachable_height_names_the_target(params):
    with pytest.raises(DataError, match=r"z=450.0 mm\) is unreachable.*z in \[0, 400\] mm"):
        inverse_kinematics(params, Pose.from_mm_deg(300.0, 0.0, 450.0, 0.0))


def test_unreachable_point_in_a_series_is_named(params):
    pose = Pose(np.array([0.3, 0.3, 0.01]), np.zeros(3), np.full(3, 0.1), np.zeros(3))
    with pytest.raises(DataError, match=r"pose \(x=10.0 mm"):
        inverse_kinematics(params, pose)


def test_bad_elbow_lists_valid_names(params):
    with pytest.raises(DataError, match=r"elbow='up' must be one of \['right', 'left'\]"):
        inverse_kinematics(params, Pose(0.3, 0.0, 0.1, 0.0), elbow="up")


def test_forward_kinematics_rejects_wrong_shape(params):
    with pytest.raises(DataError, match=r"q shape \(3,\) must be \(4,\) or \(4, n\)"):
        forward_kinematics(params, np.zeros(3))
