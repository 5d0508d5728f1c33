"""Columns of a MATLAB ``.mat`` log: vectors, columns of a matrix, and Simulink structures.

A column is named by a *reference*:

- ``NAME``: a variable holding a real numeric vector (n x 1 or 1 x n);
- ``NAME:N``: column N, counted from 1 as in MATLAB's ``NAME(:, N)``, of a variable holding an
  n x k matrix (a dSPACE or ``save`` of one matrix ``data``: ``--input-col data:5``), or of the
  signal values of a Simulink "Structure with time" export (the signals' ``values`` side by
  side, in their order);
- ``NAME.FIELD...``: a field of a structure, e.g. ``sig.time``, the time of a Simulink export
  (``--time-col sig.time``), or ``sig.signals.values:2``.

Files of version 4 to 7 are read by :func:`scipy.io.loadmat`; version 7.3 files are HDF5 after
MATLAB's 512-byte header and read by h5py (MATLAB stores an n x k matrix column-major, which
h5py shows as k x n). An HDF5 file without that header is not a MAT file and is refused.

**Bounds before arrays.** The size the requested variables decode to is known from the file
before any is read: for version 4 from its headers, for version 5 by walking each variable's
headers (a compressed one is inflated a block at a time and thrown away: its dimensions and
class, and those of a structure's fields, are counted, never its data kept), for version 7.3
from the datasets' shapes. A file whose requested variables would decode to more than
:data:`MAX_DECODED_BYTES` is refused before any array is made.
"""

from __future__ import annotations

import math
import re
import struct
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from smcid._common.errors import DataError, one_line
from smcid._common.extras import require

#: Largest size the requested variables of a .mat log may decode to, bytes (float64: about
#: 10^8 rows of four columns, as the largest CSV log).
MAX_DECODED_BYTES = 4 * 1024**3
#: Deepest nesting of structures and cells walked.
MAX_DEPTH = 32
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_REFERENCE = re.compile(
    r"(?P<base>[A-Za-z][A-Za-z0-9_]*(?:\.[A-Za-z][A-Za-z0-9_]*)*)(?::(?P<column>[0-9]+))?"
)


@dataclass(frozen=True)
class Reference:
    """A column of a .mat log: a variable, its fields, and a 1-based column (or None)."""

    text: str
    parts: tuple[str, ...]
    column: int | None

    @property
    def variable(self) -> str:
        return self.parts[0]


def parse_reference(path: Path, text: str) -> Reference:
    """``NAME``, ``NAME:N`` or ``NAME.FIELD[:N]`` as a :class:`Reference`; DataError else."""
    match = _REFERENCE.fullmatch(text)
    if match is None:
        raise DataError(
            f"{path}: {text!r} is not a MATLAB variable reference (NAME, NAME:N for column N "
            f"of a matrix, counted from 1, or NAME.FIELD for a structure's field)"
        )
    column = match["column"]
    if column is not None and int(column) < 1:
        raise DataError(f"{path}: {text!r}: columns count from 1, as in MATLAB")
    return Reference(text, tuple(match["base"].split(".")), None if column is None else int(column))


def read_mat(path: Path, columns: Sequence[str]) -> dict[str, np.ndarray]:
    """The columns ``columns`` (references) of a .mat file, as 1-D float64 arrays.

    Raises
    ------
    DataError
        Not a readable MAT file (truncated, an HDF5 file without MATLAB's header), a missing
        variable or field (the available ones listed), a reference to something that is not a
        real numeric vector or a column of a matrix, or requested variables that would decode
        to more than :data:`MAX_DECODED_BYTES`.
    """
    references = [parse_reference(path, name) for name in columns]
    version = _version(path)
    if version == "7.3":
        return _read_hdf5(path, references)
    from scipy.io import loadmat, whosmat

    try:
        listed = whosmat(path)
    except Exception as exc:  # scipy raises several types for a damaged file
        raise DataError(f"{path}: not a readable MAT file ({one_line(exc)})") from None
    available = {name: (shape, kind) for name, shape, kind in listed}
    _check_names(path, references, available)
    wanted = sorted({r.variable for r in references})
    if version == "4":
        sizes = {name: 8 * math.prod(available[name][0]) for name in wanted}
    else:
        sizes = _mat5_decoded_bytes(path, wanted)
    _check_size(path, sizes)
    try:
        contents = loadmat(path, variable_names=wanted, simplify_cells=True, mat_dtype=False)
    except Exception as exc:  # truncated or corrupt data behind valid headers
        raise DataError(f"{path}: not a readable MAT file ({one_line(exc)})") from None
    missing = [name for name in wanted if name not in contents]
    if missing:
        raise DataError(
            f"{path}: variable(s) {', '.join(map(repr, missing))} listed but unreadable "
            f"(the file is truncated?)"
        )
    return {r.text: _resolve(path, r, contents[r.variable]) for r in references}


