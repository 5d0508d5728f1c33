"""Validation metrics against analytic signals."""

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.evaluation import _metrics as metrics

TS = 1e-3


def _t(n):
    return np.arange(n) * TS


def test_tv_rate_of_square_wave_is_four_amplitude_frequency():
    amplitude, f_hz = 0.7, 50.0
    t = _t(1001)  # 1 s; the half-sample offset puts exactly 100 jumps inside it
    u = amplitude * np.sign(np.sin(2 * np.pi * f_hz * (t + TS / 2)))
    rate = metrics.total_variation_rate(np.vstack([u, 2 * u]), TS)
    np.testing.assert_allclose(rate, [4 * amplitude * f_hz, 8 * amplitude * f_hz], rtol=1e-12)


def test_tv_rate_of_constant_is_zero():
    assert metrics.total_variation_rate(np.full(100, 3.0), TS)[0] == 0.0


@pytest.mark.parametrize("f_hz", [37.0, 120.0])
def test_sign_changes_of_sinusoid_are_twice_its_frequency(f_hz):
    t = _t(2001)
    duration = t[-1]
    u = 2.0 + 0.5 * np.sin(2 * np.pi * f_hz * t + 0.3)  # the offset is removed by the high-pass
    rate = metrics.sign_changes_per_s(u, TS)[0]
    assert abs(rate - 2 * f_hz) <= 1.0 / duration
    raw = metrics.sign_changes_per_s(u - 2.0, TS, highpass_hz=None)[0]
    assert abs(raw - 2 * f_hz) <= 1.0 / duration


def test_sign_changes_ignore_rounding_noise_of_a_constant():
    rng = np.random.default_rng(0)
    u = 1.5 + 1e-9 * rng.standard_normal(1000)
    assert metrics.sign_changes_per_s(u, TS)[0] == 0.0
    assert metrics.sign_changes_per_s(u - 1.5, TS, highpass_hz=None, hysteresis=0.0)[0] > 100


def test_hf_energy_ratio_of_two_tones():
    t = _t(1000)  # 1 s: both tones have whole periods
    a_low, a_high = 1.0, 0.3
    u = 4.0 + a_low * np.sin(2 * np.pi * 10 * t) + a_high * np.cos(2 * np.pi * 100 * t)
    ratio = metrics.hf_energy_ratio(u, 1000.0)[0]
    assert ratio == pytest.approx(a_high**2 / (a_low**2 + a_high**2), rel=1e-9)


def test_hf_energy_ratio_bounds():
    t = _t(1000)
    only_low = np.sin(2 * np.pi * 5 * t)
    only_high = np.sin(2 * np.pi * 200 * t)
    ratios = metrics.hf_energy_ratio(np.vstack([only_low, only_high, np.ones_like(t)]), 1000.0)
    assert ratios[0] < 1e-12
    assert ratios[1] == pytest.approx(1.0, abs=1e-12)
    assert ratios[2] == 0.0


def test_reaching_time_of_exponential():
    t = _t(3000)
    s0, lam, eps = np.array([2.0, -1.0]), np.array([5.0, 12.0]), np.array([0.01, 0.05])
    s = s0[:, None] * np.exp(-lam[:, None] * t)
    times = metrics.reaching_time(s, t, eps)
    exact = np.log(np.abs(s0) / eps) / lam
    for got, want in zip(times, exact, strict=True):
        assert want <= got <= want + TS


def test_reaching_time_counts_the_last_entry_and_none_if_outside_at_end():
    t = _t(100)
    s = np.zeros((3, 100))
    s[0, 40] = 1.0  # excursion: reaches for good at sample 41
    s[1, -1] = 1.0  # ends outside the band
    times = metrics.reaching_time(s, t, [0.5, 0.5, 0.5])
    assert times == [pytest.approx(41 * TS), None, 0.0]


def test_existence_violation_fraction():
    s = np.array(
        [
            2.0 * 0.9 ** np.arange(50),  # monotone decay: never violates
            [3.0, 3.0, 2.0, 2.5, 0.1, 0.2, 0.1, 0.05] * 2 + [0.0] * 34,
            np.full(50, 0.01),  # always inside the band
        ]
    )
    frac = metrics.existence_violation_fraction(s, [0.5, 0.5, 0.5])
    # row 1: outside-band samples (k < n-1) are 3,3,2,2.5 twice -> 8; |s| does not decrease
    # after 3 (->3) and after 2 (->2.5) in each copy -> 4 failures
    np.testing.assert_allclose(frac, [0.0, 4 / 8, 0.0])


