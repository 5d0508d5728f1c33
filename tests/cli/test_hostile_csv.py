"""Hostile CSV logs given to `smcid identify`, each through click's CliRunner.

A rejected file gives exactly one line on stderr naming the problem (file line, column, value),
exit 1, nothing on stdout, no ``-o`` file, and the input file byte for byte unchanged. A file
that is odd but unambiguous (UTF-8 BOM, ``;`` or tab delimiter, blanks after the delimiters,
CRLF line ends, quoted names, trailing blank lines) is read and gives exactly the model of the
plain file; clipped input is a documented warning (exit 0); 10^7 rows are read and identified.
"""

import hashlib
import json
import math
import re

import numpy as np
import pytest
from click.testing import CliRunner
from scipy import signal

from cli import main

J_TRUE, B_TRUE, FS_HZ = 0.02, 0.2, 1000.0
COLUMNS = ["--input-col", "u", "--output-col", "q"]


def _signals(n, seed=0):
    """Time, input and exact ZOH position of J q'' + B q' = u (open loop)."""
    rng = np.random.default_rng(seed)
    u = signal.sosfiltfilt(signal.butter(4, 40.0, fs=FS_HZ, output="sos"), rng.standard_normal(n))
    a = math.exp(-B_TRUE / (J_TRUE * FS_HZ))
    v = signal.lfilter([0.0, (1 - a) / B_TRUE], [1.0, -a], u)
    vss = u / B_TRUE
    dq = vss / FS_HZ + (v - vss) * (J_TRUE / B_TRUE) * (1 - a)
    q = np.concatenate([[0.0], np.cumsum(dq[:-1])])
    return np.arange(n) / FS_HZ, u, q


def _lines(n=2000, *, u_scale=1.0, q_scale=1.0):
    t, u, q = _signals(n)
    return ["time_s,u,q"] + [
        f"{ti:.6f},{ui * u_scale:.17g},{qi * q_scale:.17g}"
        for ti, ui, qi in zip(t, u, q, strict=True)
    ]


def _text(lines, end="\n"):
    return (end.join(lines) + (end if lines else "")).encode()


def _identify(path, out, *extra):
    args = ["identify", str(path), *COLUMNS, "-o", str(out), *extra]
    return CliRunner().invoke(main, args, catch_exceptions=False)


