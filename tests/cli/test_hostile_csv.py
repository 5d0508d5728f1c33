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

from smcid.cli import main

# A numpy RuntimeWarning would print before the error line: make it fail the case instead.
pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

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
            r"line 12, column 'time_s': duplicated time 0.009 s after 0.009 s",
        ),
        "decreasing time": (
            with_row(10, "0.002000,1.0,0.0"),
            r"line 12, column 'time_s': decreasing time 0.002 s after 0.009 s",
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
        "too short for the method": (
            _text(good[:100]),
            r"axis 'axis1': 99 samples are too short for IDIM: at its highest cut-off chosen "
            r"from data, 40 Hz, the filters' edges would take more than half the log; use a log "
            r"of at least 1000 samples, or give the cut-off \(--cutoff-hz\)",
        ),
        "a little too short for the method": (
            _text(good[:1000]),
            r"axis 'axis1': 999 samples are too short for IDIM: .* at least 1000 samples",
        ),
        "huge output values": (
            _text(_lines(q_scale=1e303)),
            r"axis 'axis1': output values up to 2.31e\+302 make its derivatives overflow",
        ),
        "one cell of 1e308": (
            with_row(500, f"{cells(500)[0]},{cells(500)[1]},1e308"),
            r"line 502 \(t = 0.5 s\), axis 'axis1', output column 'q': 1e\+308 lies far outside "
            r"the rest of the column \(\[-0.2253, 0.0215718\]\): a spike \(1 such row\(s\)\)",
        ),
        "a spike": (
            with_row(999, f"{cells(999)[0]},{cells(999)[1]},3.5"),
            r"line 1001 \(t = 0.999 s\), axis 'axis1', output column 'q': 3.5 lies far outside "
            r".*a spike",
        ),
        "a dropout (a block of zeros)": (
            _text(
                [
                    header,
                    *body[:800],
                    *(f"{r.split(',')[0]},0,0" for r in body[800:1200]),
                    *body[1200:],
                ]
            ),
            r"line 802 \(t = 0.8 s\) to line 1201 \(t = 1.199 s\), axis 'axis1', output column "
            r"'q': 400 rows "
            r"of exact zeros that the output jumps into and out of \(\d+ times its usual step\): "
            r"a logger dropout",
        ),
        "subnormal values": (
            _text(_lines(u_scale=1e-310, q_scale=1e-310)),
            r"input column 'u': values no larger than 9.9e-311 are too small to compute with",
        ),
        "tiny output values": (
            _text(_lines(q_scale=1e-120)),
            r"output column 'q': values no larger than 2.31e-121 are too small",
        ),
        "time steps of 1e-300 s": (
            _text([header, *(f"{i * 1e-300!r},{r.split(',', 1)[1]}" for i, r in enumerate(body))]),
            r"column 'time_s': time step 1e-300 s, a sampling rate of 1e\+300 Hz outside "
            r"\[0.001, 1e\+07\] Hz: is the time column in the unit --time-unit says",
        ),
        "times near 1e300": (
            _text(
                [
                    header,
                    *(f"{1e300 + i * 1e290!r},{r.split(',', 1)[1]}" for i, r in enumerate(body)),
                ]
            ),
            r"sampling rate of 1e-290 Hz outside",
        ),
        "times near 1e308, steps lost to rounding": (
            _text(
                [
                    header,
                    *(
                        f"{1e308 * (1 + i * 1e-17)!r},{r.split(',', 1)[1]}"
                        for i, r in enumerate(body)
                    ),
                ]
            ),
            r"duplicated time 1e\+308 s after 1e\+308 s",
        ),
        "CR-only line ends with a bad cell": (
            _text([header, *body[:5], f"{t10},x,0", *body[6:]], end="\r"),
            r"line 7, column 'u': 'x' is not a number",
        ),
        "NUL bytes only": (b"\0" * 4096, r"line 1: the header holds NUL bytes; not a CSV text"),
        "a header of control characters": (
            b"\x01\x02,\x03,\x04\n" + _text(body),
            r"column\(s\) 'time_s', 'u', 'q' not found; available: '\\x01\\x02', '\\x03'",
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
        "CR-only line ends": _text(good, end="\r"),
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


def _feed(path, data, *, repeat=1):
    """Write ``data`` (``repeat`` times) into the FIFO ``path`` from a thread, as a shell's
    ``<(cat log.csv)`` would."""
    import threading

    def write():
        try:
            with open(path, "wb") as out:
                for _ in range(repeat):
                    out.write(data)
        except BrokenPipeError:  # the reader stopped at its bound
            pass

    thread = threading.Thread(target=write, daemon=True)
    thread.start()
    return thread


def test_a_piped_log_is_read_once_and_keeps_every_row(plain_axis, tmp_path):
    import os

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    thread = _feed(fifo, _text(_lines()))
    axis = _axis(_identify(fifo, tmp_path / "model.json", "--no-friction"))
    thread.join(timeout=30)
    for key in ("J", "B", "n_samples", "fs_hz", "fit_percent"):
        assert axis[key] == plain_axis[key], key


@pytest.mark.parametrize("kind", ["pipe", "file"])
def test_a_log_beyond_the_size_bound_is_refused_before_it_is_parsed(kind, tmp_path, monkeypatch):
    import os

    import pandas

    import smcid.identify._logs

    monkeypatch.setattr(smcid.identify._logs, "MAX_LOG_BYTES", 50_000)
    monkeypatch.setattr(pandas, "read_csv", lambda *a, **k: pytest.fail("parsed"))
    path = tmp_path / "big.csv"
    if kind == "pipe":
        os.mkfifo(path)
        thread = _feed(path, _text(_lines()))
        fragment = r"big.csv: a stream of more than 48.83 KiB, the most a log may hold"
    else:
        path.write_bytes(_text(_lines()))
        fragment = r"big.csv: 99.\d+ KiB, more than the 48.83 KiB a log may hold"
    res = _identify(path, tmp_path / "model.json")
    assert res.exit_code == 1 and res.stdout == ""
    assert len(res.stderr.splitlines()) == 1 and re.search(fragment, res.stderr), res.stderr
    assert not (tmp_path / "model.json").exists()
    if kind == "pipe":
        thread.join(timeout=30)
