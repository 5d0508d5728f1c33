""".mat (v4, v5, v7.3) and Parquet logs read like the CSV of the same data
(smcid.identify._formats)."""

import dataclasses

import h5py
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from scipy import io, signal

from smcid._common.errors import DataError
from smcid.identify._estimate import identify_logs
from smcid.identify._logs import AxisColumns, read_log

AXIS = [AxisColumns("axis1", "vir", "qm")]


def write_mat73(path, columns):
    """A MAT v7.3 file as MATLAB writes it: HDF5 after a 512-byte header, vectors as 1 x n."""
    with h5py.File(path, "w", userblock_size=512) as handle:
        for name, values in columns.items():
            dataset = handle.create_dataset(name, data=np.asarray(values)[None, :])
            dataset.attrs["MATLAB_class"] = np.bytes_("double")
    text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5"
    header = text.ljust(116, b" ") + b"\0" * 8 + b"\x00\x02" + b"IM"
    with open(path, "r+b") as handle:
        handle.write(header)


def write_all_formats(tmp_path, columns):
    """The same columns as CSV, MAT v4, v5, v7.3 and Parquet; the paths by format."""
    paths = {}
    paths["csv"] = tmp_path / "log.csv"
    # repr-precision text: the CSV holds exactly the same doubles
    pd.DataFrame(columns).to_csv(paths["csv"], index=False, float_format="%.17g")
    for fmt in ("4", "5"):
        paths[f"mat{fmt}"] = tmp_path / f"log_v{fmt}.mat"
        io.savemat(paths[f"mat{fmt}"], {k: v[:, None] for k, v in columns.items()}, format=fmt)
    paths["mat73"] = tmp_path / "log_v73.mat"
    write_mat73(paths["mat73"], columns)
    paths["parquet"] = tmp_path / "log.parquet"
    pq.write_table(pa.table(columns), paths["parquet"])
    return paths


@pytest.fixture(scope="module")
def logged(sim, tmp_path_factory):
    rng = np.random.default_rng(11)
    u = signal.sosfiltfilt(
        signal.butter(4, 25.0, fs=1000.0, output="sos"), rng.standard_normal(6000)
    )
    q = np.round(sim.zoh_position(u, J=0.02, B=0.3) * 2e4) / 2e4
    columns = {"t": np.arange(u.size) / 1000.0, "vir": u, "qm": q}
    return write_all_formats(tmp_path_factory.mktemp("formats"), columns)


@pytest.mark.parametrize("fmt", ["mat4", "mat5", "mat73", "parquet"])
def test_mat_and_parquet_logs_give_the_csv_estimates(logged, fmt):
    reference = read_log(logged["csv"], AXIS, time_col="t")
    logs = read_log(logged[fmt], AXIS, time_col="t")
    np.testing.assert_array_equal(logs[0].u, reference[0].u)
    np.testing.assert_array_equal(logs[0].y, reference[0].y)
    assert dataclasses.replace(logs[0], u=None, y=None) == dataclasses.replace(
        reference[0], u=None, y=None
    )
    assert identify_logs(logs).to_dict() == identify_logs(reference).to_dict()


def test_a_missing_variable_lists_the_available_ones(logged):
    with pytest.raises(DataError, match=r"variable\(s\) 'q2' not found; available: .*vir"):
        read_log(logged["mat5"], [AxisColumns("a", "vir", "q2")], time_col="t")
    with pytest.raises(DataError, match=r"variable\(s\) 'q2' not found; available: .*qm"):
        read_log(logged["mat73"], [AxisColumns("a", "vir", "q2")], time_col="t")
    with pytest.raises(DataError, match=r"column\(s\) 'q2' not found; available: t, vir, qm"):
        read_log(logged["parquet"], [AxisColumns("a", "vir", "q2")], time_col="t")


def test_a_matrix_variable_is_refused(tmp_path):
    path = tmp_path / "m.mat"
    io.savemat(path, {"t": np.arange(5.0), "vir": np.ones((5, 2)), "qm": np.arange(5.0)})
    with pytest.raises(DataError, match=r"'vir' has shape \(5, 2\); a column must be a vector"):
        read_log(path, AXIS, time_col="t")


def test_a_text_variable_is_refused(tmp_path):
    path = tmp_path / "m.mat"
    io.savemat(path, {"t": np.arange(5.0), "vir": "volts", "qm": np.arange(5.0)})
    with pytest.raises(DataError, match=r"'vir' holds <U5 values"):
        read_log(path, AXIS, time_col="t")
    path73 = tmp_path / "m73.mat"
    write_mat73(path73, {"t": np.arange(5.0), "qm": np.arange(5.0)})
    with h5py.File(path73, "a") as handle:
        handle.create_dataset("vir", data=np.array([[118, 111]], dtype=np.uint16))
        handle["vir"].attrs["MATLAB_class"] = np.bytes_("char")
    with pytest.raises(DataError, match=r"'vir' is a MATLAB char"):
        read_log(path73, AXIS, time_col="t")


def test_columns_of_different_lengths_are_refused(tmp_path):
    path = tmp_path / "m.mat"
    io.savemat(path, {"t": np.arange(5.0), "vir": np.arange(4.0), "qm": np.arange(5.0)})
    with pytest.raises(DataError, match=r"differ in length \('t' has 5, 'vir' has 4"):
        read_log(path, AXIS, time_col="t")


