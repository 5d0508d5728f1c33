"""The reciprocating protocol: the reference, the windows inside the strokes, signal.json."""

import json

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.sigcomp._protocol import (
    MIN_STROKES,
    ReciprocatingProtocol,
    amplitude_for_speed,
    load_excitation,
    off_grid_speed,
    pd_peak_velocity_gain,
    protocol_to_csv,
    protocol_to_json,
    reciprocating,
)
from smcid.sigcomp._signals import ExcitationSignal, oatsp, signal_to_json


@pytest.fixture(scope="module")
def protocol():
    return reciprocating(0.5, 0.25, n_samples=512, amplitude=0.8, periods=16, settle_s=0.5)


def test_strokes_hold_as_many_periods_as_fit_over_an_even_number_of_strokes(protocol):
    # constant speed for 0.5/0.25 - 0.25 = 1.75 s: a 0.5 s prefix and two 0.512 s periods
    assert protocol.periods_per_stroke == 2
    assert protocol.strokes == MIN_STROKES == 8
    assert protocol.periods == 16
    assert protocol.stroke_s == pytest.approx(2.25)
    assert protocol.total_samples == 8 * 2250 + 1


def test_reference_strokes_inside_zero_to_stroke_and_returns(protocol):
    q, dq = protocol.reference()
    assert q.min() == 0.0 and q.max() == pytest.approx(0.5)
    assert q[0] == 0.0 and q[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.max(np.abs(dq)) == pytest.approx(0.25)
    # the velocity is the derivative of the position (the ramps are smooth half cosines)
    t = protocol.time_s()
    np.testing.assert_allclose(np.gradient(q, t)[1:-1], dq[1:-1], atol=5e-6)
    # peak acceleration pi V / (2 ramp)
    assert np.max(np.abs(np.gradient(dq, t))) == pytest.approx(protocol.peak_acceleration, rel=1e-3)


def test_every_window_lies_in_a_constant_velocity_part_of_its_stroke(protocol):
    _, dq = protocol.reference()
    n = protocol.n_samples
    for window in protocol.windows:
        end = window.start + window.periods * n  # the last period's end sample is used too
        assert np.all(dq[window.prefix_start : end + 1] == window.direction * protocol.speed)
        assert window.start - window.prefix_start == protocol.prefix_samples == 500
        assert window.direction == (1 if window.stroke % 2 == 0 else -1)


def test_the_test_signal_plays_only_in_the_windows_with_a_cyclic_prefix(protocol):
    u = protocol.waveform()
    inside = protocol.in_window()
    assert np.all(u[~inside] == 0.0)
    period = protocol.signal.period
    for window in protocol.windows:
        periods = u[window.start : window.start + 2 * protocol.n_samples].reshape(2, -1)
        np.testing.assert_array_equal(periods, np.stack([period, period]))
        prefix = u[window.prefix_start : window.start]
        np.testing.assert_array_equal(prefix, period[-protocol.prefix_samples :])


def test_signal_json_round_trips_and_describes_the_windows(protocol):
    data = json.loads(protocol_to_json(protocol))
    assert data["schema"] == "smcid.protocol/1" and data["protocol"] == "reciprocating"
    assert data["signal"]["schema"] == "smcid.signal/1"
    assert data["q_ref_range"] == [0.0, 0.5]
    assert [w["start"] for w in data["windows"]] == [w.start for w in protocol.windows]
    assert ReciprocatingProtocol.from_dict(data) == protocol


def test_signal_csv_has_time_u_and_q_ref(protocol):
    lines = protocol_to_csv(protocol).splitlines()
    assert lines[0] == "time_s,u,q_ref"
    table = np.loadtxt(lines[1:], delimiter=",")
    q_ref, _ = protocol.reference()
    np.testing.assert_array_equal(table[:, 1], protocol.waveform())
    np.testing.assert_array_equal(table[:, 2], q_ref)


def test_load_excitation_reads_either_kind_of_signal_json(protocol, tmp_path):
    plain = tmp_path / "plain.json"
    plain.write_text(signal_to_json(oatsp(256, 64)), encoding="utf-8")
    assert isinstance(load_excitation(plain), ExcitationSignal)
    recip = tmp_path / "recip.json"
    recip.write_text(protocol_to_json(protocol), encoding="utf-8")
    assert load_excitation(recip) == protocol


def test_a_stroke_too_short_says_how_long_it_must_be():
    message = (
        r"a stroke of 0.2 rad at 0.25 rad/s .* cannot hold settle_s = 0.5 s and 1 period\(s\) "
        r"of 1.024 s: lengthen the stroke to >= 0.444, lower the speed to <= 0.1126, or shorten"
    )
    with pytest.raises(DataError, match=message):
        reciprocating(0.2, 0.25, n_samples=1024)


def test_too_many_periods_per_stroke_are_refused(protocol):
    data = protocol.to_dict()
    data["signal"]["periods"] = 3
    with pytest.raises(DataError, match=r"cannot hold settle_s = 0.5 s and 3 period\(s\)"):
        ReciprocatingProtocol.from_dict(data)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"schema": "smcid.signal/1"}, r"signal.json: schema='smcid.signal/1' must be"),
        ({"protocol": "tsp"}, r"signal.json: protocol='tsp' must be one of reciprocating"),
        ({"stroke": -1.0}, r"signal.json: stroke=-1.0 must be > 0"),
        ({"strokes": 3}, r"strokes=3 must be an even number >= 2"),
        ({"position_unit": "deg"}, r"position_unit='deg' must be one of rad, m"),
        ({"settle_s": "long"}, r"settle_s='long' must be a finite number"),
    ],
)
def test_bad_protocol_files_are_named(protocol, change, message):
    data = {**protocol.to_dict(), **change}
    with pytest.raises(DataError, match=message):
        ReciprocatingProtocol.from_dict(data)