def _version(path: Path) -> str:
    """``"4"``, ``"5"`` (versions 5 to 7) or ``"7.3"`` from the file's first bytes."""
    with path.open("rb") as handle:
        head = handle.read(128)
        if head.startswith(_HDF5_SIGNATURE):
            raise DataError(
                f"{path}: not a readable MAT file (an HDF5 file without MATLAB's 512-byte "
                f"header): save it from MATLAB (save -v7.3), or as Parquet or CSV"
            )
        if len(head) == 128 and head[124:126] in (b"\x00\x02", b"\x02\x00"):
            handle.seek(512)
            if handle.read(8) == _HDF5_SIGNATURE:
                return "7.3"
    if len(head) < 20:
        raise DataError(f"{path}: not a readable MAT file ({len(head)} bytes, too short)")
    if len(head) >= 128 and head[:6] == b"MATLAB" and head[124:126] in (b"\x00\x01", b"\x01\x00"):
        return "5"
    if 0 in head[:4]:
        return "4"
    raise DataError(f"{path}: not a readable MAT file (no MATLAB header, and not version 4)")


def _check_names(
    path: Path, references: Sequence[Reference], available: dict[str, tuple[Any, str]]
) -> None:
    missing = sorted({r.variable for r in references if r.variable not in available})
    if missing:
        listed = ", ".join(
            f"{name} ({'x'.join(map(str, shape))} {kind})"
            for name, (shape, kind) in available.items()
        )
        raise DataError(
            f"{path}: variable(s) {', '.join(map(repr, missing))} not found; "
            f"available: {listed or 'none'}"
        )


def _check_size(path: Path, sizes: dict[str, int]) -> None:
    total = sum(sizes.values())
    if total > MAX_DECODED_BYTES:
        listed = ", ".join(f"{name} {n / 2**30:.3g} GiB" for name, n in sizes.items())
        raise DataError(
            f"{path}: the variables requested would decode to {total / 2**30:.3g} GiB "
            f"({listed}), more than the {MAX_DECODED_BYTES / 2**30:g} GiB a log may hold"
        )


# ---- resolving a reference ---------------------------------------------------------------------


def _is_simulink(value: Any) -> bool:
    """A Simulink "Structure with time" (or without): a struct with ``signals`` holding
    ``values`` (one signal, or a struct array of them)."""
    if not isinstance(value, dict) or "signals" not in value:
        return False
    signals = value["signals"]
    entries = signals if isinstance(signals, list) else [signals]
    return bool(entries) and all(isinstance(s, dict) and "values" in s for s in entries)


def _signal_matrix(path: Path, ref: Reference, value: dict[str, Any]) -> np.ndarray:
    """The values of a Simulink structure's signals side by side, one column per channel."""
    signals = value["signals"]
    blocks = []
    for signal in signals if isinstance(signals, list) else [signals]:
        values = np.asarray(signal["values"])
        if values.ndim == 1:
            values = values[:, None]
        if values.ndim != 2:
            raise DataError(
                f"{path}: {ref.text!r}: a signal of {'.'.join(ref.parts)} has values of shape "
                f"{values.shape}; only scalar or vector signals (n x k) are columns"
            )
        blocks.append(values)
    rows = {b.shape[0] for b in blocks}
    if len(rows) > 1:
        raise DataError(f"{path}: {ref.text!r}: the signals differ in length ({sorted(rows)})")
    return np.hstack(blocks)


def _field(path: Path, ref: Reference, value: Any, index: int) -> Any:
    name = ref.parts[index]
    where = ".".join(ref.parts[:index])
    if isinstance(value, list):
        raise DataError(
            f"{path}: {ref.text!r}: {where} is a structure array of {len(value)}; name a "
            f"column of its signals as {ref.parts[0]}:N"
        )
    if not isinstance(value, dict):
        raise DataError(f"{path}: {ref.text!r}: {where} is not a structure (no field {name!r})")
    if name not in value:
        raise DataError(
            f"{path}: {ref.text!r}: {where} has no field {name!r}; fields: "
            f"{', '.join(value) or 'none'}"
        )
    return value[name]


