"""CSV reading, units and data-quality warnings (smcid.identify._logs)."""

import math

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.identify._logs import AxisColumns, OutputScale, axis_columns, read_log

AXIS = [AxisColumns("axis1", "u", "y")]


def _write(path, t, u, y, header="time_s,u,y", tail=""):
    rows = "".join(f"{a:.9g},{b:.9g},{c:.9g}\n" for a, b, c in zip(t, u, y, strict=True))
    path.write_text(f"{header}\n{rows}{tail}")
    return path


@pytest.fixture
def signals():
    n = 200
    t = np.arange(n) / 1000.0
    return t, np.sin(40 * t), np.cos(30 * t)


@pytest.mark.parametrize(
    ("unit", "factor", "kind", "linear"),
    [
        ("deg", math.pi / 180, "position", False),
        ("mm", 1e-3, "position", True),
        ("rpm", 2 * math.pi / 60, "velocity", False),
        ("m/s", 1.0, "velocity", True),
    ],
)
def test_outputs_are_converted_to_si(tmp_path, signals, unit, factor, kind, linear):
    t, u, y = signals
    (log,) = read_log(_write(tmp_path / "a.csv", t, u, y), AXIS, output=OutputScale(unit))
    np.testing.assert_allclose(log.y, y * factor, rtol=1e-8)
    assert (log.output_kind, log.linear, log.fs_hz) == (kind, linear, 1000.0)


def test_counts_and_milliseconds(tmp_path, signals):
    t, u, y = signals
    path = _write(tmp_path / "a.csv", t * 1000.0, u, np.round(y * 500))
    scale = OutputScale("counts", counts_per_unit=500.0, counts_unit="mm")
    (log,) = read_log(path, AXIS, output=scale, time_unit="ms")
    np.testing.assert_allclose(log.y, np.round(y * 500) / 500 * 1e-3)
    assert log.linear and log.fs_hz == 1000.0


def test_a_repeated_time_stamp_is_quoted_as_the_file_holds_it(tmp_path, signals):
    # A drive log in ms: the message must show 34999.0 ms, not the 34.999 s it was turned into.
    t, u, y = signals
    t_ms = 34_000.0 + t * 1000.0
    t_ms[11] = t_ms[10]
    path = _write(tmp_path / "a.csv", t_ms, u, y, header="time_ms,u,y")
    with pytest.raises(
        DataError,
        match=r"line 13, column 'time_ms': duplicated time 34010.0 ms "
        r"after 34010.0 ms \(time must increase strictly\)",
    ):
        read_log(path, AXIS, time_col="time_ms", time_unit="ms")
    t_ms[11] = t_ms[9]
    _write(path, t_ms, u, y, header="time_ms,u,y")
    with pytest.raises(DataError, match=r"decreasing time 34009.0 ms after 34010.0 ms"):
        read_log(path, AXIS, time_col="time_ms", time_unit="ms")


def test_trailing_blank_lines_are_ignored(tmp_path, signals):
    t, u, y = signals
    (log,) = read_log(_write(tmp_path / "a.csv", t, u, y, tail="\n\n"), AXIS)
    assert log.n_samples == t.size


def test_clipped_input_is_a_warning(tmp_path, signals):
    t, u, y = signals
    (log,) = read_log(_write(tmp_path / "a.csv", t, np.clip(u, -0.8, 0.8), y), AXIS)
    assert any("looks clipped" in w and "maximum 0.8" in w for w in log.warnings)
    (clean,) = read_log(_write(tmp_path / "b.csv", t, u, y), AXIS)
    assert clean.warnings == ()


def test_small_jitter_is_reported_large_jitter_is_an_error(tmp_path, signals):
    t, u, y = signals
    jittered = t + 2e-5 * np.random.default_rng(0).uniform(-1, 1, t.size)
    (log,) = read_log(_write(tmp_path / "a.csv", jittered, u, y), AXIS)
    assert 0.01 < log.jitter < 0.05
    assert any("sampling jitter" in w for w in log.warnings)
    with pytest.raises(DataError, match=r"deviates .*\(tolerance 1\.0 %"):
        read_log(tmp_path / "a.csv", AXIS, jitter_tol=0.01)


def test_one_read_serves_several_axes_sharing_an_input_column(tmp_path, signals):
    t, u, y = signals
    path = tmp_path / "a.csv"
    rows = "".join(
        f"{a:.9g},{b:.9g},{c:.9g},{2 * c:.9g}\n" for a, b, c in zip(t, u, y, strict=True)
    )
    path.write_text("time_s,u,y,y2\n" + rows)
    logs = read_log(path, [AxisColumns("a", "u", "y"), AxisColumns("b", "u", "y2")])
    assert [log.name for log in logs] == ["a", "b"]
    np.testing.assert_array_equal(logs[0].u, logs[1].u)
    with pytest.raises(DataError, match=r"axis name.* a given more than once"):
        read_log(path, [AxisColumns("a", "u", "y"), AxisColumns("a", "u", "y2")])


def test_two_axes_of_one_output_column_are_refused(tmp_path, signals):
    """One measured output is one axis: two axes identified from it are one counted twice."""
    path = _write(tmp_path / "a.csv", *signals)
    with pytest.raises(
        DataError, match=r"axes 'a' and 'b' both read output and input column 'y': each axis"
    ):
        read_log(path, [AxisColumns("a", "u", "y"), AxisColumns("b", "u", "y")])
    with pytest.raises(DataError, match=r"axes 'a' and 'b' both read output column 'y'"):
        read_log(path, [AxisColumns("a", "u", "y"), AxisColumns("b", "time_s", "y")])


def test_axis_columns_pairs_by_order():
    specs = axis_columns(["u1", "u2"], ["q1", "q2"], [])
    assert specs == (AxisColumns("axis1", "u1", "q1"), AxisColumns("axis2", "u2", "q2"))
    assert axis_columns([], [], ["elbow"]) == (AxisColumns("elbow", "elbow_u", "elbow_y"),)


def test_a_relative_tilde_folder_and_a_gz_name_read_the_file_named(tmp_path, signals, monkeypatch):
    """The parser gets the file by name: a folder literally named ``~`` is not the home folder,
    and a plain CSV named ``.csv.gz`` is read as the text it is (no decompression)."""
    t, u, y = signals
    home = tmp_path / "home"
    home.mkdir()
    _write(home / "log.csv", t, 2 * u, 2 * y)  # another log where ~ would expand to
    monkeypatch.setenv("HOME", str(home))
    work = tmp_path / "work"
    (work / "~").mkdir(parents=True)
    _write(work / "~" / "log.csv", t, u, y)
    _write(work / "log.csv.gz", t, u, y)
    monkeypatch.chdir(work)
    for name in ("~/log.csv", "log.csv.gz"):
        (log,) = read_log(name, AXIS)
        np.testing.assert_allclose(log.u, u, rtol=1e-8)
        np.testing.assert_allclose(log.y, y, rtol=1e-8)