def test_a_missing_key_is_named(protocol):
    data = protocol.to_dict()
    del data["speed"]
    with pytest.raises(DataError, match=r"signal.json is missing key\(s\) speed"):
        ReciprocatingProtocol.from_dict(data)


def test_a_biased_or_warmed_up_signal_is_refused(protocol):
    biased = ExcitationSignal(**{**_signal_args(protocol.signal), "bias": 0.1})
    with pytest.raises(DataError, match=r"bias=0.1, warmup=0: .* both must be 0"):
        ReciprocatingProtocol(biased, 0.5, 0.25, 0.25, 0.5, 8)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((0.0, 0.25), r"stroke=0.0 must be a finite number > 0"),
        ((0.5, -0.25), r"speed=-0.25 must be a finite number > 0"),
    ],
)
def test_bad_geometry_is_named(args, message):
    with pytest.raises(DataError, match=message):
        reciprocating(*args, n_samples=256)


def test_periods_must_be_a_positive_integer():
    with pytest.raises(DataError, match=r"periods=0 must be an integer >= 1"):
        reciprocating(0.5, 0.25, n_samples=256, periods=0)


def test_pd_sizing_keeps_the_swing_below_half_the_speed():
    gain = pd_peak_velocity_gain(0.02, k=100.0, B=200.0)
    assert gain == pytest.approx(100.0 / 202.0)
    assert amplitude_for_speed(0.5, gain) == pytest.approx(0.25 * 2.02)
    # with B unknown, B = 0 is the safe bound 1/kd
    assert pd_peak_velocity_gain(0.02) == pytest.approx(50.0)
    with pytest.raises(DataError, match=r"B \+ k kd must be > 0"):
        pd_peak_velocity_gain(0.0)
    with pytest.raises(DataError, match=r"share=1.5 must be in \(0, 1\)"):
        amplitude_for_speed(0.5, 1.0, share=1.5)


def _signal_args(signal):
    keys = ("kind", "n_samples", "fs_hz", "amplitude", "bias", "periods", "warmup", "stretch")
    return {key: getattr(signal, key) for key in keys}


def test_off_grid_speed_advances_a_fractional_number_of_counts():
    speed = off_grid_speed(0.25, 1e-5, 1000.0)  # 25 whole counts per sample before
    counts = speed / (1e-5 * 1000.0)
    assert counts == pytest.approx(25.381966)
    assert abs(speed - 0.25) < 1e-5 * 1000.0
    with pytest.raises(DataError, match=r"encoder_step=0.0 must be a finite number > 0"):
        off_grid_speed(0.25, 0.0, 1000.0)


def test_an_encoder_step_dithers_the_strokes_outside_the_windows():
    step = 1e-4
    plain = reciprocating(0.5, 0.25, n_samples=512, periods=16)
    dithered = reciprocating(0.5, 0.25, n_samples=512, periods=16, encoder_step=step)
    assert dithered.speed / (step * 1000.0) == pytest.approx(2.381966)
    offsets = dithered.stroke_offsets
    assert offsets[0] == 0.0 and np.all((offsets >= 0.0) & (offsets < step))
    assert len(set(np.round(offsets / step, 6))) == dithered.strokes  # every stroke differs
    q, dq = dithered.reference()
    t = dithered.time_s()
    np.testing.assert_allclose(np.gradient(q, t)[1:-1], dq[1:-1], atol=5e-6)
    for window in dithered.windows:
        end = window.start + window.periods * dithered.n_samples
        assert np.all(dq[window.prefix_start : end + 1] == window.direction * dithered.speed)
        shift = q[window.start] - _plain_position(plain, dithered, window.start)
        assert shift == pytest.approx(offsets[window.stroke], abs=1e-12)
    data = dithered.to_dict()
    assert data["encoder_step"] == step and data["stroke_offsets"] == list(offsets)
    assert ReciprocatingProtocol.from_dict(data) == dithered


def _plain_position(plain, dithered, sample):
    """Where the reference without offsets would be at ``sample`` at the dithered speed."""
    same_speed = ReciprocatingProtocol(
        plain.signal, plain.stroke, dithered.speed, plain.ramp_s, plain.settle_s, plain.strokes
    )
    return same_speed.reference(np.array([sample / 1000.0]))[0][0]