def test_sliding_variable():
    e = np.array([[1.0, 2.0], [0.5, 0.0]])
    de = np.array([[0.1, 0.2], [-1.0, 1.0]])
    np.testing.assert_allclose(
        metrics.sliding_variable(e, de, [10.0, 2.0]), [[10.1, 20.2], [0.0, 1.0]]
    )


def test_steady_window_defaults_to_last_30_percent():
    t = _t(1001)
    window = metrics.steady_window(t)
    assert t[window][0] == pytest.approx(0.7)
    assert t[metrics.steady_window(t, steady_window_s=0.1)][0] == pytest.approx(0.9)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: metrics.total_variation_rate(np.ones(10), 0.0), "ts_s=0.0"),
        (lambda: metrics.total_variation_rate(np.array([1.0, np.nan]), TS), "non-finite"),
        (lambda: metrics.sign_changes_per_s(np.ones(10), TS, highpass_hz=600.0), "highpass_hz"),
        (lambda: metrics.hf_energy_ratio(np.ones(10), 1000.0, band_hz=(50, 10)), "band_hz"),
        (lambda: metrics.steady_window(_t(10), steady_window_s=5.0), "steady_window_s=5.0"),
        (lambda: metrics.total_variation_rate(np.ones((2, 2, 2)), TS), "shape"),
    ],
)
def test_bad_arguments_raise_data_error(call, match):
    with pytest.raises(DataError, match=match):
        call()


def test_inputs_are_not_modified():
    u = np.sin(np.arange(200.0))
    before = u.copy()
    metrics.sign_changes_per_s(u, TS)
    metrics.hf_energy_ratio(u, 1000.0)
    np.testing.assert_array_equal(u, before)


def test_end_effector_error_of_known_joint_offsets():
    from smcid.smc_design.plant._kinematics import forward_kinematics
    from smcid.smc_design.plant._params import load_scara_params

    params = load_scara_params()
    qd = np.tile(np.array([[0.3], [1.1], [0.1], [0.2]]), (1, 3))
    q = qd.copy()
    q[2, 0] += 1e-3  # quill: 1 mm straight down
    q[0, 1] += 0.01  # shoulder: an arc of radius |p| about the base
    q[3, 2] += 0.5  # tool rotation: no position change
    error = metrics.end_effector_error_m(params, q, qd)
    pose = forward_kinematics(params, qd[:, 0])
    radius = np.hypot(pose.x_m, pose.y_m)
    np.testing.assert_allclose(error, [1e-3, 2 * radius * np.sin(0.005), 0.0], atol=1e-15)


def test_run_metrics_of_a_synthetic_run(run_keys):
    from types import SimpleNamespace

    from smcid.smc_design.plant._params import load_scara_params

    n = 2001
    t = _t(n)
    qd = np.tile(np.array([[0.3], [1.1], [0.1], [0.2]]), (1, n))
    q = qd.copy()
    q[2] += 2e-3  # constant 2 mm quill error
    u = np.zeros((4, n))
    u[0] = 0.5 * np.sign(np.sin(2 * np.pi * 100 * (t + TS / 2)))  # 100 Hz square wave
    run = SimpleNamespace(t_s=t, q=q, dq=np.zeros((4, n)), u=u, qd=qd, dqd=np.zeros((4, n)))
    got = metrics.run_metrics(run, params=load_scara_params(), steady_window_s=1.0)
    assert got.ee_max_error_mm == pytest.approx(2.0)
    assert got.ee_rms_error_mm == pytest.approx(2.0)
    np.testing.assert_allclose(got.max_error, [0, 0, 2e-3, 0], atol=1e-15)
    assert got.tv_rate[0] == pytest.approx(4 * 0.5 * 100)
    assert got.tv_rate[1:] == (0.0, 0.0, 0.0)
    assert got.hf_energy_ratio[0] > 0.99
    assert got.reaching_time_s == (None,) * 4  # no gains: no sliding variable
    d = got.to_dict()
    assert list(d) == run_keys[3:]  # the metric keys of a validation.json run
    assert all(isinstance(v, list) and len(v) == 4 for k, v in d.items() if not k.startswith("ee"))
