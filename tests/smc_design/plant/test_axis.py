"""The stick-slip axis: exact slip exponentials, exact stops and rests, the sampled loops."""

import math

import numpy as np
import pytest

from smcid._common.errors import DataError, SimulationError
from smcid.smc_design.plant._axis import AxisPlant, PositionLoop, simulate_axis, simulate_axis_batch

FS = 1000.0
TS = 1.0 / FS
PLANT = AxisPlant(J=0.204, B=1.27, Fc=0.3, Fs=0.4, offset=0.05)


def _fine_reference(plant, u, substeps=1000):
    """Independent check: exact exponential substeps, stop on a sign change (O(h) error)."""
    h = TS / substeps
    tau = plant.J / plant.B
    a = math.exp(-h / tau)
    q = v = 0.0
    qs, vs = [], []
    for un in u:
        qs.append(q)
        vs.append(v)
        force = plant.k * un - plant.offset
        for _ in range(substeps):
            if v == 0.0:
                if abs(force) <= plant.Fs:
                    continue
                direction = math.copysign(1.0, force)
            else:
                direction = math.copysign(1.0, v)
            vss = (force - direction * plant.Fc) / plant.B
            v_new = vss + (v - vss) * a
            q += vss * h + (v - vss) * tau * (1.0 - a)
            v = 0.0 if v_new * direction < 0.0 else v_new
    return np.array(qs), np.array(vs)


def test_slip_from_rest_is_the_closed_form_exponential():
    run = simulate_axis(PLANT, np.full(2000, 1.0))
    t = run.t_s
    vss = (1.0 - PLANT.offset - PLANT.Fc) / PLANT.B
    tau = PLANT.tau_s
    np.testing.assert_allclose(run.v, vss * (1.0 - np.exp(-t / tau)), rtol=0, atol=1e-14)
    np.testing.assert_allclose(
        run.q, vss * (t - tau * (1.0 - np.exp(-t / tau))), rtol=0, atol=1e-13
    )


def test_axis_stays_exactly_at_rest_until_the_force_exceeds_breakaway():
    # |k u - offset| = 0.39 <= Fs = 0.4: stuck, although it exceeds Fc = 0.3
    stuck = simulate_axis(PLANT, np.full(500, 0.44))
    assert np.all(stuck.v == 0.0) and np.all(stuck.q == 0.0)
    assert stuck.rest_share == 1.0
    moving = simulate_axis(PLANT, np.full(3000, 0.46))
    # once free, sliding friction is Fc, not Fs: v -> (0.41 - 0.3) / B
    assert moving.v[-1] == pytest.approx((0.46 - 0.05 - 0.3) / PLANT.B, rel=1e-6)
    assert moving.rest_share == pytest.approx(1 / 3000)  # only the start sample


def test_a_stop_is_exact_and_the_axis_then_stays_put():
    spin_up = simulate_axis(PLANT, np.full(1501, 2.0))  # its last sample is t = 1.5 s
    u = np.concatenate([np.full(1500, 2.0), np.zeros(1000)])
    run = simulate_axis(PLANT, u)
    v0, q0 = float(spin_up.v[-1]), float(spin_up.q[-1])
    # after u = 0 the force is -offset - Fc: v = vss + (v0 - vss) e^{-t/tau} reaches 0 at t*
    force = -PLANT.offset
    vss = (force - PLANT.Fc) / PLANT.B
    t_stop = PLANT.tau_s * math.log1p(-v0 / vss)
    q_stop = q0 + vss * t_stop + PLANT.tau_s * v0
    stop_sample = 1500 + math.ceil(t_stop / TS)
    assert np.all(run.v[stop_sample:] == 0.0)
    assert np.all(run.v[1500:stop_sample] > 0.0)
    np.testing.assert_allclose(run.q[stop_sample:], q_stop, rtol=0, atol=1e-14)


def test_stick_slip_under_a_sine_matches_a_fine_step_reference():
    t = np.arange(1500) * TS
    u = 0.6 * np.sin(2 * np.pi * 1.5 * t) + 0.3 * np.sin(2 * np.pi * 7.0 * t)
    run = simulate_axis(PLANT, u)
    q_ref, v_ref = _fine_reference(PLANT, u)
    assert 0.1 < run.rest_share < 0.9  # it sticks and slips
    np.testing.assert_allclose(run.q, q_ref, rtol=0, atol=2e-8)
    np.testing.assert_allclose(run.v, v_ref, rtol=0, atol=5e-6)
    # where the reference rests (exactly 0), so does the exact integrator
    assert np.all(run.v[v_ref == 0.0] == 0.0)