def _bad_files():
    good = _lines()
    header, body = good[0], good[1:]

    def with_row(i, row):
        """Body row i (file line i + 2) replaced."""
        return _text([header, *body[:i], row, *body[i + 1 :]])

    def cells(i):
        return body[i].split(",")

    t10 = cells(10)[0]
    comma_decimal = [line.replace(",", ";").replace(".", ",") for line in good]
    jittered = f"{float(cells(50)[0]) + 0.0003:.6f},{','.join(cells(50)[1:])}"
    return {
        "empty file": (b"", r"file is empty"),
        "only blank lines": (b"\n\n\n", r"file is empty"),
        "blank line before the header": (b"\n" + _text(good), r"line 1: blank; the header"),
        "header only": (_text([header]), r"header only, no data rows"),
        "missing input column": (
            _text(["time_s,v,q", *body]),
            r"column\(s\) 'u' not found; available: time_s, v, q \(delimiter ','\)",
        ),
        "missing time column": (_text(["t,u,q", *body]), r"'time_s' not found"),
        "duplicated column name": (
            _text(["time_s,u,q,u", *(f"{r},0" for r in body)]),
            r"line 1: column 'u' appears 2 times in the header \(fields 2, 4\)",
        ),
        "header not UTF-8": (
            b"time_s,u,q\xe9\n" + _text(body),
            r"line 1: the header is not UTF-8 text \(byte 0xe9",
        ),
        "text in input": (
            with_row(7, f"{t10},abc,0.1"),
            r"line 9, column 'u': 'abc' is not a number",
        ),
        "text in time": (with_row(3, "x,1,2"), r"line 5, column 'time_s': 'x' is not a number"),
        "NUL byte in a cell": (
            with_row(7, f"{t10},1\x00,0.1"),
            r"line 9, column 'u': '1\\x00' is not a number",
        ),
        "invalid UTF-8 in a cell": (
            with_row(7, f"{t10},1").replace(f"{t10},1\n".encode(), f"{t10},1\xe9,0\n".encode()),
            r"line 9, column 'u': '1.*' is not a number",
        ),
        "nan cell": (
            with_row(10, f"{t10},nan,0.0"),
            r"line 12, column 'u': value nan is not finite",
        ),
        "inf cell": (
            with_row(10, f"{t10},1.0,inf"),
            r"line 12, column 'q': value inf is not finite",
        ),
        "cell beyond the float range": (
            with_row(10, f"{t10},1e309,0.0"),
            r"line 12, column 'u': value inf is not finite",
        ),
        "empty cell": (with_row(10, f"{t10},,0.0"), r"line 12, column 'u'.*not finite"),
        "blank line": (with_row(10, ""), r"line 12, column 'time_s'.*not finite.*blank line"),
        "missing field": (with_row(20, f"{t10},1.0"), r"line 22, column 'q'.*not finite"),
        "row longer than the header": (
            with_row(10, f"{body[10]},7"),
            r"line 12: 4 fields but the header has 3 \(delimiter ','; a decimal comma\?",
        ),
        "decimal comma, ';' delimiter": (
            _text(comma_decimal),
            r"line 2, column 'time_s': '0,000000' is not a number \(a decimal comma\?",
        ),
        "decimal comma, ',' delimiter": (
            _text([header, *(r.replace(".", ",") for r in body)]),
            r"line 2: \d fields but the header has 3 \(delimiter ','; a decimal comma\?",
        ),
        "duplicated time": (
            with_row(10, f"{cells(9)[0]},1.0,0.0"),
            r"line 12, column 'time_s': duplicated time 0.009 after 0.009",
        ),
        "decreasing time": (
            with_row(10, "0.002000,1.0,0.0"),
            r"line 12, column 'time_s': decreasing time 0.002 after 0.009",
        ),
        "jitter beyond tolerance": (
            with_row(50, jittered),
            # Two steps deviate equally (1.3 ms, then 0.7 ms): either may be named.
            r"line 5[23], column 'time_s': time step 0.00(13|07) s deviates 30.0 % from the "
            r"median step 0.001 s \(tolerance 5.0 %",
        ),
        "gap (a missing sample)": (
            _text([header, *body[:50], *body[51:]]),
            r"line 52, column 'time_s': time step 0.002 s deviates 100.0 %",
        ),
        "one row": (_text(good[:2]), r"only 1 data row\(s\)"),
        "too few rows": (_text(good[:6]), r"5 data rows, at least 16 needed"),
        "too short for the method": (_text(good[:100]), r"only \d+ usable rows after filtering"),
        "huge output values": (
            _text(_lines(q_scale=1e303)),
            r"axis 'axis1': output values up to 2.31e\+302 make its derivatives overflow",
        ),
        "one cell of 1e308": (
            with_row(500, f"{cells(500)[0]},{cells(500)[1]},1e308"),
            r"axis 'axis1': output values up to 1e\+308 make its derivatives overflow",
        ),
        "huge input values": (
            _text(_lines(u_scale=1e307)),
            r"axis 'axis1': input values up to 9.9e\+306 make the force k\*u overflow",
        ),
        "constant input": (
            _text([header] + [f"{i / 1000:.3f},1.5,{i}" for i in range(400)]),
            r"input column 'u' is constant \(1.5\)",
        ),
        "constant output": (
            _text([header] + [f"{i / 1000:.3f},{i % 7},0" for i in range(400)]),
            r"output column 'q' is constant",
        ),
    }


BAD = _bad_files()


@pytest.mark.parametrize("kind", sorted(BAD))
def test_hostile_file_gives_one_line_exit_1_and_no_output(kind, tmp_path):
    content, message = BAD[kind]
    path = tmp_path / "bad.csv"
    path.write_bytes(content)
    digest = hashlib.sha256(content).hexdigest()
    out = tmp_path / "model.json"
    res = _identify(path, out)
    assert res.exit_code == 1, res.output
    assert res.stdout == ""
    err = res.stderr.strip()
    assert len(res.stderr.splitlines()) == 1, res.stderr
    assert err.startswith("Error: ")
    assert re.search(message, err), err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv"]
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest


def _axis(res):
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout)["axes"][0]


@pytest.fixture(scope="module")
def plain_axis(tmp_path_factory):
    root = tmp_path_factory.mktemp("plain")
    path = root / "plain.csv"
    path.write_bytes(_text(_lines()))
    return _axis(_identify(path, root / "model.json", "--no-friction"))


def _benign_files():
    good = _lines()
    return {
        "UTF-8 byte-order mark": b"\xef\xbb\xbf" + _text(good),
        "';' delimiter": _text([line.replace(",", ";") for line in good]),
        "tab delimiter": _text([line.replace(",", "\t") for line in good]),
        "blanks after the delimiters": _text([line.replace(",", ", ") for line in good]),
        "CRLF line ends": _text(good, end="\r\n"),
        "quoted names": _text(['"time_s","u","q"', *good[1:]]),
        "trailing blank lines": _text(good) + b"\n\n",
    }


