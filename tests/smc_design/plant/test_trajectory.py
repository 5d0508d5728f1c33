"""Trajectories: quintic boundary conditions, straight Cartesian lines, the paper's moves, files."""

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.plant._kinematics import Pose, forward_kinematics
from smcid.smc_design.plant._params import DEFAULT_PARAMS_PATH, load_scara_params
from smcid.smc_design.plant._trajectory import (
    cartesian_line,
    load_trajectory,
    paper_trajectory,
    quintic_joint,
)


@pytest.fixture(scope="module")
def params():
    return load_scara_params()


def _check_derivatives(traj, atol):
    """dq and ddq agree with central differences of q and dq."""
    t = np.linspace(0.01, traj.duration_s - 0.01, 97)
    h = 1e-5
    mid, hi, lo = traj.sample(t), traj.sample(t + h), traj.sample(t - h)
    np.testing.assert_allclose((hi.q - lo.q) / (2 * h), mid.dq, atol=atol)
    np.testing.assert_allclose((hi.dq - lo.dq) / (2 * h), mid.ddq, atol=atol * 10)


def test_quintic_joint_rests_at_both_ends_and_is_consistent():
    q0, q1 = np.array([0.1, 0.5, 0.1, 0.0]), np.array([-0.4, 1.2, 0.3, 1.0])
    traj = quintic_joint(q0, q1, 2.0)
    start, end = traj.sample(0.0), traj.sample(2.0)
    np.testing.assert_allclose(start.q, q0)
    np.testing.assert_allclose(end.q, q1)
    for s in (start, end):
        np.testing.assert_allclose(s.dq, 0.0, atol=1e-15)
        np.testing.assert_allclose(s.ddq, 0.0, atol=1e-15)
    # peak speed of the quintic law: 15/8 · Δq / T
    peak = np.max(np.abs(traj.sample(np.linspace(0, 2, 2001)).dq), axis=1)
    np.testing.assert_allclose(peak, 15 / 8 * np.abs(q1 - q0) / 2.0, rtol=1e-6)
    _check_derivatives(traj, 1e-6)


def test_trajectory_holds_after_its_duration():
    traj = quintic_joint(np.zeros(4), np.ones(4) * 0.1, 1.0)
    late = traj.sample(np.array([1.5, 3.0]))
    np.testing.assert_allclose(late.q, 0.1)
    np.testing.assert_array_equal(late.dq, 0.0)
    assert late.q.shape == (4, 2)


def test_cartesian_line_stays_on_the_line(params):
    p0, p1 = Pose(0.3, 0.2, 0.1, 0.2), Pose(0.45, -0.1, 0.3, -0.5)
    traj = cartesian_line(params, p0, p1, 1.5)
    t = np.linspace(0, 1.5, 301)
    pose = forward_kinematics(params, traj.sample(t).q).as_array()
    a, b = p0.as_array(), p1.as_array()
    frac = (pose[0] - a[0]) / (b[0] - a[0])
    np.testing.assert_allclose(pose, a[:, None] + np.outer(b - a, frac), atol=1e-12)
    assert frac[0] == pytest.approx(0.0, abs=1e-12) and frac[-1] == pytest.approx(1.0)
    _check_derivatives(traj, 1e-5)


def test_cartesian_line_across_the_negative_x_axis_is_continuous(params):
    traj = cartesian_line(params, Pose(-0.3, 0.1, 0.1, 3.0), Pose(-0.3, -0.1, 0.1, 3.3), 1.0)
    q = traj.sample(np.linspace(0, 1.0, 1001)).q
    assert np.max(np.abs(np.diff(q, axis=1))) < 0.01
    pose = forward_kinematics(params, q)
    np.testing.assert_allclose(pose.y_m[[0, -1]], [0.1, -0.1], atol=1e-12)
    _check_derivatives(traj, 1e-5)


def test_paper_sim_move_joins_the_papers_points(params):
    traj = paper_trajectory("paper-sim", params)
    start = forward_kinematics(params, traj.start)
    end = forward_kinematics(params, traj.end)
    assert [start.x_m, start.y_m, start.z_m] == pytest.approx([0.25, 0.10, 0.02], abs=1e-12)
    assert [end.x_m, end.y_m, end.z_m] == pytest.approx([0.25, -0.10, 0.20], abs=1e-12)
    assert np.rad2deg([start.phi_rad, end.phi_rad]) == pytest.approx([40.0, -40.0])
    assert traj.duration_s == 1.0
    _check_derivatives(traj, 1e-5)


