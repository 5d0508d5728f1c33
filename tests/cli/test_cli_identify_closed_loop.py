"""`smcid identify` on closed-loop logs and the units it was not told: --reference-col,
--controller, --estimator, --loop through click's CliRunner, and the assumed units warned once."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy import signal

from smcid.cli import main

J, B, FS = 0.02, 0.2, 1000.0
WN = 2 * math.pi * 20.0
KP, KD = J * WN**2, 2 * 0.7 * WN * J - B


@pytest.fixture(scope="module")
def loop_csv(tmp_path_factory):
    """Two axes of a PD loop (backward-difference velocity) tracking a smooth reference, exact
    ZOH steps of J q'' + B q' = u, a 1e-4 rad encoder."""
    n = 8000
    rng = np.random.default_rng(0)
    a = math.exp(-B / (J * FS))
    columns = {"time_s": np.arange(n) / FS}
    for axis in (1, 2):
        sos = signal.butter(2, 2.0, fs=FS, output="sos")
        ref = signal.sosfiltfilt(sos, rng.standard_normal(n + 2000))[1000:-1000] * 20.0
        q = v = 0.0
        y_prev = None
        u, ys = np.empty(n), np.empty(n)
        for i in range(n):
            y = 1e-4 * round(q / 1e-4)
            y_prev = y if y_prev is None else y_prev
            u[i] = KP * (ref[i] - y) - KD * (y - y_prev) * FS
            y_prev, ys[i] = y, y
            vss = u[i] / B
            q += vss / FS + (v - vss) * (J / B) * (1 - a)
            v = vss + (v - vss) * a
        columns.update({f"u{axis}": u, f"q{axis}": ys, f"r{axis}": ref})
    path = tmp_path_factory.mktemp("loop") / "loop.csv"
    header = ",".join(columns)
    np.savetxt(path, np.column_stack(list(columns.values())), delimiter=",", header=header,
               comments="", fmt="%.12g")  # fmt: skip
    return path


def _identify(path, *options):
    args = ["identify", str(path), "--no-friction", *map(str, options)]
    return CliRunner().invoke(main, args, catch_exceptions=False)


AXES = ("--input-col", "u1", "--output-col", "q1", "--input-col", "u2", "--output-col", "q2")
UNITS = ("--input-unit", "A", "--output-unit", "rad")
LAW = f"pid:kp={KP!r},kd={KD!r},velocity=difference"


def test_the_reference_and_controller_select_the_iv(loop_csv):
    res = _identify(loop_csv, *AXES, *UNITS, "--reference-col", "r1", "--reference-col", "r2",
                    "--controller", LAW)  # fmt: skip
    assert res.exit_code == 0, res.stderr
    for axis in json.loads(res.stdout)["axes"]:
        assert axis["estimator"] == "iv"
        assert axis["diagnostics"]["iv"]["instruments"] == "simulation"
        assert axis["diagnostics"]["iv"]["controller"]["mismatch"] < 1e-9
        assert axis["J"] == pytest.approx(J, rel=0.01) and axis["B"] == pytest.approx(B, rel=0.01)
        assert "instrumental variables" in axis["method_reason"]
    assert "loop bias" not in res.stderr


def test_least_squares_on_the_loop_warn_with_the_remedy(loop_csv):
    res = _identify(loop_csv, *AXES[:4], *UNITS)
    assert res.exit_code in (0, 3), res.stderr
    (axis,) = json.loads(res.stdout)["axes"]
    assert axis["estimator"] == "ls" and axis["diagnostics"]["loop"]["loop"] == "closed"
    assert "closed loop detected" in res.stderr and "--reference-col" in res.stderr
    quiet = _identify(loop_csv, *AXES[:4], *UNITS, "--loop", "open")
    assert "loop bias" not in quiet.stderr


def test_units_not_given_are_warned_once(loop_csv):
    res = _identify(loop_csv, *AXES)
    assert res.stderr.count("no --input-unit: the input is taken to be in V") == 1
    assert res.stderr.count("no --output-unit: the output is taken to be in rad") == 1
    assert "--output-unit m or mm for a linear axis" in res.stderr
    axes = json.loads(res.stdout)["axes"]
    assert {a["input_unit"] for a in axes} == {"V"} and axes[0]["units"]["J"] == "V*s^2/rad"
    assert "axis1: units J V*s^2/rad, B V*s/rad, Fc and offset V (input in V)" in res.stderr
    told = _identify(loop_csv, *AXES, *UNITS)
    assert "no --input-unit" not in told.stderr and "no --output-unit" not in told.stderr
    assert "axis2: units J A*s^2/rad, B A*s/rad, Fc and offset A (input in A)" in told.stderr
    assert json.loads(told.stdout)["axes"][0]["units"]["J"] == "A*s^2/rad"


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (("--reference-col", "r1", "--reference-col", "r2"),
         "--reference-col given 2 times for 1 axis: give it once per axis"),
        (("--reference-col", "nope"), "nope"),
        (("--controller", "pid:kq=1", "--reference-col", "r1"), "unknown key"),
        (("--controller", LAW), "a controller needs the reference it tracks"),
        (("--estimator", "iv"), "estimator='iv' needs the loop's position reference"),
        (("--reference-col", "r1", "--loop", "open"), "loop='open' contradicts the reference"),
    ],
)  # fmt: skip
def test_bad_closed_loop_options_are_one_line_errors(loop_csv, options, message):
    res = _identify(loop_csv, *AXES[:4], *UNITS, *options)
    assert res.exit_code in (1, 2), res.output
    assert res.stdout == ""
    errors = [line for line in res.stderr.splitlines() if line.startswith("Error: ")]
    assert len(errors) == 1 and message in errors[0] and "Traceback" not in res.stderr
