"""IDIM-LS on simulated closed-loop and open-loop logs with known truth (smcid.identify._idim)."""

import dataclasses

import numpy as np
import pytest
from scipy import signal

from smcid._common.errors import DataError, InsufficientExcitationError
from smcid.identify._idim import identify_idim


def _band_limited(rng, cutoff_hz, n):
    """``n`` samples of white noise low-passed (zero phase) at ``cutoff_hz`` Hz, at 1 kHz."""
    sos = signal.butter(4, cutoff_hz, fs=1000.0, output="sos")
    return signal.sosfiltfilt(sos, rng.standard_normal(n))


@pytest.fixture(scope="module")
def closed_loop(sim):
    return sim.closed_loop_log(seed=3)


def test_closed_loop_position_log_recovers_all_parameters(sim, closed_loop):
    log = closed_loop
    truth = log.truth
    result = identify_idim(sim.axis_log(log.u, log.q, "position"))
    assert result.J == pytest.approx(truth["J"], rel=0.01)
    assert result.B == pytest.approx(truth["B"], rel=0.02)
    assert result.Fc == pytest.approx(truth["Fc"], rel=0.03)
    assert result.offset == pytest.approx(truth["offset"], rel=0.05)
    assert result.excluded_rows > 0
    assert result.condition_number < 100
    assert any("closed-loop" in w for w in result.warnings)


def test_standard_errors_are_consistent_with_the_errors(sim, closed_loop):
    result = identify_idim(sim.axis_log(closed_loop.u, closed_loop.q, "position"))
    for key in ("J", "B", "Fc"):
        err = abs(getattr(result, key) - closed_loop.truth[key])
        # the residual is coloured by the filters, so allow a generous factor on 1 sigma
        assert err < 10 * getattr(result, f"{key}_stderr")


def test_gain_scales_parameters_to_physical_units(sim, closed_loop):
    per_unit = identify_idim(sim.axis_log(closed_loop.u, closed_loop.q, "position"))
    physical = identify_idim(sim.axis_log(closed_loop.u, closed_loop.q, "position"), k=2.5)
    assert physical.J == pytest.approx(2.5 * per_unit.J, rel=1e-12)
    assert physical.Fc == pytest.approx(2.5 * per_unit.Fc, rel=1e-12)


def test_asymmetric_friction_fit_matches_symmetric_truth(sim, closed_loop):
    result = identify_idim(sim.axis_log(closed_loop.u, closed_loop.q, "position"), asymmetric=True)
    asym = result.asymmetric
    truth = closed_loop.truth
    assert asym["Fv_pos"] == pytest.approx(truth["B"], rel=0.05)
    assert asym["Fv_neg"] == pytest.approx(truth["B"], rel=0.05)
    assert asym["C_pos"] == pytest.approx(truth["Fc"] + truth["offset"], rel=0.05)
    assert asym["C_neg"] == pytest.approx(truth["offset"] - truth["Fc"], rel=0.05)


def test_open_loop_velocity_log_without_friction(sim):
    rng = np.random.default_rng(5)
    u = _band_limited(rng, 30.0, 8000)
    v = sim.zoh_velocity(u, J=0.05, B=0.8)
    result = identify_idim(sim.axis_log(u, v, "velocity"), friction=False)
    assert result.J == pytest.approx(0.05, rel=1e-3)
    assert result.B == pytest.approx(0.8, rel=1e-3)
    assert result.Fc == 0.0 and result.Fc_stderr is None


def test_half_sample_hold_is_accounted_for(sim):
    """Without the centred input, J would be biased by +B Ts / 2 (here +4 %)."""
    rng = np.random.default_rng(6)
    u = _band_limited(rng, 20.0, 8000)
    q = sim.zoh_position(u, J=0.01, B=0.8)
    result = identify_idim(sim.axis_log(u, q, "position"), friction=False)
    assert result.J == pytest.approx(0.01, rel=2e-3)


def test_reversals_are_seen_without_a_zero_velocity_band(sim, closed_loop):
    """zero_velocity=0 keeps every row; the reversals still make Fc and offset separable."""
    log = sim.axis_log(closed_loop.u, closed_loop.q, "position")
    result = identify_idim(log, zero_velocity=0.0)
    assert result.excluded_rows < 10 < result.n_rows
    assert result.offset_stderr is not None and result.Fc_stderr is not None
    assert not any("one sign" in w for w in result.warnings)


