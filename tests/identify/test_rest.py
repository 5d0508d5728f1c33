"""A sticking axis: a closed-loop hold, a zero-mean test signal, stiction.

Either the result is within 2 % or it fails the quality check with a warning naming the cause
and the remedy; it never passes with B more than 5 % off.
"""

import numpy as np
import pytest

from smcid.identify._estimate import identify_axis
from smcid.identify._logs import AxisLog
from smcid.identify._quality import quality_failures
from smcid.identify._rest import rest_share
from smcid.sigcomp._signals import oatsp
from smcid.smc_design.plant._axis import AxisPlant, PositionLoop, simulate_axis

FS = 1000.0
PLANT = AxisPlant(J=0.204, B=1.27, Fc=0.3, Fs=0.4, offset=0.05)
LOOP = PositionLoop.for_bandwidth(PLANT, 5.0, derivative_cutoff_hz=200.0)


def _log(u, q):
    return AxisLog(
        name="axis1", u=u, y=q, output_kind="position", linear=False, input_unit="V",
        fs_hz=FS, t0_s=0.0, warnings=(), jitter=0.0,
    )  # fmt: skip


def _hold(signal, *, plant=PLANT, seed=0, q_ref=None):
    run = simulate_axis(
        plant, signal.waveform(), loop=LOOP, q_ref=q_ref, encoder_step=1e-5, noise_std=1e-5,
        seed=seed,
    )  # fmt: skip
    return run, _log(run.u, run.q_meas)


def _verdict(model):
    failures = quality_failures(model)
    return failures, 100.0 * (model.B / PLANT.B - 1.0)


STUCK_CASES = [
    (kind, amplitude, seed, with_signal)
    for kind in ("oatsp", "long-oatsp")
    for amplitude in (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
    for seed in (0, 1)
    for with_signal in (False, True)
]


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "amplitude", "seed", "with_signal"), STUCK_CASES)
def test_a_sticking_hold_is_within_2_percent_or_fails_the_quality_check(
    kind, amplitude, seed, with_signal
):
    stretch = 2000 if kind == "long-oatsp" else None
    signal = oatsp(4096, stretch, amplitude=amplitude, periods=4, warmup=1)
    run, log = _hold(signal, seed=seed)
    assert run.rest_share > 0.0  # it does stick
    try:
        model = identify_axis(log, excitation=signal if with_signal else None)
    except Exception as exc:  # refusing is fine: an error is never a wrong result
        assert "excitation" in str(exc) or "first-order" in str(exc)
        return
    failures, b_error = _verdict(model)
    if failures:
        # The rest check, or the IDIM sensitivity check (the rows near zero velocity move B).
        assert any("the axis sticks" in f or "sensitivity check failed" in f for f in failures)
    else:
        assert abs(b_error) <= 2.0, (b_error, model.diagnostics.get("rest_check"))


def test_the_issue_hold_fails_with_the_cause_and_the_remedy():
    signal = oatsp(4096, amplitude=1.0, periods=4, warmup=1)
    run, log = _hold(signal)
    model = identify_axis(log)
    failures, b_error = _verdict(model)
    assert abs(b_error) > 5.0  # friction absorbed into B
    assert any("the axis sticks" in f for f in failures)
    warning = model.warnings[-1]
    rest = model.diagnostics["rest_check"]
    assert f"at rest in {100 * rest['rest_share']:.0f} % of the log" in warning
    assert "friction rather than inertia and damping shapes its motion" in warning
    assert "Coulomb level" in warning and "RMS drive force" in warning
    assert "smcid excite --protocol reciprocating" in warning
    assert rest["failed"] and rest["excluded_share"] > 0.8
    assert rest["rest_share"] == pytest.approx(run.rest_share, abs=0.35)


def test_a_log_of_moves_with_dwells_passes():
    """Dwells rest too, but a log of moves is not friction-dominated: IDIM is right there."""
    t = np.arange(1000) / FS
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    q_ref = np.tile(np.concatenate([s, np.ones(500), 1 - s, np.zeros(500)]), 6)
    run = simulate_axis(
        PLANT, np.zeros_like(q_ref), loop=LOOP, q_ref=q_ref, encoder_step=1e-5, noise_std=1e-5
    )
    model = identify_axis(_log(run.u, run.q_meas))
    rest = model.diagnostics["rest_check"]
    assert rest["rest_share"] > 0.2 and not rest["failed"]
    # The IDIM sensitivity check may still fail: putting the dwells' rows back moves B, as the
    # friction model does not hold at rest (the rows it leaves out).
    failures = quality_failures(model)
    assert all("sensitivity check failed (zero_velocity" in f for f in failures), failures
    assert model.B == pytest.approx(PLANT.B, rel=0.01)


