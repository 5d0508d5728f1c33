"""Fuzzing the CSV reader and `smcid identify` with random small CSV texts (hypothesis).

Two sources of text: random tables (random names, cells mixing numbers, blanks, text, nan, inf,
huge values and stray delimiters) and mutations of a valid log, so that the checks deep in the
reader and the estimator are reached too. The reader must return valid logs or raise DataError;
the CLI must never end in a traceback: exit 0, 1 (with exactly one line on stderr) or 3.
"""

import math

import numpy as np
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from smcid._common.errors import DataError
from smcid.cli import main
from smcid.identify._logs import AxisColumns, read_log

NAMES = ["time_s", "u", "q", "x", "", "u ", "time_s"]
SPECIAL = ["", " ", "nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e309", "1e-320", "abc"]
SPECIAL += ["1,5", "0x10", "1_000", '"2"', "#", "\x00", "\xe9", "1e", "--1", ";", "\t", ","]

numbers = st.one_of(
    st.integers(-(10**6), 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(-10.0, 10.0).map(lambda v: f"{v:.6g}"),
)
cells = st.one_of(numbers, st.sampled_from(SPECIAL))
delimiters = st.sampled_from([",", ";", "\t"])


@st.composite
def random_tables(draw):
    """A header of random names and up to 40 rows of random cells."""
    delimiter = draw(delimiters)
    names = draw(st.lists(st.sampled_from(NAMES), min_size=1, max_size=4))
    rows = draw(
        st.lists(
            st.lists(cells, min_size=0, max_size=len(names) + 1),
            max_size=40,
        )
    )
    lines = [delimiter.join(names), *(delimiter.join(row) for row in rows)]
    return _finish(draw, lines)


@st.composite
def mutated_logs(draw):
    """A valid 20..800-row log (time_s, u, q) with a few cells or rows made hostile.

    Long enough, often, for IDIM to run (it needs a few hundred rows), so that the estimator
    sees hostile values too.
    """
    n = draw(st.integers(20, 800))
    seed = draw(st.integers(0, 2**16))
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(n)
    q = np.cumsum(np.cumsum(u)) * 1e-3
    table = [
        [f"{i / 1000:.6f}", f"{a:.9g}", f"{b:.9g}"] for i, a, b in zip(range(n), u, q, strict=True)
    ]
    for _ in range(draw(st.integers(0, 3))):
        row = table[draw(st.integers(0, len(table) - 1))]
        kind = draw(st.sampled_from(["cell", "drop", "duplicate", "extra", "short"]))
        if kind == "cell" and row:
            row[draw(st.integers(0, len(row) - 1))] = draw(cells)
        elif kind == "drop" and len(table) > 1:
            table.remove(row)
        elif kind == "duplicate":
            table.insert(table.index(row), list(row))
        elif kind == "extra":
            row.append(draw(cells))
        elif kind == "short" and row:
            row.pop()
    delimiter = draw(delimiters)
    lines = [delimiter.join(["time_s", "u", "q"]), *(delimiter.join(r) for r in table)]
    return _finish(draw, lines)


def _finish(draw, lines):
    """Join lines with LF or CRLF, maybe a BOM, maybe trailing blank lines."""
    end = draw(st.sampled_from(["\n", "\r\n"]))
    text = end.join(lines) + draw(st.sampled_from(["", end, end * 3]))
    data = text.encode("utf-8", errors="surrogatepass")
    return (b"\xef\xbb\xbf" if draw(st.booleans()) else b"") + data


csv_texts = st.one_of(random_tables(), mutated_logs())
FUZZ = settings(
    max_examples=1000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@FUZZ
@given(content=csv_texts)
def test_reader_returns_valid_logs_or_raises_data_error(content, tmp_path):
    path = tmp_path / "fuzz.csv"
    path.write_bytes(content)
    try:
        logs = read_log(path, [AxisColumns("a", "u", "q")], min_samples=2)
    except DataError as exc:
        assert "\n" not in str(exc)
        return
    (log,) = logs
    assert log.u.shape == log.y.shape and log.n_samples >= 2
    assert np.all(np.isfinite(log.u)) and np.all(np.isfinite(log.y))
    assert math.isfinite(log.fs_hz) and log.fs_hz > 0
    assert path.read_bytes() == content


@FUZZ
@given(content=csv_texts, friction=st.booleans())
def test_identify_never_ends_in_a_traceback(content, friction, tmp_path):
    path = tmp_path / "fuzz.csv"
    path.write_bytes(content)
    out = tmp_path / "model.json"
    out.unlink(missing_ok=True)
    args = ["identify", str(path), "--input-col", "u", "--output-col", "q", "-o", str(out)]
    res = CliRunner().invoke(main, [*args, "--friction" if friction else "--no-friction"])
    # An uncaught exception would show here as something other than click's SystemExit.
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    assert res.exit_code in (0, 1, 3), res.output
    if res.exit_code == 1:
        assert len(res.stderr.splitlines()) == 1 and res.stderr.startswith("Error: ")
        assert res.stdout == "" and not out.exists()
    else:
        assert out.exists()
    assert path.read_bytes() == content