def _resolve(path: Path, ref: Reference, value: Any) -> np.ndarray:
    for index in range(1, len(ref.parts)):
        value = _field(path, ref, value, index)
    if _is_simulink(value):
        if ref.column is None:
            raise DataError(
                f"{path}: {ref.text!r} is a Simulink structure: name its time "
                f"{ref.text}.time and its signal columns {ref.text}:1, {ref.text}:2, ..."
            )
        return matrix_column(path, ref, _signal_matrix(path, ref, value))
    if isinstance(value, dict | list):
        raise DataError(
            f"{path}: {ref.text!r} is a structure or cell; name one of its numeric fields "
            f"({ref.text}.FIELD)"
        )
    values = np.asarray(value)
    if ref.column is not None:
        return matrix_column(path, ref, values)
    return vector(path, ref.text, values)


def vector(path: Path, name: str, values: np.ndarray) -> np.ndarray:
    """A real numeric n x 1 / 1 x n / n array as 1-D float64; DataError otherwise."""
    if values.dtype.kind not in "biuf":
        raise DataError(
            f"{path}: variable {name!r} holds {values.dtype} values (shape {values.shape}); "
            f"a column must be a real numeric vector"
        )
    if values.ndim > 2 or (values.ndim == 2 and min(values.shape) > 1):
        hint = ""
        if values.ndim == 2:
            hint = f"; name a column of the matrix as {name}:1 to {name}:{values.shape[1]}"
        raise DataError(
            f"{path}: variable {name!r} has shape {values.shape}; a column must be a vector "
            f"(n x 1 or 1 x n){hint}"
        )
    return np.ascontiguousarray(values.reshape(-1), dtype=np.float64)


def matrix_column(path: Path, ref: Reference, values: np.ndarray) -> np.ndarray:
    """Column ``ref.column`` (from 1) of the n x k matrix ``values``, as float64."""
    if values.ndim == 1:
        values = values[:, None]
    _check_column(path, ref, values.shape, values.dtype)
    return np.ascontiguousarray(values[:, ref.column - 1], dtype=np.float64)


def _check_column(path: Path, ref: Reference, shape: tuple[int, ...], dtype: np.dtype) -> None:
    """DataError unless column ``ref.column`` of a real n x k matrix of ``shape`` exists and
    the matrix holds its signals in columns (more rows than columns)."""
    name = ".".join(ref.parts)
    if dtype.kind not in "biuf":
        raise DataError(
            f"{path}: {ref.text!r}: {name} holds {dtype} values; a column must be real numbers"
        )
    if len(shape) != 2:
        raise DataError(f"{path}: {ref.text!r}: {name} has shape {shape}, not n x k")
    rows, cols = shape
    if ref.column > cols:
        raise DataError(
            f"{path}: {ref.text!r}: {name} is {rows} x {cols}: it has no column {ref.column}"
        )
    if cols > rows:
        raise DataError(
            f"{path}: {ref.text!r}: {name} is {rows} x {cols}, more columns than rows: are its "
            f"signals in rows? Transpose it ({name} = {name}.') so that each column is one"
        )


# ---- version 5: the size a variable decodes to, from its headers -------------------------------

_MI_INT8, _MI_INT32, _MI_UINT32, _MI_MATRIX, _MI_COMPRESSED = 1, 5, 6, 14, 15
_MX_CELL, _MX_STRUCT, _MX_OBJECT, _MX_SPARSE = 1, 2, 3, 5
#: Bytes of one inflated block while walking a compressed variable.
_BLOCK = 1 << 20


class _Region:
    """Sequential reads of ``nbytes`` of a file from its position; ``pos`` counts them."""

    def __init__(self, handle: BinaryIO, nbytes: int):
        self._handle, self._left = handle, nbytes
        self.pos = 0

    def read(self, n: int) -> bytes:
        data = self._handle.read(min(n, self._left))
        self._left -= len(data)
        self.pos += len(data)
        if len(data) < n:
            raise EOFError("the variable ends early")
        return data

    def skip(self, n: int) -> None:
        if n > self._left:
            raise EOFError("the variable ends early")
        self._handle.seek(n, 1)
        self._left -= n
        self.pos += n


