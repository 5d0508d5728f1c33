""".mat and Parquet logs as a hostile user writes them: bounded before they are decoded, every
reader error one line naming the file; and the MATLAB layouts real logs use (one matrix by
column, a Simulink "Structure with time", no time column at all) give the CSV's estimates.

Each test names what it pins down; on the commit before the change each fails.
"""

import json
import os
import resource
import subprocess
import sys

import h5py
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner
from scipy import io, signal

from smcid._common.errors import DataError
from smcid.cli import main
from smcid.identify._logs import AxisColumns, read_log

FS_HZ = 1000.0


@pytest.fixture(scope="module")
def seven(sim):
    """A two-axis log of 4000 rows: time and three column pairs of which two are axes."""
    rng = np.random.default_rng(21)
    band = signal.butter(4, 25.0, fs=FS_HZ, output="sos")
    u1, u2 = (signal.sosfiltfilt(band, rng.standard_normal(4000)) for _ in range(2))
    q1 = np.round(sim.zoh_position(u1, J=0.02, B=0.3) * 2e4) / 2e4
    q2 = np.round(sim.zoh_position(u2, J=0.05, B=0.6) * 2e4) / 2e4
    t = np.arange(u1.size) / FS_HZ
    spare = rng.standard_normal(u1.size)
    return np.column_stack([t, u1, q1, u2, q2, spare, 2 * spare])


def _identify(path, *options):
    result = CliRunner().invoke(main, ["identify", str(path), *options])
    assert result.exit_code in (0, 3), result.output
    return json.loads(result.stdout)


def _csv(tmp_path, matrix):
    path = tmp_path / "log.csv"
    names = ["t", "u1", "q1", "u2", "q2", "x", "y"]
    pd.DataFrame(matrix, columns=names).to_csv(path, index=False, float_format="%.17g")
    return path


CSV_OPTIONS = ["--time-col", "t", "--input-col", "u1", "--output-col", "q1"]
CSV_OPTIONS += ["--input-col", "u2", "--output-col", "q2"]


@pytest.mark.parametrize("fmt", ["5", "4"])
def test_a_matrix_mat_by_column_gives_the_csv_estimates(seven, tmp_path, fmt):
    """Before: 'a column must be a vector', and no way to name a column of a matrix."""
    path = tmp_path / "data.mat"
    io.savemat(path, {"data": seven}, format=fmt)
    by_column = ["--time-col", "data:1", "--input-col", "data:2", "--output-col", "data:3"]
    by_column += ["--input-col", "data:4", "--output-col", "data:5"]
    assert _identify(path, *by_column) == _identify(_csv(tmp_path, seven), *CSV_OPTIONS)


def test_a_simulink_structure_with_time_gives_the_csv_estimates(seven, tmp_path):
    """A To Workspace block's "Structure with time": sig.time, sig.signals.values (n x k)."""
    path = tmp_path / "sim.mat"
    structure = {
        "time": seven[:, :1],
        "signals": {"values": seven[:, 1:], "dimensions": 6, "label": ""},
        "blockName": "axis_model/To Workspace",
    }
    io.savemat(path, {"sig": structure})
    options = ["--time-col", "sig.time", "--input-col", "sig:1", "--output-col", "sig:2"]
    options += ["--input-col", "sig:3", "--output-col", "sig.signals.values:4"]
    assert _identify(path, *options) == _identify(_csv(tmp_path, seven), *CSV_OPTIONS)


def test_a_simulink_structure_of_several_signals_numbers_their_channels_in_order(seven, tmp_path):
    path = tmp_path / "sim.mat"
    signals = np.array(
        [
            (seven[:, 1:3], 2, "axis1"),
            (seven[:, 3:5], 2, "axis2"),
        ],
        dtype=[("values", object), ("dimensions", object), ("label", object)],
    )
    io.savemat(path, {"sig": {"time": seven[:, :1], "signals": signals}})
    options = ["--time-col", "sig.time", "--input-col", "sig:1", "--output-col", "sig:2"]
    options += ["--input-col", "sig:3", "--output-col", "sig:4"]
    assert _identify(path, *options) == _identify(_csv(tmp_path, seven), *CSV_OPTIONS)


