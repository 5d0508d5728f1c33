"""Logs stored as MATLAB ``.mat`` files or Parquet tables: the requested columns as float64.

A ``.mat`` file's variables are the columns (``--time-col t --input-col vir --output-col qm``
name variables): each must be a real numeric vector (n x 1 or 1 x n). Files of version 4 to 7
are read by :func:`scipy.io.loadmat`; version 7.3 files are HDF5 and read by h5py (MATLAB
stores them column-major, which a vector does not care about). A Parquet file's columns are
read by pyarrow, only the requested ones; integer columns are converted to float64 and
missing values (nulls) become NaN, which the caller reports as non-finite cells.

:func:`read_columns` returns the same arrays that the CSV reader would for the same data, so
the validation of :mod:`smcid.identify._logs` (finite values, time steps, units) and therefore the
estimates are identical. Row numbers in messages count data rows from 1.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from smcid._common.errors import DataError, one_line
from smcid._common.extras import require

#: File suffixes (lower case) read by this module, and the kind of file each is.
SUFFIXES = {".mat": "mat", ".parquet": "parquet", ".pq": "parquet"}


def table_kind(path: Path) -> str | None:
    """``"mat"`` or ``"parquet"`` for a file this module reads (by suffix), else None (CSV)."""
    return SUFFIXES.get(path.suffix.lower())


def read_columns(path: Path, columns: Sequence[str]) -> dict[str, np.ndarray]:
    """The named columns (variables) of a ``.mat`` or Parquet file, as 1-D float64 arrays.

    Parameters
    ----------
    path : Path
        A ``.mat`` (v4 to v7.3) or ``.parquet`` / ``.pq`` file.
    columns : sequence of str
        Names of the variables (``.mat``) or columns (Parquet) to read.

    Raises
    ------
    DataError
        Unreadable file, a missing name (the message lists the available ones), a variable that
        is not a real numeric vector, or columns of different lengths.
    """
    kind = table_kind(path)
    if kind == "mat":
        data = _read_mat(path, columns)
    elif kind == "parquet":
        data = _read_parquet(path, columns)
    else:
        raise DataError(f"{path}: suffix {path.suffix!r} is not one of {', '.join(SUFFIXES)}")
    lengths = {name: values.size for name, values in data.items()}
    if len(set(lengths.values())) > 1:
        listed = ", ".join(f"{name!r} has {n}" for name, n in lengths.items())
        raise DataError(f"{path}: the columns differ in length ({listed} rows)")
    if next(iter(lengths.values())) == 0:
        raise DataError(f"{path}: no data rows")
    return data


def _missing(path: Path, columns: Sequence[str], available: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in available]
    if missing:
        raise DataError(
            f"{path}: {what}(s) {', '.join(map(repr, missing))} not found; "
            f"available: {', '.join(available) or 'none'}"
        )


def _vector(path: Path, name: str, values: np.ndarray) -> np.ndarray:
    """A real numeric n x 1 / 1 x n / n array as 1-D float64; DataError otherwise."""
    if values.dtype.kind not in "biuf":
        raise DataError(
            f"{path}: variable {name!r} holds {values.dtype} values (shape {values.shape}); "
            f"a column must be a real numeric vector"
        )
    if values.ndim > 2 or (values.ndim == 2 and min(values.shape) > 1):
        raise DataError(
            f"{path}: variable {name!r} has shape {values.shape}; a column must be a vector "
            f"(n x 1 or 1 x n)"
        )
    return np.ascontiguousarray(values.reshape(-1), dtype=np.float64)


def _read_mat(path: Path, columns: Sequence[str]) -> dict[str, np.ndarray]:
    from scipy.io import loadmat, whosmat

    try:
        available = [name for name, _, _ in whosmat(path)]
    except NotImplementedError:
        # scipy refuses MAT v7.3 (HDF5 inside): read it with h5py.
        return _read_mat_hdf5(path, columns)
    except (ValueError, TypeError, OSError) as exc:
        raise DataError(f"{path}: not a readable MAT file ({one_line(exc)})") from None
    _missing(path, columns, available, "variable")
    contents = loadmat(path, variable_names=list(columns), squeeze_me=False, mat_dtype=False)
    return {name: _vector(path, name, np.asarray(contents[name])) for name in columns}


def _read_mat_hdf5(path: Path, columns: Sequence[str]) -> dict[str, np.ndarray]:
    h5py = require("h5py", extra="formats", purpose=f"{path}: reading a MAT v7.3 (HDF5) file")

    try:
        handle = h5py.File(path, "r")
    except OSError as exc:
        raise DataError(f"{path}: not a readable MAT v7.3 (HDF5) file ({one_line(exc)})") from None
    with handle:
        # MATLAB's own bookkeeping groups start with '#'.
        available = [
            k for k in handle if not k.startswith("#") and isinstance(handle[k], h5py.Dataset)
        ]
        _missing(path, columns, available, "variable")
        out = {}
        for name in columns:
            dataset = handle[name]
            matlab_class = dataset.attrs.get("MATLAB_class", b"double")
            if isinstance(matlab_class, bytes):
                matlab_class = matlab_class.decode("ascii", errors="replace")
            if (
                matlab_class in ("char", "cell", "struct", "logical")
                or dataset.dtype.kind not in "biuf"
            ):
                raise DataError(
                    f"{path}: variable {name!r} is a MATLAB {matlab_class} (shape "
                    f"{dataset.shape}); a column must be a real numeric vector"
                )
            out[name] = _vector(path, name, dataset[()])
    return out


#: Held while a Parquet read has pyarrow's (process-wide) default memory pool swapped.
_POOL_SWAP = threading.Lock()


def _read_parquet(path: Path, columns: Sequence[str]) -> dict[str, np.ndarray]:
    """Into the system allocator, memory-mapped: into pyarrow's default pool (mimalloc) the
    read and the numpy work after it fault in fresh pages again and again; and through
    ParquetFile rather than read_table, whose dataset layer imports pandas. One reader at a
    time swaps the default pool, and puts it back (docs/benchmarks.md: the read's speed)."""
    pa = require("pyarrow", extra="formats", purpose=f"{path}: reading a Parquet log")
    require("pyarrow.parquet", extra="formats", purpose=f"{path}: reading a Parquet log")

    with _POOL_SWAP:
        previous = pa.default_memory_pool()
        pa.set_memory_pool(pa.system_memory_pool())
        try:
            table = _parquet_table(path, columns)
            return {name: _float64_values(table.column(name)) for name in columns}
        finally:
            pa.set_memory_pool(previous)


def _parquet_table(path: Path, columns: Sequence[str]) -> Any:
    """The requested numeric columns of a Parquet file, as a pyarrow Table."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        file = pq.ParquetFile(path, memory_map=True)
        schema = file.schema_arrow
    except (pa.ArrowException, OSError) as exc:
        raise DataError(f"{path}: not a readable Parquet file ({one_line(exc)})") from None
    with file:
        _missing(path, columns, schema.names, "column")
        for name in columns:
            field = schema.field(name)
            if not (pa.types.is_floating(field.type) or pa.types.is_integer(field.type)):
                raise DataError(
                    f"{path}: column {name!r} has type {field.type}; a column must be numeric"
                )
        return file.read(columns=list(dict.fromkeys(columns)))


def _float64_values(chunked: Any) -> np.ndarray:
    """A numeric pyarrow ChunkedArray as one float64 array; nulls become NaN (the caller
    reports them as non-finite cells with their row)."""
    import pyarrow as pa

    if chunked.type != pa.float64():
        chunked = chunked.cast(pa.float64())
    array = chunked.combine_chunks() if chunked.num_chunks != 1 else chunked.chunk(0)
    if array.null_count:
        array = array.fill_null(math.nan)
    # The values buffer itself (to_numpy would import pandas).
    return np.frombuffer(array.buffers()[1], np.float64, count=len(array), offset=8 * array.offset)
