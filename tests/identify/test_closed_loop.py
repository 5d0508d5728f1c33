"""Identification from a closed-loop log of the reciprocating protocol, on a stick-slip axis.

The plant is a light rotary axis (J = 0.204, B = 1.27, Coulomb 0.3 with breakaway 0.4, offset
0.05) under a 5 Hz PD position loop; the encoder has a 1e-5 rad step, and the white noise is set
for a 40 dB output SNR (1 % of the RMS of the position the test signal moves).
"""

import dataclasses

import numpy as np
import pytest

from smcid._common.errors import DataError, InsufficientExcitationError
from smcid.identify._closed_loop import identify_closed_loop, measure_closed_loop
from smcid.identify._estimate import identify_axis
from smcid.identify._logs import AxisLog
from smcid.identify._quality import quality_failures
from smcid.sigcomp._protocol import off_grid_speed, reciprocating
from smcid.smc_design.plant._axis import AxisPlant, PositionLoop, simulate_axis, simulate_axis_batch

FS = 1000.0
STEP = 1e-5
PLANT = AxisPlant(J=0.204, B=1.27, Fc=0.3, Fs=0.4, offset=0.05, joint_range=(-1.0, 2.0))
LOOP = PositionLoop.for_bandwidth(PLANT, 5.0, derivative_cutoff_hz=200.0)
SEEDS = 20


def _log(u, q, *, kind="position"):
    return AxisLog(
        name="axis1", u=np.asarray(u, dtype=float), y=np.asarray(q, dtype=float),
        output_kind=kind, linear=False, input_unit="V", fs_hz=FS, t0_s=0.0, warnings=(),
        jitter=0.0,
    )  # fmt: skip


def _protocol(*, stroke=1.0, amplitude=1.5, periods=24, n_samples=1024):
    speed = off_grid_speed(0.25, STEP, FS)
    return reciprocating(stroke, speed, n_samples=n_samples, amplitude=amplitude, periods=periods)


def _run(protocol, **options):
    q_ref, dq_ref = protocol.reference()
    return simulate_axis(
        PLANT, protocol.waveform(), loop=LOOP, q_ref=q_ref, dq_ref=dq_ref, **options
    )


def _noise_for_40db(protocol):
    """1 % of the RMS of the position the test signal moves (noise-free runs with and without)."""
    with_signal = _run(protocol)
    q_ref, dq_ref = protocol.reference()
    without = simulate_axis(
        PLANT, np.zeros(protocol.total_samples), loop=LOOP, q_ref=q_ref, dq_ref=dq_ref
    )
    moved = (with_signal.q - without.q)[protocol.in_window()]
    return 0.01 * float(np.sqrt(np.mean(moved**2)))


@pytest.fixture(scope="module")
def protocol():
    return _protocol()


@pytest.fixture(scope="module")
def clean(protocol):
    run = _run(protocol)
    return run, identify_closed_loop(_log(run.u, run.q), protocol)


def test_noise_free_log_gives_the_exact_parameters_despite_stiction(clean):
    run, result = clean
    assert run.rest_share > 0.0  # the axis sticks at the stroke ends
    assert result.J == pytest.approx(PLANT.J, rel=1e-5)
    assert result.B == pytest.approx(PLANT.B, rel=1e-5)
    assert result.Fc == pytest.approx(PLANT.Fc, rel=1e-4)
    assert result.offset == pytest.approx(PLANT.offset, abs=1e-5)
    assert len(result.used_periods) == 24 and result.warnings == ()
    assert result.fit_percent > 99.9


def test_the_periods_keep_one_velocity_sign_and_say_so(clean, protocol):
    run, result = clean
    for check in result.periods:
        v = run.v[check.start : check.start + protocol.n_samples]
        assert np.all(check.direction * v > 0.0)
        assert check.used and 0.0 < check.min_speed_share < 1.0
    swing = result.velocity_swing
    diagnostics = result.diagnostics()
    assert diagnostics["amplitude_scale_for_half_swing"] == pytest.approx(0.5 / swing)
    assert [p["used"] for p in diagnostics["periods"]] == [True] * 24
    forces = {f["direction"]: f["force"] for f in diagnostics["direction_forces"]}
    assert forces[1] == pytest.approx(PLANT.Fc + PLANT.offset, rel=1e-4)
    assert forces[-1] == pytest.approx(-PLANT.Fc + PLANT.offset, rel=1e-4)