def test_stribeck_integrator_is_exact_when_breakaway_equals_sliding():
    plain = AxisPlant(J=0.204, B=1.27, Fc=0.3, offset=0.05)
    flat = AxisPlant(J=0.204, B=1.27, Fc=0.3, Fs=0.3, offset=0.05, stribeck_velocity=0.01)
    t = np.arange(3000) * TS
    u = 0.8 * np.sin(2 * np.pi * 0.7 * t)
    exact, rk4 = simulate_axis(plain, u), simulate_axis(flat, u)
    np.testing.assert_allclose(rk4.q, exact.q, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(rk4.v == 0.0, exact.v == 0.0)


def test_stribeck_axis_rests_exactly_and_only_below_breakaway():
    plant = AxisPlant(J=0.204, B=1.27, Fc=0.3, Fs=0.45, offset=0.0, stribeck_velocity=0.02)
    t = np.arange(4000) * TS
    u = 0.7 * np.sin(2 * np.pi * 0.5 * t)
    run = simulate_axis(plant, u)
    rest = run.v == 0.0
    assert 0.1 < rest.mean() < 0.9
    # an axis at rest at two consecutive samples never felt more than the breakaway force
    held = rest[:-1] & rest[1:]
    assert np.all(np.abs(plant.k * u[:-1][held]) <= plant.Fs)
    assert np.all(np.diff(run.q)[held] == 0.0)


def test_pd_loop_tracks_a_ramp_with_the_steady_state_error_of_the_constant_force():
    loop = PositionLoop.for_bandwidth(PLANT, 5.0)
    n = 4000
    speed = 0.2
    q_ref = speed * np.arange(n) * TS
    run = simulate_axis(PLANT, np.zeros(n), loop=loop, q_ref=q_ref, dq_ref=np.full(n, speed))
    # u = kp e + kd (speed - v) balances B speed + Fc + offset once the loop has settled
    error = q_ref[-1] - run.q[-1]
    assert error == pytest.approx((PLANT.B * speed + PLANT.Fc + PLANT.offset) / loop.kp, rel=1e-3)
    assert run.v[-1] == pytest.approx(speed, rel=1e-6)


def test_a_python_loop_gives_the_same_run_as_the_compiled_pd():
    loop = PositionLoop(kp=150.0, kd=5.0)
    previous = {}

    def user(t_s, q_meas, q_ref):
        dq = 0.0 if not previous else (q_meas - previous["q"]) / TS
        previous["q"] = q_meas
        return loop.kp * (q_ref - q_meas) + loop.kd * (0.0 - dq)

    u = 0.5 * np.sin(2 * np.pi * 3.0 * np.arange(1500) * TS)
    options = dict(q_ref=np.full(1500, 0.01), encoder_step=1e-5, noise_std=1e-6, seed=3)
    compiled = simulate_axis(PLANT, u, loop=loop, **options)
    python = simulate_axis(PLANT, u, loop=user, **options)
    np.testing.assert_allclose(python.u, compiled.u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(python.q, compiled.q, rtol=0, atol=1e-15)


def test_batch_runs_are_the_single_runs_of_their_seeds_and_starts():
    loop = PositionLoop.for_bandwidth(PLANT, 5.0, derivative_cutoff_hz=200.0)
    u = 0.8 * np.sin(2 * np.pi * 2.0 * np.arange(1000) * TS)
    options = dict(loop=loop, encoder_step=1e-5, noise_std=2e-6)
    batch = simulate_axis_batch(PLANT, u, seeds=(4, 7), q0=[0.0, 0.3], **options)
    assert batch.q.shape == (2, 1000) and batch.n_batch == 2
    for index, (seed, q0) in enumerate(((4, 0.0), (7, 0.3))):
        single = simulate_axis(PLANT, u, seed=seed, q0=q0, **options)
        np.testing.assert_array_equal(batch.run(index).q, single.q)
        np.testing.assert_array_equal(batch.run(index).u, single.u)


def test_the_encoder_quantizes_then_adds_the_noise():
    run = simulate_axis(PLANT, np.full(3000, 1.0), encoder_step=1e-4, noise_std=1e-5, seed=1)
    counts = np.floor(run.q / 1e-4 + 0.5) * 1e-4
    noise = run.q_meas - counts
    assert np.std(noise) == pytest.approx(1e-5, rel=0.05)
    assert abs(np.mean(noise)) < 1e-6
    assert set(run.log_columns()) == {"time_s", "u", "q"}


def test_travel_reports_the_extremes_and_strict_range_refuses_leaving():
    plant = AxisPlant(J=0.204, B=1.27, joint_range=(-0.1, 0.1))
    u = np.full(2000, 1.0)
    run = simulate_axis(plant, u)
    travel = run.travel("shoulder").axis("shoulder")
    assert travel.high == pytest.approx(float(run.q.max())) and not travel.inside
    with pytest.raises(
        SimulationError,
        match=r"the simulated run leaves the joint range: axis \[0, 1\.448\] of \[-0\.1, 0\.1\]",
    ):
        simulate_axis(plant, u, strict_range=True)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"J": 0.0, "B": 1.0}, r"J=0.0 must be a finite number > 0"),
        ({"J": 1.0, "B": -1.0}, r"B=-1.0 must be a finite number > 0"),
        ({"J": 1.0, "B": 1.0, "k": math.inf}, r"k=inf must be a finite number > 0"),
        ({"J": 1.0, "B": 1.0, "Fc": -0.1}, r"Fc=-0.1 must be a finite number >= 0"),
        ({"J": 1.0, "B": 1.0, "Fc": 0.3, "Fs": 0.2}, r"Fs=0.2 must be >= Fc=0.3"),
        ({"J": 1.0, "B": 1.0, "stribeck_velocity": 0.0}, r"stribeck_velocity=0.0 must be"),
        ({"J": 1.0, "B": 1.0, "offset": math.nan}, r"offset=nan must be finite"),
        ({"J": 1.0, "B": 1.0, "joint_range": (1.0, 0.0)}, r"joint_range=\(1.0, 0.0\) must be"),
    ],
)
def test_bad_plant_parameters_are_named(kwargs, message):
    with pytest.raises(DataError, match=message):
        AxisPlant(**kwargs)