class _Inflated:
    """Sequential reads of a zlib-compressed region, inflated a block at a time (what is
    skipped is inflated and dropped, never kept); ``pos`` counts the inflated bytes."""

    def __init__(self, handle: BinaryIO, nbytes: int):
        self._source = _Region(handle, nbytes)
        self._left = nbytes
        self._inflate = zlib.decompressobj()
        self._buffer = b""
        self.pos = 0

    def _more(self) -> None:
        data = self._inflate.unconsumed_tail
        if not data:
            if self._left <= 0:
                raise EOFError("the compressed variable ends early")
            data = self._source.read(min(_BLOCK, self._left))
            self._left -= len(data)
        self._buffer += self._inflate.decompress(data, _BLOCK)

    def read(self, n: int) -> bytes:
        while len(self._buffer) < n:
            self._more()
        data, self._buffer = self._buffer[:n], self._buffer[n:]
        self.pos += n
        return data

    def skip(self, n: int) -> None:
        while n > 0:
            if not self._buffer:
                self._more()
            taken = min(n, len(self._buffer))
            self._buffer = self._buffer[taken:]
            self.pos += taken
            n -= taken


class _Walker:
    """The decoded size of MAT v5 matrices from their headers, their data skipped."""

    def __init__(self, endian: str):
        self.endian = endian

    def tag(self, stream: Any) -> tuple[int, int, bytes | None]:
        """(type, bytes, data of a small element or None): a small element holds its data
        in the tag's second word."""
        first, second = struct.unpack(self.endian + "II", stream.read(8))
        if first >> 16:
            return first & 0xFFFF, first >> 16, struct.pack(self.endian + "I", second)
        return first, second, None

    def element(self, stream: Any) -> bytes:
        """The data of the next element (its padding to 8 bytes skipped)."""
        _, nbytes, small = self.tag(stream)
        if small is not None:
            return small[:nbytes]
        data = stream.read(nbytes)
        stream.skip(-nbytes % 8)
        return data

    def matrix(
        self, stream: Any, nbytes: int, depth: int, wanted: set[str] | None = None
    ) -> tuple[str, int]:
        """Name and decoded bytes of the miMATRIX element of ``nbytes`` at the stream; the
        stream is left after it, except at the top level (``depth`` 0), where the caller seeks
        past it: a variable not ``wanted`` is left at its name, a numeric one at its header,
        and a structure's walk stops once it exceeds :data:`MAX_DECODED_BYTES`."""
        if depth > MAX_DEPTH:
            raise DataError(f"structures or cells nested deeper than {MAX_DEPTH}")
        start = stream.pos
        word = struct.unpack(self.endian + "I", self.element(stream)[:4])[0]
        mclass, complex_ = word & 0xFF, bool(word & 0x0800)
        dims_data = self.element(stream)
        dims = struct.unpack(f"{self.endian}{len(dims_data) // 4}i", dims_data)
        name = self.element(stream).rstrip(b"\0").decode("ascii", errors="replace")
        count = math.prod(max(d, 0) for d in dims)
        if depth == 0 and wanted is not None and name not in wanted:
            return name, 0
        if mclass in (_MX_CELL, _MX_STRUCT, _MX_OBJECT):
            if mclass == _MX_OBJECT:
                self.element(stream)  # the class name
            children = count
            if mclass != _MX_CELL:
                width = struct.unpack(self.endian + "i", self.element(stream)[:4])[0]
                children *= len(self.element(stream)) // width if width > 0 else 0
            total = 0
            for _ in range(children):
                total += self.child(stream, depth)
                if total > MAX_DECODED_BYTES:
                    return name, total
        elif mclass == _MX_SPARSE:
            total = 8 * nbytes  # stored index and values: at most this much decoded
        else:
            total = 8 * count * (2 if complex_ else 1)
            if total > MAX_DECODED_BYTES:
                return name, total
        if depth > 0:
            stream.skip(nbytes - (stream.pos - start))
        return name, total

    def child(self, stream: Any, depth: int) -> int:
        """Decoded bytes of the next element of a cell or structure (a miMATRIX)."""
        kind, nbytes, _ = self.tag(stream)
        if kind != _MI_MATRIX:
            raise DataError(f"a structure or cell element of type {kind}, not a matrix")
        if nbytes == 0:
            return 0
        _, size = self.matrix(stream, nbytes, depth + 1)
        stream.skip(-nbytes % 8)
        return size