def test_paper_exp_move_is_in_the_xy_plane_with_axis4_at_rest_at_the_ends(params):
    traj = paper_trajectory("paper-exp", params)
    t = np.linspace(0, 1.0, 101)
    ref = traj.sample(t)
    pose = forward_kinematics(params, ref.q)
    np.testing.assert_allclose(pose.x_m, 0.4, atol=1e-12)
    assert pose.y_m[0] == pytest.approx(0.15) and pose.y_m[-1] == pytest.approx(-0.13)
    np.testing.assert_allclose(ref.q[2], ref.q[2, 0], atol=1e-15)
    assert traj.start[3] == pytest.approx(0.0, abs=1e-12)
    assert traj.end[3] == pytest.approx(0.0, abs=1e-12)


def test_unknown_name_lists_the_builtin_names(params):
    with pytest.raises(
        DataError, match=r"name='paper' must be one of \['paper-sim', 'paper-exp'\]"
    ):
        paper_trajectory("paper", params)


def test_line_through_unreachable_space_is_rejected(params):
    with pytest.raises(DataError, match=r"is unreachable"):
        cartesian_line(params, Pose(0.3, 0.3, 0.1, 0.0), Pose(-0.3, -0.3, 0.1, 0.0), 1.0)


def test_non_positive_duration_is_rejected():
    with pytest.raises(DataError, match=r"duration_s=0.0 must be a finite number > 0"):
        quintic_joint(np.zeros(4), np.ones(4), 0.0)


def test_bad_joint_vector_is_echoed():
    with pytest.raises(DataError, match=r"q1=\[1.0, 2.0\] must be 4 finite joint values"):
        quintic_joint(np.zeros(4), [1.0, 2.0], 1.0)


def _write_csv(tmp_path, text):
    path = tmp_path / "traj.csv"
    path.write_text(text, encoding="utf-8")
    return path


def test_trajectory_file_reproduces_a_smooth_move(tmp_path, params):
    ref = quintic_joint(np.zeros(4), np.array([0.5, -0.3, 0.1, 1.0]), 1.0)
    t = np.linspace(0, 1.0, 201)
    s = ref.sample(t)
    rows = ["q4,time_s,q1,q2,q3,comment"] + [
        ",".join(repr(float(v)) for v in (s.q[3, k], t[k] + 5.0, *s.q[:3, k])) + ",x"
        for k in range(t.size)
    ]
    path = _write_csv(tmp_path, "\n".join(rows) + "\n")
    before = path.read_bytes()
    traj = load_trajectory(path, params)
    assert traj.duration_s == pytest.approx(1.0)  # time shifted to start at 0
    mid = traj.sample(t[5:-5])
    np.testing.assert_allclose(mid.q, s.q[:, 5:-5], atol=1e-12)
    np.testing.assert_allclose(mid.dq, s.dq[:, 5:-5], atol=1e-4)
    assert path.read_bytes() == before


def test_load_trajectory_by_name(params):
    assert load_trajectory("paper-exp", params).name == "paper-exp"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", r"empty file; expected header time_s,q1,q2,q3,q4"),
        ("time_s,q1,q2,q3\n0,0,0,0\n", r"column\(s\) \['q4'\] missing"),
        (
            "time_s,q1,q2,q3,q4\n0,0,0,0,0\n1,0,a,0,0\n",
            r"row 3 .*: \['time_s', 'q1', 'q2', 'q3', 'q4'\] must be numbers",
        ),
        ("time_s,q1,q2,q3,q4\n0,0,0,0,0\n1,0,nan,0,0\n", r"row 3 column q2 is not finite"),
        ("time_s,q1,q2,q3,q4\n0,0,0,0,0\n1,0,0,0,0\n", r"2 data rows; at least 4"),
        (
            "time_s,q1,q2,q3,q4\n0,0,0,0,0\n1,0,0,0,0\n\n1,0,0,0,0\n2,0,0,0,0\n",
            r"time_s must increase strictly; row 5 has 1.0 after 1.0",
        ),
    ],
)
def test_bad_trajectory_files_are_named(tmp_path, params, text, message):
    path = _write_csv(tmp_path, text)
    with pytest.raises(DataError, match=message):
        load_trajectory(path, params)


def test_missing_file_or_name_is_reported(params):
    with pytest.raises(DataError, match=r"trajectory='nope.csv' is neither a built-in name"):
        load_trajectory("nope.csv", params)


def test_example_trajectory_file_is_the_paper_experiment_move(params):
    path = DEFAULT_PARAMS_PATH.parent / "example_trajectory.csv"
    from_file = load_trajectory(path, params)
    paper = paper_trajectory("paper-exp", params)
    t = np.linspace(0.05, 0.95, 37)
    np.testing.assert_allclose(from_file.sample(t).q, paper.sample(t).q, atol=1e-6)
    np.testing.assert_allclose(from_file.sample(t).dq, paper.sample(t).dq, atol=1e-3)
