"""Baselines: PD formula and gains, computed torque exact vs nominal model (the paper's figures)."""

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.control._baselines import (
    ComputedTorqueController,
    PDController,
    paper_pd_gains,
)
from smcid.smc_design.plant._kinematics import forward_kinematics
from smcid.smc_design.plant._params import load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import Controller, simulate
from smcid.smc_design.plant._trajectory import paper_trajectory


@pytest.fixture(scope="module")
def params():
    return load_scara_params()


def _ee_error_mm(params, run):
    actual = forward_kinematics(params, run.q).as_array()[:3]
    desired = forward_kinematics(params, run.qd).as_array()[:3]
    return 1e3 * np.linalg.norm(actual - desired, axis=0)


@pytest.fixture(scope="module")
def ct_runs(params):
    traj = paper_trajectory("paper-sim", params)
    nominal = ScaraModel(params)
    runs = {}
    for payload in (0.0, 8.0):
        ct = ComputedTorqueController.critically_damped(nominal)
        runs[payload] = simulate(ScaraModel(params, payload_kg=payload), ct, traj)
    return runs


def test_pd_law_and_batch_shapes():
    pd = PDController(kp=[1.0, 2.0, 3.0, 4.0], kd=0.5)
    q = np.array([[0.1, 0.2, 0.3, 0.4], [0.0, 0.0, 0.0, 0.0]])
    dq = np.ones((2, 4))
    u = pd(0.0, q, dq, np.zeros(4), np.zeros(4), np.zeros(4))
    np.testing.assert_allclose(u, [[-0.6, -0.9, -1.4, -2.1], [-0.5, -0.5, -0.5, -0.5]])
    assert isinstance(pd, Controller)
    q_copy = q.copy()
    pd(0.0, q, dq, np.zeros(4), np.zeros(4), np.zeros(4))
    np.testing.assert_array_equal(q, q_copy)


def test_paper_pd_gains_convert_degree_units():
    gains = paper_pd_gains()
    assert gains.kp[:2] == pytest.approx([2 * 180 / np.pi] * 2)
    assert gains.kd[:2] == pytest.approx([0.25 * 180 / np.pi * 1e-3, 0.375 * 180 / np.pi * 1e-3])
    assert set(gains.to_dict()) == {"kp", "kd", "note"}


def test_computed_torque_with_exact_model_tracks_within_0_1_mm(params, ct_runs):
    assert np.max(_ee_error_mm(params, ct_runs[0.0])) < 0.1


def test_computed_torque_on_nominal_model_sags_tens_of_mm_on_axis3_with_8kg(ct_runs):
    err3_mm = 1e3 * np.max(np.abs(ct_runs[8.0].error[2]))
    assert 10.0 < err3_mm < 60.0  # the paper reports 28 mm
    # the other axes barely notice a point mass they are told nothing about
    assert err3_mm > 5 * 1e3 * 0.65 * np.max(np.abs(ct_runs[8.0].error[[0, 1]]))


def test_computed_torque_batch_form_matches_single(params):
    ct = ComputedTorqueController.critically_damped(ScaraModel(params), 25.0)
    rng = np.random.default_rng(0)
    q, dq, qd, dqd, ddqd = (rng.normal(size=(3, 4)) for _ in range(5))
    batch = ct(0.0, q, dq, qd, dqd, ddqd)
    for i in range(3):
        np.testing.assert_allclose(batch[i], ct(0.0, q[i], dq[i], qd[i], dqd[i], ddqd[i]))


def test_paper_pd_on_experiment_move_has_mm_level_error(params):
    traj = paper_trajectory("paper-exp", params)
    run = simulate(ScaraModel(params), PDController.from_gains(paper_pd_gains()), traj)
    err = _ee_error_mm(params, run)
    assert np.all(np.isfinite(err))
    assert 1.0 < np.max(err) < 30.0  # the paper reports about 5 mm
    assert np.max(np.abs(run.u)) < 10.0  # inside the voltage limit: no saturation hides errors
    assert err[-1] < 0.2 * np.max(err)  # the type-1 loop settles after the move


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kp": [1.0, -1.0, 0.0, 0.0], "kd": 0.0}, r"kp=\[1.0, -1.0, 0.0, 0.0\] must be 4 finite"),
        ({"kp": 1.0, "kd": np.nan}, r"kd=\[nan, nan, nan, nan\] must be 4 finite"),
    ],
)
def test_bad_pd_gains_are_echoed(kwargs, message):
    with pytest.raises(DataError, match=message):
        PDController(**kwargs)


def test_bad_ct_bandwidth_is_echoed(params):
    with pytest.raises(DataError, match=r"bandwidth_rad_s=0.0 must be > 0"):
        ComputedTorqueController.critically_damped(ScaraModel(params), 0.0)