def _mat5_decoded_bytes(path: Path, names: Iterable[str]) -> dict[str, int]:
    """The bytes each of the top-level variables ``names`` decodes to (8 per element)."""
    wanted = set(names)
    sizes: dict[str, int] = {}
    with path.open("rb") as handle:
        header = handle.read(128)
        endian = "<" if header[126:128] == b"IM" else ">"
        walker = _Walker(endian)
        while wanted - sizes.keys():
            tag = handle.read(8)
            if len(tag) < 8:
                break
            kind, nbytes = struct.unpack(endian + "II", tag)
            start = handle.tell()
            name, size = "", 0
            try:
                if kind == _MI_COMPRESSED:
                    stream = _Inflated(handle, nbytes)
                    inner_kind, inner_bytes, _ = walker.tag(stream)
                    if inner_kind != _MI_MATRIX:
                        raise DataError(f"a compressed element of type {inner_kind}")
                    name, size = walker.matrix(stream, inner_bytes, 0, wanted)
                elif kind == _MI_MATRIX:
                    name, size = walker.matrix(_Region(handle, nbytes), nbytes, 0, wanted)
            except (EOFError, struct.error, zlib.error) as exc:
                raise DataError(f"{path}: not a readable MAT file ({one_line(exc)})") from None
            except DataError as exc:
                raise DataError(f"{path}: not a readable MAT file ({exc})") from None
            if name in wanted:
                sizes[name] = size
            handle.seek(start + nbytes + (0 if kind == _MI_COMPRESSED else -nbytes % 8))
    return sizes


# ---- version 7.3 (HDF5) ------------------------------------------------------------------------


def _read_hdf5(path: Path, references: Sequence[Reference]) -> dict[str, np.ndarray]:
    h5py = require("h5py", extra="formats", purpose=f"{path}: reading a MAT v7.3 (HDF5) file")
    try:
        handle = h5py.File(path, "r")
    except OSError as exc:
        raise DataError(f"{path}: not a readable MAT v7.3 (HDF5) file ({one_line(exc)})") from None
    with handle:
        # MATLAB's own bookkeeping groups start with '#'.
        available = {k: handle[k] for k in handle if not k.startswith("#")}
        missing = sorted({r.variable for r in references if r.variable not in available})
        if missing:
            raise DataError(
                f"{path}: variable(s) {', '.join(map(repr, missing))} not found; "
                f"available: {', '.join(available) or 'none'}"
            )
        datasets = {r.text: _hdf5_dataset(path, r, available[r.variable], h5py) for r in references}
        _check_size(path, {text: 8 * math.prod(d.shape) for text, d in datasets.items()})
        return {ref.text: _hdf5_values(path, ref, datasets[ref.text]) for ref in references}


def _matlab_class(node: Any) -> str:
    value = node.attrs.get("MATLAB_class", b"double")
    return value.decode("ascii", errors="replace") if isinstance(value, bytes) else str(value)


def _hdf5_dataset(path: Path, ref: Reference, node: Any, h5py: Any) -> Any:
    """The dataset a reference names (a Simulink structure's ``signals.values`` for ``:N``)."""
    for index in range(1, len(ref.parts)):
        name = ref.parts[index]
        where = ".".join(ref.parts[:index])
        if not isinstance(node, h5py.Group):
            raise DataError(f"{path}: {ref.text!r}: {where} is not a structure")
        if name not in node:
            raise DataError(
                f"{path}: {ref.text!r}: {where} has no field {name!r}; fields: "
                f"{', '.join(node) or 'none'}"
            )
        node = node[name]
    if isinstance(node, h5py.Group):
        signals = node.get("signals")
        if ref.column is not None and isinstance(signals, h5py.Group) and "values" in signals:
            node = signals["values"]
        else:
            raise DataError(
                f"{path}: {ref.text!r} is a structure; name a numeric field of it "
                f"({ref.text}.FIELD), or a column of a Simulink structure's signals "
                f"({ref.text}:N)"
            )
    matlab_class = _matlab_class(node)
    if matlab_class in ("char", "cell", "struct", "logical") or node.dtype.kind not in "biuf":
        raise DataError(
            f"{path}: variable {ref.text!r} is a MATLAB {matlab_class} (shape {node.shape}); "
            f"a column must be a real numeric vector"
        )
    return node


def _hdf5_values(path: Path, ref: Reference, dataset: Any) -> np.ndarray:
    if ref.column is None:
        return vector(path, ref.text, dataset[()])
    # MATLAB writes an n x k matrix column-major: h5py shows it k x n, and reads one row of it.
    shape = tuple(dataset.shape)
    if len(shape) == 1:
        shape = (1, shape[0])
    _check_column(path, ref, shape[::-1], dataset.dtype)
    row = dataset[ref.column - 1] if len(dataset.shape) == 2 else dataset[()]
    return np.ascontiguousarray(row, dtype=np.float64)