@pytest.fixture(scope="module")
def seeded(protocol):
    """The protocol over 20 seeds: 40 dB SNR, a 1e-5 rad encoder, each starting within a count."""
    sigma = _noise_for_40db(protocol)
    q_ref, dq_ref = protocol.reference()
    starts = np.random.default_rng(100).uniform(0.0, STEP, SEEDS)
    runs = simulate_axis_batch(
        PLANT, protocol.waveform(), loop=LOOP, q_ref=q_ref, dq_ref=dq_ref, q0=starts,
        encoder_step=STEP, noise_std=sigma, seeds=range(SEEDS),
    )  # fmt: skip
    fits = [
        identify_closed_loop(_log(r.u, r.q_meas), protocol) for r in map(runs.run, range(SEEDS))
    ]
    return runs, fits, sigma


def test_every_seeded_run_stays_inside_the_joint_range(seeded):
    runs, _, sigma = seeded
    assert runs.travel().inside
    assert sigma > 0.0
    assert np.all(runs.rest_share > 0.0)  # stiction holds it at the stroke ends


def test_j_and_b_within_half_a_percent_fc_3_percent_offset_001_at_40_db(seeded):
    _, fits, _ = seeded
    for fit in fits:
        assert fit.J == pytest.approx(PLANT.J, rel=0.005)
        assert fit.B == pytest.approx(PLANT.B, rel=0.005)
        assert fit.Fc == pytest.approx(PLANT.Fc, rel=0.03)
        assert fit.offset == pytest.approx(PLANT.offset, abs=0.01)
        assert len(fit.used_periods) == 24


@pytest.mark.parametrize("key", ["J", "B", "Fc", "offset"])
def test_95_percent_intervals_contain_the_truth_in_90_percent_of_seeds(seeded, key):
    _, fits, _ = seeded
    truth = {"J": PLANT.J, "B": PLANT.B, "Fc": PLANT.Fc, "offset": PLANT.offset}[key]
    inside = [abs(getattr(f, key) - truth) <= 1.96 * getattr(f, f"{key}_stderr") for f in fits]
    assert np.mean(inside) >= 0.9


def test_a_velocity_log_and_idle_samples_before_the_protocol(protocol):
    run = _run(protocol)
    lead = 1234
    u = np.concatenate([np.zeros(lead), run.u])
    v = np.concatenate([np.zeros(lead), run.v])
    result = identify_closed_loop(_log(u, v, kind="velocity"), protocol)
    assert result.start == lead
    assert result.J == pytest.approx(PLANT.J, rel=1e-5)
    assert result.B == pytest.approx(PLANT.B, rel=1e-5)
    assert result.Fc == pytest.approx(PLANT.Fc, rel=1e-4)


def test_periods_where_the_velocity_reverses_are_dropped_and_named():
    # The swing of the response to an up-sweep is larger below the mean velocity than above:
    # at this amplitude the downward strokes reverse, the upward ones do not.
    protocol = _protocol(amplitude=6.0)
    run = _run(protocol)
    result = identify_closed_loop(_log(run.u, run.q), protocol)
    dropped = [p for p in result.periods if not p.used]
    assert {p.direction for p in dropped} == {-1} and len(dropped) == 12
    for p in dropped:
        v = run.v[p.start : p.start + protocol.n_samples]
        assert np.any(p.direction * v <= 0.0)  # it really reversed or rested there
    assert (
        "12 of 24 periods dropped: the velocity reversed, rested or fell below 5 % of the "
        "speed in them (stroke 1 " in (result.warnings[0])
    )
    assert "only one stroke direction kept one velocity sign" in result.warnings[-1]
    # the linear response is still exact; Fc and offset act as one constant force
    assert result.B == pytest.approx(PLANT.B, rel=1e-5)
    assert result.Fc == pytest.approx(PLANT.Fc + PLANT.offset, rel=1e-4)
    assert result.offset == 0.0 and result.offset_stderr is None


