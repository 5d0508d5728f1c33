"""Plausibility where a log's numbers enter: an encoder reset, an input in mV read as V, truly
irregular sampling, and a logger fault named with its axis. Each check is measured for misses
and for false alarms on clean simulated logs; each test fails on the commit before it."""

import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy import signal

from smcid._common.errors import DataError
from smcid.cli import main
from smcid.identify._estimate import identify_axis
from smcid.identify._logfaults import _reset
from smcid.identify._logs import AxisColumns, read_log
from smcid.identify._quality import quality_failures
from smcid.identify.fleet import _synthetic as syn

COUNTS_PER_RAD = 2**18 / (2 * math.pi)


def _write(path, t, u, y, fmt="%.17g"):
    np.savetxt(
        path, np.column_stack([t, u, y]), delimiter=",", header="time_s,u,q", fmt=fmt, comments=""
    )
    return path


def _closed_loop_log(seed, seconds=8.0):
    """A SCARA-like axis under a PD loop (stiction, quantized position), from the fleet's
    simulator: u in V, y in encoder counts."""
    spec = syn.SCARA_AXES[seed % 4]
    u, counts = syn.simulate_axis(spec, seconds=seconds, fs_hz=1000.0, seed=[seed, 99])
    return np.arange(u.size) / 1000.0, u, counts.astype(float) / COUNTS_PER_RAD


# ---- an encoder reset -------------------------------------------------------------------------


def test_an_encoder_reset_is_a_one_line_error_naming_the_axis(tmp_path):
    """Before: exit 0, the reset fitted as a motion."""
    t, u, q = _closed_loop_log(1)
    q = q.copy()
    q[5000:] -= q[5000] - 0.001  # the count restarts near zero and goes on
    path = _write(tmp_path / "reset.csv", t, u, q)
    with pytest.raises(
        DataError,
        match=r"line 5002 \(t = 5 s\), axis 'elbow', output column 'q'"
        r": the position jumps by .* an encoder reset or a wrap",
    ):
        read_log(path, [AxisColumns("elbow", "u", "q")])
    result = CliRunner().invoke(
        main, ["identify", str(path), "--input-col", "u", "--output-col", "q"]
    )
    assert result.exit_code == 1 and result.stderr.count("\n") == 1
    assert "encoder reset" in result.stderr


def test_a_position_wrap_is_found_too(tmp_path):
    t, u, q = _closed_loop_log(2)
    wrapped = np.mod(q + 0.2, 0.4) - 0.2
    assert np.any(np.abs(np.diff(wrapped)) > 0.3), "the test log must cross the wrap"
    path = _write(tmp_path / "wrap.csv", t, u, wrapped)
    with pytest.raises(DataError, match="an encoder reset or a wrap of the position"):
        read_log(path, [AxisColumns("a", "u", "q")])


def test_the_reset_check_raises_no_false_alarm_on_clean_logs():
    """40 closed-loop logs (moves, dwells at rest, stiction, quantized) and 40 open-loop ones:
    none is taken for a reset; 40 resets and wraps planted in them: all found."""
    alarms = misses = 0
    for seed in range(40):
        _, _, q = _closed_loop_log(seed, seconds=4.0)
        alarms += _reset(q, q.min(), q.max()) is not None
        # Reset where the axis stands far from its zero (else there is no jump to see).
        at = 1000 + int(np.argmax(np.abs(q[1000:3000])))
        planted = q.copy()
        planted[at:] -= planted[at] - 0.0005 * (seed % 3)
        misses += _reset(planted, planted.min(), planted.max()) is None
    rng = np.random.default_rng(3)
    band = signal.butter(2, 5.0, fs=1000.0, output="sos")
    for _ in range(40):
        q = np.cumsum(signal.sosfilt(band, rng.standard_normal(4000))) / 1000.0
        alarms += _reset(q, q.min(), q.max()) is not None
    assert (alarms, misses) == (0, 0)


# ---- an input in mV read as V -------------------------------------------------------------------


def test_an_input_in_millivolts_fails_the_quality_check(tmp_path):
    """Before: exit 0, every parameter 1000 times too small, labelled per V."""
    t, u, q = _closed_loop_log(0)
    path = _write(tmp_path / "mv.csv", t, 1000.0 * u, q)
    [log] = read_log(path, [AxisColumns("a", "u", "q")])
    model = identify_axis(log, method="idim")
    [failure] = [f for f in quality_failures(model) if "mV" in f]
    assert "input column 'u' reaches" in failure and "is it logged in mV?" in failure
    result = CliRunner().invoke(
        main, ["identify", str(path), "--input-col", "u", "--output-col", "q"]
    )
    assert result.exit_code == 3 and "logged in mV" in result.stderr