def test_without_friction_a_log_mostly_at_rest_fails():
    signal = oatsp(4096, amplitude=1.0, periods=4, warmup=1)
    _, log = _hold(signal)
    model = identify_axis(log, friction=False)
    rest = model.diagnostics["rest_check"]
    assert rest["excluded_share"] is None and rest["failed"]
    assert any("the axis sticks" in f for f in quality_failures(model))


def test_rest_share_counts_windows_that_do_not_move():
    q = np.concatenate([np.zeros(1000), np.linspace(0.0, 1.0, 1000)])
    share, resolution, window = rest_share(_log(np.zeros(2000), q))
    assert window == 20
    assert share == pytest.approx(0.5, abs=0.02)
    assert resolution > 0.0
    quantized = np.round(q / 1e-3) * 1e-3  # a noise-free encoder rests on one count
    assert rest_share(_log(np.zeros(2000), quantized))[0] == pytest.approx(0.5, abs=0.02)


def _reference_rest_share(q, window):
    """The measurement as the module notes define it, written plainly over the whole log."""
    blocks = (q.size - 2) // window
    if blocks < 1:  # too short to measure: nothing at rest
        return 0.0, 0.0
    d2 = np.diff(q, 2)[: blocks * window].reshape(blocks, window)
    sigma = np.quantile(np.sqrt(np.mean(d2 * d2, axis=1)), 0.2) / np.sqrt(6.0)
    steps = np.abs(np.diff(q))
    count = steps[steps > 0].min() if np.any(steps > 0) else 0.0
    resolution = max(6.0 * sigma, count)
    windows = np.lib.stride_tricks.sliding_window_view(q, window + 1)[:: max(window // 2, 1)]
    spread = windows.max(axis=1) - windows.min(axis=1)
    return float(np.mean(spread <= resolution)), float(resolution)


@pytest.mark.parametrize("fs_hz", [100.0, 150.0, 350.0, 1000.0, 1050.0])
@pytest.mark.parametrize("n", [4, 23, 1001, 40_001, 123_457])
def test_the_chunked_rest_measurement_equals_the_plain_one(fs_hz, n):
    """Chunk edges, odd and even windows, short logs, dwells: the same share and resolution."""
    rng = np.random.default_rng(n + int(fs_hz))
    q = np.round(np.cumsum(rng.standard_normal(n)) * 3.0) / 3.0
    q[: n // 3] = q[0]  # a dwell
    log = AxisLog(
        name="a", u=np.ones(n), y=q, output_kind="position", linear=False, input_unit="V",
        fs_hz=fs_hz, t0_s=0.0, warnings=(), jitter=0.0,
    )  # fmt: skip
    share, resolution, window = rest_share(log)
    expected_share, expected_resolution = _reference_rest_share(q, window)
    assert share == expected_share
    assert resolution == pytest.approx(expected_resolution, rel=1e-12)


def test_the_quality_check_reuses_the_fits_rest_measurement(monkeypatch):
    """A frictionless axis held by its loop and dithered by a test signal is near zero
    velocity in most rows, so the fit falls back to every row, which measures the rest share;
    the quality check takes that measurement, not a second one."""
    import smcid.identify._idim
    import smcid.identify._rest

    plant = AxisPlant(J=0.204, B=1.27, Fc=0.0, Fs=0.0, offset=0.0)
    signal = oatsp(4096, amplitude=1.0, periods=4, warmup=1)
    run = simulate_axis(plant, signal.waveform(), loop=LOOP, encoder_step=1e-5, noise_std=1e-5)
    calls = []
    real = smcid.identify._rest.rest_share

    def counted(log):
        calls.append(log.name)
        return real(log)

    monkeypatch.setattr(smcid.identify._rest, "rest_share", counted)
    monkeypatch.setattr(smcid.identify._idim, "rest_share", counted)
    model = identify_axis(_log(run.u, run.q_meas), method="idim")
    assert "every row is used" in " ".join(model.warnings)  # the fallback ran
    assert calls == ["axis1"]
    assert model.diagnostics["rest_check"]["rest_share"] == pytest.approx(
        real(_log(run.u, run.q_meas))[0]
    )