def test_a_matrix_in_a_v73_file_by_column(seven, tmp_path):
    path = tmp_path / "v73.mat"
    with h5py.File(path, "w", userblock_size=512) as handle:
        # MATLAB writes column-major: an n x 7 matrix is 7 x n in HDF5's order.
        handle.create_dataset("data", data=seven.T).attrs["MATLAB_class"] = np.bytes_("double")
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(116, b" ") + b"\0" * 8 + b"\x00\x02IM"
    with open(path, "r+b") as handle:
        handle.write(header)
    logs = read_log(path, [AxisColumns("a", "data:2", "data:3")], time_col="data:1", output=None)
    reference = read_log(_csv(tmp_path, seven), [AxisColumns("a", "u1", "q1")], time_col="t")
    np.testing.assert_array_equal(logs[0].u, reference[0].u)
    np.testing.assert_array_equal(logs[0].y, reference[0].y)


def test_fs_replaces_a_missing_time_column(seven, tmp_path):
    """Before: a log without a time column could not be read at all."""
    path = tmp_path / "data.mat"
    io.savemat(path, {"data": seven[:, 1:]})
    options = ["--fs", "1000", "--input-col", "data:1", "--output-col", "data:2"]
    options += ["--input-col", "data:3", "--output-col", "data:4"]
    assert _identify(path, *options) == _identify(_csv(tmp_path, seven), *CSV_OPTIONS)
    both = CliRunner().invoke(main, ["identify", str(path), "--time-col", "t", *options])
    assert both.exit_code == 2 and "give --time-col or --fs" in both.stderr


def test_fs_is_stated_in_the_help():
    result = CliRunner().invoke(main, ["identify", "--help"])
    text = " ".join(result.output.split())
    assert "--fs" in text and "data:1" in text and "from 1 as in MATLAB" in text
    assert "sig.time" in text


@pytest.mark.parametrize(
    ("reference", "message"),
    [
        ("data:8", r"'data:8': data is 4000 x 7: it has no column 8"),
        ("data:0", r"'data:0': columns count from 1, as in MATLAB"),
        ("data", r"'data' has shape \(4000, 7\); a column must be a vector .* as data:1 to data:7"),
        ("nope:2", r"variable\(s\) 'nope' not found; available: data \(4000x7 double\)"),
        ("data.x", r"'data.x': data is not a structure"),
        ("1x", r"'1x' is not a MATLAB variable reference"),
    ],
)
def test_a_bad_matrix_reference_is_one_line(seven, tmp_path, reference, message):
    path = tmp_path / "data.mat"
    io.savemat(path, {"data": seven})
    with pytest.raises(DataError, match=message):
        read_log(path, [AxisColumns("a", reference, "data:3")], time_col="data:1")


def test_a_matrix_with_signals_in_rows_says_transpose(seven, tmp_path):
    path = tmp_path / "data.mat"
    io.savemat(path, {"data": seven.T})
    with pytest.raises(DataError, match=r"data is 7 x 4000, more columns than rows.*Transpose"):
        read_log(path, [AxisColumns("a", "data:2", "data:3")], time_col="data:1")


def test_a_simulink_structure_named_whole_says_how_to_name_its_parts(seven, tmp_path):
    path = tmp_path / "sim.mat"
    io.savemat(path, {"sig": {"time": seven[:, :1], "signals": {"values": seven[:, 1:]}}})
    with pytest.raises(DataError, match=r"'sig' is a Simulink structure: name its time sig.time"):
        read_log(path, [AxisColumns("a", "sig", "sig:2")], time_col="sig.time")
    with pytest.raises(DataError, match=r"sig has no field 'tme'; fields: time, signals"):
        read_log(path, [AxisColumns("a", "sig:1", "sig:2")], time_col="sig.tme")