def test_the_millivolt_check_raises_no_false_alarm_on_drive_commands():
    """The fleet simulator's commands (a few V) and a +-10 V analog command: no doubt."""
    for seed in range(8):
        _, u, _ = _closed_loop_log(seed, seconds=2.0)
        assert np.abs(u).max() < 1000.0 / 50  # far inside the bound
    from smcid.identify._logs import _Column, _input_doubts

    command = np.linspace(-10.0, 10.0, 1001)
    assert _input_doubts("u", _Column(command, -10.0, 10.0), "V") == []
    assert _input_doubts("u", _Column(command * 500, -5000.0, 5000.0), "A") == []


# ---- truly irregular sampling -------------------------------------------------------------------


def _irregular_log(seed, spread, J=0.004, B=0.5, n=20000, fs=1000.0):
    """J q'' + B q' = u with u held over each step, the steps scattering +-spread (the
    sampling itself irregular, every time stamp true); exact between samples."""
    rng = np.random.default_rng(seed)
    t = np.r_[0.0, np.cumsum((1 + rng.uniform(-spread, spread, n - 1)) / fs)]
    u = signal.sosfiltfilt(signal.butter(4, 100.0, fs=fs, output="sos"), rng.standard_normal(n))
    u /= u.std()
    q, v = np.zeros(n), np.zeros(n)
    for i in range(n - 1):
        h = t[i + 1] - t[i]
        a, vss = math.exp(-B * h / J), u[i] / B
        q[i + 1] = q[i] + vss * h + (v[i] - vss) * (J / B) * (1 - a)
        v[i + 1] = vss + (v[i] - vss) * a
    return t, u, q + 1e-7 * rng.standard_normal(n)


def test_irregular_sampling_is_resampled_from_the_real_times(tmp_path):
    """Steps scattering +-4 % (inside --jitter-tol): before, the rows were taken as uniform and
    J scattered by 0.1 % about the truth; resampled from the logged times, within 0.05 %."""
    errors = []
    for seed in range(4):
        t, u, q = _irregular_log(seed, 0.04)
        [log] = read_log(_write(tmp_path / f"j{seed}.csv", t, u, q), [AxisColumns("a", "u", "q")])
        assert "resampled onto a uniform grid" in log.warnings[0]
        model = identify_axis(log, method="idim", friction=False)
        errors.append(model.J / 0.004 - 1)
        assert abs(model.J / 0.004 - 1) < 4 * model.parameters.stderr("J") / 0.004
    assert max(abs(e) for e in errors) < 5e-4, errors


def test_uniform_sampling_is_not_resampled(tmp_path):
    t, u, q = _irregular_log(0, 0.0, n=3000)
    [log] = read_log(_write(tmp_path / "u.csv", t, u, q, fmt="%.9g"), [AxisColumns("a", "u", "q")])
    assert log.warnings == () and np.array_equal(
        log.u, np.loadtxt(tmp_path / "u.csv", delimiter=",", skiprows=1)[:, 1]
    )


# ---- a logger fault names its axis --------------------------------------------------------------


def test_a_dropout_names_the_axis(tmp_path):
    """Before: the dropout message named the column only (no axis)."""
    t, u, q = _closed_loop_log(3)
    q = q.copy()
    q[3000:3010] = 0.0
    path = tmp_path / "two.csv"
    np.savetxt(
        path,
        np.column_stack([t, u, q, u, q]),
        delimiter=",",
        comments="",
        header="time_s,u1,q1,u2,q2",
        fmt="%.17g",
    )
    q2 = np.loadtxt(path, delimiter=",", skiprows=1)
    q2[3000:3010, 2] = q[2999]
    np.savetxt(path, q2, delimiter=",", comments="", header="time_s,u1,q1,u2,q2", fmt="%.17g")
    with pytest.raises(
        DataError, match=r"axis 'wrist', output column 'q2': 10 rows of exact zeros"
    ):
        read_log(path, [AxisColumns("elbow", "u1", "q1"), AxisColumns("wrist", "u2", "q2")])
