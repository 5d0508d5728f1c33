"""The fixed-step simulator: RK4 convergence, ZOH, saturation, quantization, batches, errors."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from smcid._common.errors import DataError, SimulationError
from smcid.smc_design.control._baselines import (
    ComputedTorqueController,
    PDController,
    paper_pd_gains,
)
from smcid.smc_design.plant._params import load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import encoder_quantization, simulate, simulate_batch
from smcid.smc_design.plant._trajectory import paper_trajectory, quintic_joint


@pytest.fixture(scope="module")
def params():
    return load_scara_params()


@pytest.fixture(scope="module")
def paper_sim(params):
    return paper_trajectory("paper-sim", params)


class Constant:
    """Open loop: the same voltages at every sample; counts its calls."""

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)
        self.calls = 0

    def reset(self, n_batch=None):
        self.calls = 0
        self.n_batch = n_batch

    def __call__(self, t_s, q, dq, qd, dqd, ddqd):
        self.calls += 1
        return np.broadcast_to(self.u, np.shape(q)).copy()


@pytest.mark.parametrize("payload", [0.0, 8.0])
def test_step_halving_changes_final_state_by_under_1e_7(params, paper_sim, payload):
    model = ScaraModel(params, payload_kg=payload)
    ct = ComputedTorqueController.critically_damped(ScaraModel(params))
    coarse = simulate(model, ct, paper_sim, substeps=4)
    fine = simulate(model, ct, paper_sim, substeps=8)
    assert np.max(np.abs(coarse.q[:, -1] - fine.q[:, -1])) <= 1e-7
    assert np.max(np.abs(coarse.dq[:, -1] - fine.dq[:, -1])) <= 1e-6


def test_simulator_matches_numpy_model_integrated_by_scipy(params):
    model = ScaraModel(params, payload_kg=2.0)
    q0, dq0 = np.array([0.2, 1.0, 0.1, 0.3]), np.array([0.5, -0.4, 0.1, 2.0])
    u = np.array([1.0, -0.5, 0.3, 0.2])
    hold = quintic_joint(q0, q0, 1.0)
    run = simulate(model, Constant(u), hold, t_end_s=0.02, q0=q0, dq0=dq0, substeps=8)

    def rhs(_t, x):
        return np.r_[x[4:], model.forward_dynamics(x[:4], x[4:], u)]

    ref = solve_ivp(rhs, (0.0, 0.02), np.r_[q0, dq0], rtol=1e-12, atol=1e-12, t_eval=run.t_s)
    np.testing.assert_allclose(run.q, ref.y[:4], atol=1e-11)
    np.testing.assert_allclose(run.dq, ref.y[4:], atol=1e-8)


def test_controller_is_called_once_per_sample_and_input_held(params, paper_sim):
    ctrl = Constant([0.5, 0.0, 0.0, 0.0])
    run = simulate(ScaraModel(params), ctrl, paper_sim, t_end_s=0.2)
    assert run.t_s.shape == (201,) and run.q.shape == (4, 201) and run.u.shape == (4, 201)
    assert ctrl.calls == 201 and ctrl.n_batch is None
    np.testing.assert_allclose(run.t_s[1] - run.t_s[0], 1e-3)
    assert np.all(run.u[0] == 0.5)


def test_voltage_saturation_clips_commands(params, paper_sim):
    run = simulate(ScaraModel(params), Constant([50.0, -50.0, 0.0, 0.0]), paper_sim, t_end_s=0.05)
    assert np.all(run.u[0] == 10.0) and np.all(run.u[1] == -10.0)
    run = simulate(ScaraModel(params), Constant([50.0, 0, 0, 0]), paper_sim, t_end_s=0.01,
                   u_limit_v=3.0)  # fmt: skip
    assert np.all(run.u[0] == 3.0)


def test_quantized_measurement_is_seen_by_the_controller(params, paper_sim):
    model = ScaraModel(params)
    step = encoder_quantization(model, 8192)
    np.testing.assert_allclose(step[0], 2 * np.pi / (8192 * 100))
    seen = []

    class Spy(Constant):
        def __call__(self, t_s, q, dq, qd, dqd, ddqd):
            seen.append((q.copy(), dq.copy()))
            return super().__call__(t_s, q, dq, qd, dqd, ddqd)

    coarse = np.full(4, 1e-3)
    simulate(model, Spy([1.0, 1.0, 1.0, 1.0]), paper_sim, t_end_s=0.05, quantization=coarse)
    qs = np.array([s[0] for s in seen])
    dqs = np.array([s[1] for s in seen])
    np.testing.assert_allclose(qs / 1e-3, np.round(qs / 1e-3), atol=1e-9)
    np.testing.assert_allclose(dqs[1:], np.diff(qs, axis=0) / 1e-3, atol=1e-9)


def test_batch_equals_individual_runs(params, paper_sim):
    gains = paper_pd_gains()
    models = [ScaraModel(params, payload_kg=m) for m in (0.0, 4.0, 8.0)]
    batch = simulate_batch(models, PDController.from_gains(gains), paper_sim, t_end_s=0.6)
    assert batch.q.shape == (3, 4, 601) and batch.n_batch == 3
    for i, model in enumerate(models):
        single = simulate(model, PDController.from_gains(gains), paper_sim, t_end_s=0.6)
        np.testing.assert_allclose(batch.q[i], single.q, rtol=0, atol=1e-13)
        np.testing.assert_allclose(batch.u[i], single.u, rtol=0, atol=1e-12)
    assert batch.run(2).payload_kg == 8.0
    # more payload on the downward axis 3 -> the PD loop sags further
    sag = [np.max(batch.error[i, 2]) for i in range(3)]
    assert sag[0] < sag[1] < sag[2]


def test_batch_passes_batch_shaped_arrays_to_the_controller(params, paper_sim):
    ctrl = Constant(np.zeros(4))
    simulate_batch([ScaraModel(params)] * 2, ctrl, paper_sim, t_end_s=0.01)
    assert ctrl.n_batch == 2


def test_divergence_raises_with_the_time(params, paper_sim):
    # a derivative gain far beyond k·kd·Ts/J = 2 makes the sampled loop explode
    wild = PDController(kp=0.0, kd=[0.0, 0.0, 0.0, 1e3])
    with pytest.raises(SimulationError, match=r"simulation diverged at t=0\.\d+ s: robot 0 axis4"):
        simulate(ScaraModel(params), wild, paper_sim, u_limit_v=np.inf,
                 q0=paper_sim.start + np.array([0, 0, 0, 1e-3]))  # fmt: skip


def test_non_finite_controller_output_raises_with_the_time(params, paper_sim):
    class Broken(Constant):
        def __call__(self, t_s, q, dq, qd, dqd, ddqd):
            return np.full(4, np.nan) if t_s >= 0.0105 else np.zeros(4)

    with pytest.raises(SimulationError, match=r"non-finite voltages at t=0.0110 s"):
        simulate(ScaraModel(params), Broken(0.0), paper_sim)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"ts_s": 0.0}, r"ts_s=0.0 must be a finite number > 0"),
        ({"substeps": 0}, r"substeps=0 must be an integer >= 1"),
        ({"t_end_s": 1e-5}, r"t_end_s=1e-05 must be >= ts_s=0.001"),
        ({"q0": np.zeros(3)}, r"q0 shape \(3,\) must be \(4,\) or \(1, 4\)"),
        ({"u_limit_v": -1.0}, r"u_limit_v=\[-1.0, -1.0, -1.0, -1.0\] must be 4 values > 0"),
        ({"quantization": 0.0}, r"quantization=\[0.0, 0.0, 0.0, 0.0\] must be 4 values > 0"),
    ],
)
def test_bad_options_are_named(params, paper_sim, kwargs, message):
    with pytest.raises(DataError, match=message):
        simulate(ScaraModel(params), Constant(np.zeros(4)), paper_sim, **kwargs)


def test_empty_batch_is_rejected(paper_sim):
    with pytest.raises(DataError, match=r"models is empty"):
        simulate_batch([], Constant(np.zeros(4)), paper_sim)


def test_step_halving_through_velocity_reversals_with_coulomb_friction(params, paper_sim):
    # every axis starts moving the wrong way, so it crosses v = 0 inside the tanh band
    model = ScaraModel(params, payload_kg=2.0)
    pd = PDController.from_gains(paper_pd_gains())
    dq0 = np.array([-0.3, -0.3, -0.05, -2.0])
    runs = [simulate(model, pd, paper_sim, dq0=dq0, t_end_s=0.5, substeps=s) for s in (4, 8)]
    crossings = np.sum(np.diff(np.sign(runs[1].dq), axis=1) != 0, axis=1)
    assert np.all(crossings >= 1)
    assert np.max(np.abs(runs[0].q[:, -1] - runs[1].q[:, -1])) <= 1e-7


def test_large_batches_take_the_threaded_kernel_with_the_same_results(params, paper_sim):
    rng = np.random.default_rng(5)
    models = [ScaraModel(params, payload_kg=m) for m in rng.uniform(0.0, 8.0, 64)]
    pd = PDController.from_gains(paper_pd_gains())
    batch = simulate_batch(models, pd, paper_sim, t_end_s=0.05)
    for i in (0, 37, 63):
        single = simulate(models[i], pd, paper_sim, t_end_s=0.05)
        np.testing.assert_allclose(batch.q[i], single.q, rtol=0, atol=1e-13)