def test_a_test_signal_that_reverses_every_period_is_insufficient():
    protocol = _protocol(amplitude=40.0)
    run = _run(protocol)
    with pytest.raises(InsufficientExcitationError, match=r"0 of 24 periods, in 0 stroke\(s\), "
                       r"kept one velocity sign .* lower the amplitude \(40\)"):  # fmt: skip
        identify_closed_loop(_log(run.u, run.q), protocol)


def test_a_log_shorter_than_the_protocol_is_insufficient(protocol, clean):
    run, _ = clean
    with pytest.raises(InsufficientExcitationError, match=r"the log has 1000 samples but the "
                       rf"protocol needs total_samples = {protocol.total_samples}"):  # fmt: skip
        identify_closed_loop(_log(run.u[:1000], run.q[:1000]), protocol)


def test_a_log_at_another_rate_is_refused(protocol, clean):
    run, _ = clean
    log = dataclasses.replace(_log(run.u, run.q), fs_hz=500.0)
    with pytest.raises(DataError, match=r"log sampled at 500 Hz but the protocol at fs_hz=1000"):
        identify_closed_loop(log, protocol)


def test_identify_axis_takes_the_closed_loop_path_for_a_protocol(protocol, clean):
    run, result = clean
    model = identify_axis(_log(run.u, run.q), excitation=protocol, gain=1.0)
    assert model.method == "sigcomp"
    assert "reciprocating protocol found at sample 0" in model.method_reason
    assert "24 of 24 periods in 8 strokes" in model.method_reason
    assert model.diagnostics["estimator"] == "closed_loop_compression"
    assert model.J == result.J and model.offset == result.offset
    assert quality_failures(model) == []


def test_idim_on_a_protocol_log_passes_the_rest_check(protocol, clean):
    run, _ = clean
    model = identify_axis(_log(run.u, run.q), excitation=protocol, method="idim")
    assert model.method == "idim"
    assert not model.diagnostics["rest_check"]["failed"]


def test_the_indirect_response_is_the_plant_not_the_loop(protocol, clean):
    run, _ = clean
    from smcid.identify._fit import zoh_response

    measured = measure_closed_loop(_log(run.u, run.q), protocol)
    f, g, std = measured.bins()
    plant = zoh_response(f, J=PLANT.J, B=PLANT.B, fs_hz=FS, kind="position-difference")
    low = f < 250.0  # near Nyquist the response is tiny and the leakage of the ramps shows
    np.testing.assert_allclose(g[low], plant[low], rtol=1e-5)
    np.testing.assert_allclose(g, plant, rtol=2e-4)
    assert np.all(np.isfinite(std))


@pytest.mark.parametrize(("dip", "used"), [(0.02, False), (0.045, False), (0.08, True)])
def test_a_period_whose_speed_comes_within_5_percent_of_zero_is_dropped(protocol, dip, used):
    """The check on a constructed position: every stroke at the protocol's speed, one dip per
    period to ``dip`` times the speed (never reversing). Friction is one constant force only
    while the velocity keeps clear of zero, so a dip below 5 % of the speed drops the
    period (a dip to 4.5 % does); one at 8 % keeps it."""
    from smcid.identify._closed_loop import MIN_SPEED_SHARE, check_periods

    assert MIN_SPEED_SHARE == 0.05
    n, fs = protocol.n_samples, protocol.fs_hz
    speed = np.full(protocol.total_samples + 1, protocol.speed / fs)  # advance per sample
    for window in protocol.windows:
        for index in range(window.periods):
            speed[window.period_start(index, n) + n // 2] *= dip
        speed[window.start : window.start + window.periods * n] *= window.direction
    q = np.concatenate([[0.0], np.cumsum(speed)])
    checks = check_periods(q, protocol, 0, 1)
    assert {c.used for c in checks} == {used}
    assert all(c.min_speed_share == pytest.approx(dip) for c in checks)