@pytest.mark.parametrize("run", [1, 3, 400])
def test_sign_column_is_the_parallel_filter_of_sign_whatever_its_chatter(run):
    """A velocity chattering every sample (an axis at rest) goes through the FFT bank, a slow
    one through its changes; both give the FIR of sign(q') at the rows."""
    from smcid.identify._filterbank import FilterBank, lowpass_taps
    from smcid.identify._idim_rows import coulomb_column

    rng = np.random.default_rng(15)
    taps, nd, n = lowpass_taps(121, 0.05), 8, 40_000
    sign = np.repeat(rng.choice([-1.0, 1.0], size=n // run + 1), run)[:n]
    rows = np.arange(20, (n - 200) // nd)
    bank = FilterBank.for_filters(nd, overlap=taps.size)
    expected = [np.dot(taps[::-1], sign[r * nd - 60 : r * nd + 61]) for r in rows]
    got = coulomb_column(sign, taps, rows, nd, bank)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_invalid_cutoff_is_rejected(sim, closed_loop):
    with pytest.raises(DataError, match=r"cutoff_hz=600.0 must be in \(0, fs/2 = 500\) Hz"):
        identify_idim(sim.axis_log(closed_loop.u, closed_loop.q, "position"), cutoff_hz=600.0)


def test_too_short_log_is_insufficient(sim, closed_loop):
    with pytest.raises(InsufficientExcitationError, match="usable rows"):
        identify_idim(sim.axis_log(closed_loop.u[:300], closed_loop.q[:300], "position"))


def test_input_delay_is_found(sim):
    rng = np.random.default_rng(7)
    u = _band_limited(rng, 20.0, 8000)
    applied = np.concatenate([np.zeros(2), u[:-2]])  # the drive acts two samples late
    q = sim.zoh_position(applied, J=0.01, B=0.8)
    result = identify_idim(sim.axis_log(u, q, "position"), friction=False, max_delay_samples=4)
    assert result.delay_s == pytest.approx(0.002)
    assert result.J == pytest.approx(0.01, rel=2e-3)
    assert result.B == pytest.approx(0.8, rel=2e-3)


def test_one_sign_velocity_reports_the_constant_force_as_coulomb(sim):
    rng = np.random.default_rng(8)
    drive = 2.0 + _band_limited(rng, 10.0, 10000)
    axis = sim.FrictionAxis(J=0.01, B=0.1, Fc=0.3, offset=0.0)
    q, _ = axis.run(drive)
    result = identify_idim(sim.axis_log(drive, q, "position"))
    assert result.Fc == pytest.approx(0.3, rel=0.02)
    assert result.offset == 0.0 and result.offset_stderr is None
    assert result.J == pytest.approx(0.01, rel=0.01)
    assert any("one sign" in w for w in result.warnings)


def test_zero_velocity_rows_match_the_window_definition():
    """Row j is near zero when |v| <= threshold anywhere in samples j nd - w .. j nd + w."""
    from smcid.identify._idim_rows import near_zero_rows

    rng = np.random.default_rng(11)
    for _ in range(500):
        n, nd, w = int(rng.integers(1, 400)), int(rng.integers(1, 12)), int(rng.integers(0, 50))
        v = rng.standard_normal(n)
        threshold = float(rng.uniform(0.0, 0.2))
        near = np.abs(v) <= threshold
        expected = [near[max(c - w, 0) : c + w + 1].any() for c in range(0, n, nd)]
        np.testing.assert_array_equal(near_zero_rows(v, threshold, w, nd), expected)


def test_axes_identified_in_threads_equal_one_at_a_time(sim):
    from smcid.identify._estimate import identify_axis, identify_logs

    rng = np.random.default_rng(10)
    logs = []
    for i, (J, B) in enumerate([(0.01, 0.8), (0.02, 0.3), (0.005, 0.1), (0.05, 1.0)]):
        u = _band_limited(rng, 20.0, 20_000)
        log = sim.axis_log(u, sim.zoh_position(u, J=J, B=B), "position")
        logs.append(dataclasses.replace(log, name=f"axis{i + 1}"))
    together = identify_logs(logs, method="idim", friction=False).to_dict()
    alone = [identify_axis(log, method="idim", friction=False).to_dict() for log in logs]
    assert together["axes"] == alone