def test_bad_loop_gains_are_named():
    with pytest.raises(DataError, match=r"kp=-1.0 must be a finite number >= 0"):
        PositionLoop(kp=-1.0, kd=0.0)
    with pytest.raises(DataError, match=r"derivative_cutoff_hz=0.0 must be"):
        PositionLoop(kp=1.0, kd=0.0, derivative_cutoff_hz=0.0)
    with pytest.raises(DataError, match=r"bandwidth_hz=-5.0 must be"):
        PositionLoop.for_bandwidth(PLANT, -5.0)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"u_test": [1.0]}, r"u_test must be a 1-D series of >= 2 finite samples"),
        ({"q_ref": np.zeros(3)}, r"q_ref must be 10 finite samples, got shape \(3,\)"),
        ({"seeds": ()}, r"seeds is empty"),
        ({"q0": math.nan}, r"q0=nan must be finite"),
        ({"u_limit": 0.0}, r"u_limit=0.0 must be > 0"),
        ({"noise_std": -1.0}, r"noise_std=-1.0 must be a finite number >= 0"),
        ({"fs_hz": 0.0}, r"fs_hz=0.0 must be a finite number > 0"),
    ],
)
def test_bad_run_options_are_named(options, message):
    options = {"u_test": np.zeros(10), **options}
    u = options.pop("u_test")
    with pytest.raises(DataError, match=message):
        simulate_axis_batch(PLANT, u, **options)


def test_a_user_loop_returning_nan_is_named():
    with pytest.raises(DataError, match=r"the user loop returned u=nan at sample 0"):
        simulate_axis(PLANT, np.zeros(5), loop=lambda t, q, r: math.nan)


def test_single_and_batch_only_methods_say_so():
    single = simulate_axis(PLANT, np.zeros(5))
    with pytest.raises(DataError, match=r"run\(index\) applies to a batch"):
        single.run(0)
    with pytest.raises(DataError, match=r"the plant has no joint_range"):
        single.travel()
    batch = simulate_axis_batch(PLANT, np.zeros(5), seeds=(0, 1))
    with pytest.raises(DataError, match=r"log_columns\(\) applies to a single run"):
        batch.log_columns()