# ---- bounded before decoding -------------------------------------------------------------------


def _limited(code: str, limit_bytes: int) -> subprocess.CompletedProcess:
    """Run ``code`` in a Python whose address space is capped at ``limit_bytes``."""

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (limit_bytes, limit_bytes))

    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, preexec_fn=cap, timeout=300
    )


READ = (
    "import sys\nfrom smcid._common.errors import DataError\n"
    "from smcid.identify._logs import AxisColumns, read_log\n"
    "try:\n    read_log(sys.argv[1] if len(sys.argv) > 1 else {path!r}, "
    "[AxisColumns('a', {u!r}, {y!r})], time_col={t!r})\n"
    "except DataError as exc:\n    print('DataError:', exc)\n"
)


def test_a_compressed_mat_bomb_is_refused_from_its_headers(tmp_path):
    """Before: a 1.5 MB compressed MAT v5 decoded to 1.9 GB before any check."""
    path = tmp_path / "bomb.mat"
    _write_zero_mat5(path, {"t": 250_000_000, "u": 250_000_000, "y": 250_000_000})
    assert os.path.getsize(path) < 5e6
    done = _limited(READ.format(path=str(path), u="u", y="y", t="t"), 1_500_000_000)
    assert done.returncode == 0, done.stderr
    assert "DataError:" in done.stdout and "would decode to 5.59 GiB" in done.stdout


def test_a_compressed_structure_bomb_is_refused_from_its_headers(tmp_path):
    path = tmp_path / "bomb.mat"
    _write_zero_mat5(path, {"sig": 300_000_000}, structure=True)
    assert os.path.getsize(path) < 5e6
    done = _limited(READ.format(path=str(path), u="sig:1", y="sig:2", t="sig.time"), 1_500_000_000)
    assert done.returncode == 0, done.stderr
    assert "DataError:" in done.stdout and "more than the 4 GiB a log may hold" in done.stdout


def _write_zero_mat5(path, columns, structure=False):
    """A MAT v5 file of compressed n x 1 double zeros per name (or one structure whose
    ``signals.values`` is n x 2 and ``time`` n x 1), written without building the arrays: the
    zeros stored as int8, as MATLAB stores doubles that are small integers, so that one byte
    in the file is eight decoded."""
    import struct
    import zlib

    def element(kind, data):
        return struct.pack("<II", kind, len(data)) + data + b"\0" * (-len(data) % 8)

    def header(name, rows, cols, mclass=6):
        flags = element(6, struct.pack("<II", mclass, 0))
        return flags + element(5, struct.pack("<ii", rows, cols)) + element(1, name.encode())

    def zeros(name, rows, cols=1):
        """The pieces of one miMATRIX of int8 zeros (padded)."""
        count = rows * cols
        head = header(name, rows, cols) + struct.pack("<II", 1, count)
        pad = -count % 8
        yield struct.pack("<II", 14, len(head) + count + pad) + head
        chunk = b"\0" * (1 << 24)
        left = count + pad
        while left:
            yield chunk[: min(left, len(chunk))]
            left -= min(left, len(chunk))

    def size(pieces_of):
        return sum(len(p) for p in pieces_of)

    def compressed(pieces):
        z = zlib.compressobj(1)
        out = b"".join(z.compress(p) for p in pieces) + z.flush()
        return struct.pack("<II", 15, len(out)) + out

    def structure_pieces(name, rows):
        names = element(1, b"signals\0time\0\0\0\0")
        values = lambda: zeros("", rows, 2)  # noqa: E731
        signals_head = header("", 1, 1, 2) + struct.pack("<HHi", 5, 4, 8)
        signals_head += element(1, b"values\0\0")
        signals_len = len(signals_head) + size(values())
        body_head = header(name, 1, 1, 2) + struct.pack("<HHi", 5, 4, 8) + names
        time = lambda: zeros("", rows)  # noqa: E731
        body_len = len(body_head) + 8 + signals_len + size(time())
        yield struct.pack("<II", 14, body_len) + body_head
        yield struct.pack("<II", 14, signals_len) + signals_head
        yield from values()
        yield from time()

    text = b"MATLAB 5.0 MAT-file".ljust(116, b" ") + b"\0" * 8 + b"\x00\x01IM"
    with open(path, "wb") as handle:
        handle.write(text)
        if structure:
            ((name, rows),) = columns.items()
            handle.write(compressed(structure_pieces(name, rows)))
            return
        for name, rows in columns.items():
            handle.write(compressed(zeros(name, rows)))