BENIGN = _benign_files()


@pytest.mark.parametrize("kind", sorted(BENIGN))
def test_benign_oddity_reads_like_the_plain_file(kind, plain_axis, tmp_path):
    path = tmp_path / "odd.csv"
    path.write_bytes(BENIGN[kind])
    out = tmp_path / "model.json"
    axis = _axis(_identify(path, out, "--no-friction"))
    assert out.exists()
    for key in ("J", "B", "J_stderr", "B_stderr", "n_samples", "fs_hz", "fit_percent"):
        assert axis[key] == plain_axis[key], key
    assert axis["J"] == pytest.approx(J_TRUE, rel=1e-2)


def test_clipped_input_is_a_warning_and_still_identified(tmp_path):
    t, u, q = _signals(2000)
    limit = 0.6 * np.max(np.abs(u))
    u = np.clip(u, -limit, limit)
    # The plant saw the clipped input, so the model stays exact: only the warning is wanted.
    a = math.exp(-B_TRUE / (J_TRUE * FS_HZ))
    v = signal.lfilter([0.0, (1 - a) / B_TRUE], [1.0, -a], u)
    vss = u / B_TRUE
    q = np.concatenate(
        [[0.0], np.cumsum((vss / FS_HZ + (v - vss) * (J_TRUE / B_TRUE) * (1 - a))[:-1])]
    )
    path = tmp_path / "clipped.csv"
    path.write_text(
        "time_s,u,q\n"
        + "".join(f"{a:.6f},{b:.17g},{c:.17g}\n" for a, b, c in zip(t, u, q, strict=True))
    )
    res = _identify(path, tmp_path / "model.json", "--no-friction")
    axis = _axis(res)
    assert re.search(
        r"Warning: axis1: input column 'u' looks clipped: \d+\.\d % of samples", res.stderr
    )
    assert any("looks clipped" in w for w in axis["warnings"])
    assert axis["J"] == pytest.approx(J_TRUE, rel=1e-2)


def _write_periodic_log(path, rows, *, period=1000):
    """A steady-state periodic log of J q'' + B q' = u, time in whole ms, as fixed-width text.

    One period is formatted once; the rows are assembled as bytes (digits of the time stamp,
    then the period's cells), so 10^7 rows take about a second to write.
    """
    t = np.arange(period) / FS_HZ
    freqs_hz = np.array([1.0, 3.0, 7.0, 13.0, 23.0])
    phases = np.linspace(0.0, 2.0, freqs_hz.size)
    w = 2 * np.pi * freqs_hz
    g = 1.0 / (1j * w * (J_TRUE * 1j * w + B_TRUE))
    arg = w[:, None] * t + phases[:, None]
    u = 0.2 * np.sin(arg).sum(axis=0)
    q = (0.2 * np.abs(g)[:, None] * np.sin(arg + np.angle(g)[:, None])).sum(axis=0)
    block = "".join(f",{a:+.7f},{b:+.7f}\n" for a, b in zip(u, q, strict=True)).encode()
    width = len(block) // period
    digits = 7
    table = np.empty((rows, digits + width), dtype=np.uint8)
    index = np.arange(rows)
    for k in range(digits):
        table[:, k] = index // 10 ** (digits - 1 - k) % 10 + ord("0")
    cells = np.frombuffer(block, dtype=np.uint8).reshape(period, width)
    table.reshape(rows // period, period, -1)[:, :, digits:] = cells
    with path.open("wb") as handle:
        handle.write(b"time_ms,u,q\n")
        table.tofile(handle)


@pytest.mark.slow
def test_ten_million_rows_are_read_and_identified(tmp_path):
    rows = 10**7
    path = tmp_path / "long.csv"
    _write_periodic_log(path, rows)
    out = tmp_path / "model.json"
    # Sampled continuous sinusoids are not a held input: the force at t_n is u[n].
    res = _identify(
        path, out, "--time-col", "time_ms", "--time-unit", "ms", "--no-friction", "--method",
        "idim", "--input-timing", "sample",
    )  # fmt: skip
    axis = _axis(res)
    assert axis["n_samples"] == rows and axis["fs_hz"] == FS_HZ
    assert axis["J"] == pytest.approx(J_TRUE, rel=0.02)
    assert axis["B"] == pytest.approx(B_TRUE, rel=0.02)
    assert json.loads(out.read_text()) == json.loads(res.stdout)
