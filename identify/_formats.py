"""Logs stored as MATLAB ``.mat`` files or Parquet tables: the requested columns as float64.

A ``.mat`` file's columns are variables, columns of a matrix variable (``data:5``) or fields
of a structure such as a Simulink export (``sig.time``, ``sig:2``): :mod:`smcid.identify._matfile`.
A Parquet file's columns are read by pyarrow, only the requested ones; integer columns are
converted to float64 (exactly: an integer beyond 2^53 is refused) and missing values (nulls)
become NaN, which the caller reports as non-finite cells. Before any column is decoded, the
file's metadata bound what it decodes to: the rows of its row groups times the requested
columns, at 8 bytes each, at most :data:`MAX_DECODED_BYTES`.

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
#: Largest size the requested columns may decode to, bytes (float64: about 10^8 rows of four
#: columns, as the largest CSV log).
MAX_DECODED_BYTES = 4 * 1024**3
#: Integers up to this size in magnitude are exact in float64.
EXACT_INTEGER = 2**53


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
        from ._matfile import read_mat

        data = read_mat(path, columns)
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
            return {name: _float64_values(path, name, table.column(name)) for name in columns}
        finally:
            pa.set_memory_pool(previous)


def _parquet_table(path: Path, columns: Sequence[str]) -> Any:
    """The requested numeric columns of a Parquet file, as a pyarrow Table, after the bounds
    and types its metadata give are checked."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        file = pq.ParquetFile(path, memory_map=True)
        schema = file.schema_arrow
        rows = [file.metadata.row_group(i).num_rows for i in range(file.metadata.num_row_groups)]
    except (pa.ArrowException, OSError) as exc:
        raise DataError(f"{path}: not a readable Parquet file ({one_line(exc)})") from None
    with file:
        _missing(path, columns, schema.names, "column")
        wanted = list(dict.fromkeys(columns))
        for name in wanted:
            count = len(schema.get_all_field_indices(name))
            if count > 1:
                raise DataError(
                    f"{path}: column {name!r} appears {count} times in the file; a log's "
                    f"columns need unique names"
                )
            field = schema.field(name)
            if not (pa.types.is_floating(field.type) or pa.types.is_integer(field.type)):
                raise DataError(
                    f"{path}: column {name!r} has type {field.type}; a column must be numeric"
                )
        decoded = 8 * sum(rows) * len(wanted)
        if decoded > MAX_DECODED_BYTES or any(n < 0 for n in rows):
            raise DataError(
                f"{path}: {sum(rows)} rows in {len(rows)} row group(s): the {len(wanted)} "
                f"column(s) requested would decode to {decoded / 2**30:.3g} GiB, more than the "
                f"{MAX_DECODED_BYTES / 2**30:g} GiB a log may hold"
            )
        try:
            table = file.read(columns=wanted)
        except (pa.ArrowException, OSError) as exc:
            raise DataError(f"{path}: not a readable Parquet file ({one_line(exc)})") from None
        if table.num_rows != sum(rows):
            raise DataError(
                f"{path}: {table.num_rows} rows read, {sum(rows)} in the metadata (damaged)"
            )
        return table


def _float64_values(path: Path, name: str, chunked: Any) -> np.ndarray:
    """A numeric pyarrow ChunkedArray as one float64 array; nulls become NaN (the caller
    reports them as non-finite cells with their row). An integer column is converted exactly
    or refused: an integer beyond 2^53 has no float64 of its own."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if pa.types.is_integer(chunked.type) and len(chunked):
        low, high = pc.min_max(chunked).values()
        extreme = max(abs(low.as_py() or 0), abs(high.as_py() or 0))
        if extreme > EXACT_INTEGER:
            raise DataError(
                f"{path}: column {name!r} holds the integer {extreme}, beyond 2^53 = "
                f"{EXACT_INTEGER}: it has no exact float64 (a time stamp in ns? store it in s, "
                f"ms or us)"
            )
    if chunked.type != pa.float64():
        chunked = chunked.cast(pa.float64())
    array = chunked.combine_chunks() if chunked.num_chunks != 1 else chunked.chunk(0)
    if array.null_count:
        array = array.fill_null(math.nan)
    # The values buffer itself (to_numpy would import pandas).
    return np.frombuffer(array.buffers()[1], np.float64, count=len(array), offset=8 * array.offset)