@pytest.mark.slow  # writing 200 M rows takes 10-20 s
def test_a_parquet_bomb_is_refused_from_its_metadata(tmp_path):
    """Before: a 3 MB Parquet file decoded to 10 GB resident before any check."""
    path = tmp_path / "bomb.parquet"
    zeros = pa.array(np.zeros(10_000_000))
    chunk = pa.table({"t": zeros, "u": zeros, "y": zeros})
    with pq.ParquetWriter(path, chunk.schema, compression="zstd") as writer:
        for _ in range(20):
            writer.write_table(chunk, row_group_size=10_000_000)
    del chunk, zeros
    assert os.path.getsize(path) < 10e6
    done = _limited(READ.format(path=str(path), u="u", y="y", t="t"), 1_500_000_000)
    assert done.returncode == 0, done.stderr
    assert "200000000 rows in 20 row group(s)" in done.stdout and "4.47 GiB" in done.stdout


# ---- every reader error one line naming the file ----------------------------------------------


def test_parquet_integers_beyond_2_53_are_refused(tmp_path):
    path = tmp_path / "ns.parquet"
    t = 1_700_000_000_000_000_000 + np.arange(100, dtype=np.int64) * 1_000_000
    pq.write_table(pa.table({"t": t, "u": np.sin(np.arange(100.0)), "y": np.arange(100.0)}), path)
    with pytest.raises(DataError, match=r"ns.parquet: column 't' holds the integer 17000000000"):
        read_log(path, [AxisColumns("a", "u", "y")], time_col="t")


def test_a_parquet_column_name_twice_is_refused(tmp_path):
    path = tmp_path / "twice.parquet"
    table = pa.Table.from_arrays(
        [pa.array(np.arange(50) / 1e3), pa.array(np.ones(50)), pa.array(np.arange(50.0))],
        names=["t", "u", "u"],
    )
    pq.write_table(table, path)
    with pytest.raises(DataError, match=r"twice.parquet: column 'u' appears 2 times"):
        read_log(path, [AxisColumns("a", "u", "t")], time_col="t")


def test_a_truncated_mat_v4_is_one_line(tmp_path):
    path = tmp_path / "v4.mat"
    n = 500
    io.savemat(
        path,
        {
            "t": np.arange(n)[:, None] / 1e3,
            "u": np.sin(np.arange(n))[:, None],
            "y": np.cos(np.arange(n))[:, None],
        },
        format="4",
    )
    data = path.read_bytes()
    path.write_bytes(data[: len(data) - 2000])
    with pytest.raises(DataError, match=r"v4.mat: not a readable MAT file"):
        read_log(path, [AxisColumns("a", "u", "y")], time_col="t")


def test_an_hdf5_file_without_the_matlab_header_is_one_line(tmp_path):
    """Before: with a zero user block, 'unexpected MatReadError ... a bug in smcid'."""
    for name, userblock in (("plain.mat", 0), ("block.mat", 512)):
        path = tmp_path / name
        with h5py.File(path, "w", userblock_size=userblock) as handle:
            for key in ("t", "u", "y"):
                handle[key] = np.arange(100.0)
        result = CliRunner().invoke(
            main,
            ["identify", str(path), "--time-col", "t", "--input-col", "u", "--output-col", "y"],
        )
        assert result.exit_code == 1 and result.stderr.count("\n") == 1, result.output
        assert f"{name}: not a readable MAT file" in result.stderr
        assert "a bug in smcid" not in result.stderr