def test_a_parquet_null_is_a_non_finite_cell_with_its_row(tmp_path):
    path = tmp_path / "n.parquet"
    table = pa.table(
        {
            "t": np.arange(50) / 1e3,
            "vir": pa.array([1.0] * 20 + [None] + [2.0] * 29),
            "qm": np.arange(50.0),
        }
    )
    pq.write_table(table, path)
    with pytest.raises(DataError, match=r"row 21, column 'vir': value nan is not finite"):
        read_log(path, AXIS, time_col="t")


def test_integer_parquet_columns_are_read_as_float(tmp_path):
    path = tmp_path / "i.parquet"
    counts = np.arange(100, dtype=np.int64) ** 2
    pq.write_table(
        pa.table({"t": np.arange(100) / 1e3, "vir": np.sin(np.arange(100.0)), "qm": counts}), path
    )
    (log,) = read_log(path, AXIS, time_col="t")
    assert log.y.dtype == np.float64 and log.y[-1] == 99.0**2


def test_a_string_parquet_column_is_refused(tmp_path):
    path = tmp_path / "s.parquet"
    pq.write_table(pa.table({"t": [0.0, 1.0], "vir": ["a", "b"], "qm": [0.0, 1.0]}), path)
    with pytest.raises(DataError, match=r"column 'vir' has type string; a column must be numeric"):
        read_log(path, AXIS, time_col="t")


def test_time_errors_name_the_row(tmp_path):
    path = tmp_path / "d.parquet"
    t = np.arange(40) / 1e3
    t[10] = t[9]
    pq.write_table(pa.table({"t": t, "vir": np.sin(t * 50), "qm": np.cos(t * 40)}), path)
    with pytest.raises(DataError, match=r"row 11, column 't': duplicated time"):
        read_log(path, AXIS, time_col="t")


@pytest.mark.parametrize("suffix", [".mat", ".parquet"])
def test_an_unreadable_file_is_a_data_error(tmp_path, suffix):
    path = tmp_path / f"bad{suffix}"
    path.write_bytes(b"this is not a binary log at all" * 10)
    with pytest.raises(DataError, match=r"not a readable (MAT|Parquet) file"):
        read_log(path, AXIS, time_col="t")


@pytest.mark.parametrize(("fmt", "absent"), [("csv", ["scipy"]), ("parquet", ["pandas", "scipy"])])
def test_identify_imports_neither_scipy_nor_for_a_table_pandas(logged, fmt, absent):
    """Start-up is part of every identification: scipy (0.2 s and more) stays off the IDIM
    path, and pandas (0.3 s) off the Parquet one (pyarrow's read_table would import it)."""
    import subprocess
    import sys
    from pathlib import Path

    script = (
        "import sys, cli\n"
        f"args = ['identify', {str(logged[fmt])!r}, '--time-col', 't', '--input-col', 'vir',"
        " '--output-col', 'qm', '-o', '-']\n"
        "try:\n    cli.main(args, standalone_mode=False)\nexcept Exception:\n    pass\n"
        f"print([m for m in {absent!r} if m in sys.modules])\n"
    )
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", script], cwd=root, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert '"schema": "smcid.model/1"' in out.stdout
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_an_empty_parquet_table_has_no_data_rows(tmp_path):
    path = tmp_path / "e.parquet"
    empty = pa.array([], pa.float64())
    pq.write_table(pa.table({"t": empty, "vir": empty, "qm": empty}), path)
    with pytest.raises(DataError, match=r"e\.parquet: no data rows"):
        read_log(path, AXIS, time_col="t")


def test_parquet_row_groups_float32_and_nulls_read_value_for_value(tmp_path):
    """Several row groups (chunks joined), a float32 column (cast) and a null in a later group
    (filled with NaN): the values the file holds, in order."""
    path = tmp_path / "g.parquet"
    n = 1000
    rng = np.random.default_rng(3)
    u = rng.standard_normal(n)
    q = rng.standard_normal(n).astype(np.float32)
    table = pa.table({"t": np.arange(n) / 1e3, "vir": u, "qm": q})
    pq.write_table(table, path, row_group_size=128)
    (log,) = read_log(path, AXIS, time_col="t")
    np.testing.assert_array_equal(log.u, u)
    np.testing.assert_array_equal(log.y, q.astype(np.float64))
    with_null = table.set_column(1, "vir", pa.array([*u[:700], None, *u[701:]]))
    pq.write_table(with_null, path, row_group_size=128)
    with pytest.raises(DataError, match=r"row 701, column 'vir': value nan is not finite"):
        read_log(path, AXIS, time_col="t")


def test_parquet_reads_in_threads_leave_pyarrows_default_pool_as_it_was(logged):
    """Each read swaps the process-wide default pool for the system one and puts it back: reads
    in parallel threads must not leave the swap behind (nor see another's)."""
    from concurrent.futures import ThreadPoolExecutor

    before = pa.default_memory_pool().backend_name
    reference = read_log(logged["parquet"], AXIS, time_col="t")[0]
    with ThreadPoolExecutor(4) as pool:
        logs = list(
            pool.map(lambda _: read_log(logged["parquet"], AXIS, time_col="t")[0], range(8))
        )
    assert pa.default_memory_pool().backend_name == before
    assert all(np.array_equal(log.y, reference.y) for log in logs)
