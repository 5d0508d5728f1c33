"""The two-mass simulator (smcid.identify._twomass_sim) against exact truth."""

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify._friction import FrictionCurve
from smcid.identify._twomass import two_mass_response
from smcid.identify._twomass_sim import TwoMassAxis, simulate_two_mass
from smcid.sigcomp._signals import oatsp

FS = 1000.0
LINEAR = TwoMassAxis.from_modal(
    J=0.02, f_ar_hz=30.0, f_r_hz=60.0, zeta=0.05, friction=FrictionCurve.coulomb(B=0.1, Fc=0.0)
)


def test_a_linear_axis_is_exact_at_the_samples():
    """The compressed (circular) response of a periodic run equals the ZOH-exact model."""
    sig = oatsp(1024, 256, fs_hz=FS, periods=1, warmup=8)
    run = simulate_two_mass(LINEAR, sig.waveform(), fs_hz=FS)
    n = sig.n_samples
    modal = LINEAR.modal()
    f = np.fft.rfftfreq(n, 1 / FS)[1:-1]
    u = np.fft.rfft(sig.period)[1:-1]
    for series, kind in ((run.v_motor[0], "velocity"), (run.q_motor[0], "position-difference")):
        y = series if kind == "velocity" else np.diff(series, prepend=0.0) * FS
        last = np.fft.rfft(y[-n:])[1:-1]
        expected = two_mass_response(f, modal, fs_hz=FS, kind=kind) * u
        np.testing.assert_allclose(last, expected, rtol=1e-6, atol=1e-9 * np.abs(expected).max())


def test_energy_is_conserved_without_damping_or_input():
    axis = TwoMassAxis(0.01, 0.03, 800.0, 0.0, FrictionCurve.coulomb(B=0.0, Fc=0.0))
    u = np.zeros(3000)
    u[:5] = 1.0
    run = simulate_two_mass(axis, u, fs_hz=FS)
    vm, vl, qm, ql = run.v_motor[0], run.v_load[0], run.q_motor[0], run.q_load[0]
    energy = 0.5 * (0.01 * vm**2 + 0.03 * vl**2 + 800.0 * (qm - ql) ** 2)
    assert energy[10] > 0
    np.testing.assert_allclose(energy[10:], energy[10], rtol=1e-9)


def test_a_motor_held_by_stiction_stays_exactly_at_rest():
    friction = FrictionCurve(Fc_pos=0.3, Fc_neg=0.3, Fv_pos=0.1, Fv_neg=0.1, Fs_pos=0.5, Fs_neg=0.5,
                             vs=0.05)  # fmt: skip
    axis = TwoMassAxis.from_modal(J=0.02, f_ar_hz=30.0, f_r_hz=60.0, zeta=0.05, friction=friction)
    held = simulate_two_mass(axis, np.full(500, 0.45), fs_hz=FS)
    assert np.all(held.v_motor == 0.0) and np.all(held.q_load == 0.0)
    moving = simulate_two_mass(axis, np.full(500, 0.55), fs_hz=FS)
    assert moving.v_motor[0, -1] > 0.0 and moving.q_load[0, -1] > 0.0


def test_friction_timing_converges_with_the_substeps():
    friction = FrictionCurve(Fc_pos=0.2, Fc_neg=0.25, Fv_pos=0.1, Fv_neg=0.12, Fs_pos=0.3,
                             Fs_neg=0.35, vs=0.05)  # fmt: skip
    axis = TwoMassAxis.from_modal(J=0.02, f_ar_hz=30.0, f_r_hz=60.0, zeta=0.05, friction=friction)
    t = np.arange(2000) / FS
    u = 0.6 * np.sin(2 * np.pi * 1.5 * t)
    q = {s: simulate_two_mass(axis, u, fs_hz=FS, substeps=s).q_motor[0] for s in (10, 20, 40, 80)}
    coarse, medium, fine = (np.max(np.abs(q[a] - q[b])) for a, b in ((10, 20), (20, 40), (40, 80)))
    assert fine < medium < coarse  # O(h): each halving about halves the change
    assert fine < 0.7 * medium and fine < 1e-3 * np.ptp(q[80])


def test_a_pd_loop_on_the_motor_encoder_holds_the_reference():
    friction = FrictionCurve.coulomb(B=0.1, Fc=0.2)
    axis = TwoMassAxis.from_modal(J=0.02, f_ar_hz=30.0, f_r_hz=60.0, zeta=0.05, friction=friction)
    n = 3000
    q_ref = np.where(np.arange(n) > 100, 0.2, 0.0)
    runs = simulate_two_mass(
        axis, np.zeros(n), fs_hz=FS, kp=20.0, kd=0.5, derivative_cutoff_hz=200.0, q_ref=q_ref,
        encoder_step=1e-5, noise_std=1e-5, seeds=(1, 2),
    )  # fmt: skip
    assert runs.q_meas.shape == (2, n)
    # Coulomb friction leaves at most Fc / kp of steady-state error; the load follows the motor.
    assert np.all(np.abs(runs.q_motor[:, -1] - 0.2) <= 0.2 / 20.0 + 1e-4)
    assert np.all(np.abs(runs.q_load[:, -1] - runs.q_motor[:, -1]) < 1e-3)
    assert not np.array_equal(runs.q_meas[0], runs.q_meas[1])  # one noise draw per seed


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"u_test": np.zeros((2, 3))}, r"u_test must be a non-empty 1-D series, got shape \(2, 3"),
        ({"q_ref": np.zeros(4)}, r"q_ref has shape \(4,\), u_test \(10,\): give one per sample"),
        ({"kp": -1.0}, r"kp=-1.0 must be a finite number >= 0"),
        ({"noise_std": float("nan")}, r"noise_std=nan must be a finite number >= 0"),
        ({"substeps": 0}, r"substeps=0 must be an integer >= 1"),
        ({"fs_hz": 0.0}, r"fs_hz=0.0 must be > 0"),
    ],
)
def test_bad_options_are_named(options, message):
    options = {"u_test": np.zeros(10), **options}
    with pytest.raises(DataError, match=message):
        simulate_two_mass(LINEAR, options.pop("u_test"), **options)


def test_a_bad_axis_is_named():
    with pytest.raises(DataError, match=r"two-mass J_load=0.0 must be a finite number > 0"):
        TwoMassAxis(0.01, 0.0, 100.0, 0.1, FrictionCurve.coulomb(B=0.1, Fc=0.0))
    with pytest.raises(DataError, match=r"need 0 < f_ar < f_r"):
        TwoMassAxis.from_modal(J=0.02, f_ar_hz=60.0, f_r_hz=30.0, zeta=0.05,
                               friction=FrictionCurve.coulomb(B=0.1, Fc=0.0))  # fmt: skip
