"""Reading the columns of a CSV log: the header sniffed, the data parsed once by pandas' C
parser, every problem in the file's own words (file line and field, the header is line 1).

Line 1 is the header. It is read here, not by pandas: a UTF-8 byte-order mark is dropped, names
are stripped of blanks, and the delimiter is the first of ``,``, ``;`` and tab that the header
contains, so a semicolon- or tab-separated file (as spreadsheets in many locales write) is read
like a comma-separated one. Lines may end in LF, CRLF or a lone CR. The numbers must use ``.``
as the decimal point: a decimal comma is an error that says so (it shows up as a cell that is
not a number, or, in a comma-separated file, as a row with more fields than the header). A
requested column whose name appears twice in the header is an error (which one is meant is
unknowable).

The data are then read once as float64, all columns when all are needed (then any row with more
fields than the header is an error) or only the needed ones (``usecols``; then extra fields
beyond the header are ignored, except on the first data line). A regular file is given to pandas
by its absolute name, which pandas parses in parallel threads; a stream from its buffer. Blank
lines are kept as empty rows so that data row i is file line i + 2 (the caller's finiteness
check names them); blank lines at the end of the file are dropped.

pandas is imported only here, on the first CSV read: a ``.mat`` or Parquet log never loads it.
"""

from __future__ import annotations

import csv
import io
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

import numpy as np

from smcid._common.errors import DataError, one_line

if TYPE_CHECKING:
    import pandas as pd


def read_csv_columns(path: Path, source: BinaryIO, columns: Sequence[str]) -> dict[str, np.ndarray]:
    """The requested columns of a CSV log as float64 arrays (not yet checked for finiteness).

    Parameters
    ----------
    path : Path
        The log's name, for messages (and for pandas when ``source`` is a regular file).
    source : binary file
        The opened log (:func:`smcid._common.inputs.open_input`); read from its start.
    columns : sequence of str
        Header names of the columns wanted, each once.

    Returns
    -------
    dict of str to ndarray
        One array per requested column, in file order of the rows.

    Raises
    ------
    DataError
        An empty file, a header that is not text, a missing or repeated column, a row with more
        fields than the header, a cell that is not a number: one line naming the file line.
    """
    header = _read_header(path, source)
    positions = _column_positions(path, header, columns)
    used = sorted(set(positions.values()))
    # pandas is imported here, for CSV only: its import is a large part of a short run.
    import pandas as pd

    try:
        # Blank lines are kept (as NaN rows) so that row i is always file line i + 2. usecols is
        # slower than reading every column, so it is used only to skip some; reading every
        # column also makes pandas reject a row with more fields than the header.
        source.seek(0)
        frame = pd.read_csv(
            _parser_input(path, source),
            sep=header.delimiter,
            lineterminator=header.line_end,
            usecols=None if len(used) == len(header.names) else used,
            dtype=np.float64,
            engine="c",
            skip_blank_lines=False,
            encoding="utf-8",
            encoding_errors="replace",
            compression=None,
        )
    except ValueError as exc:
        if isinstance(exc, pd.errors.ParserError):
            raise DataError(f"{path}: {_parser_problem(exc, header)}") from None
        _raise_non_numeric(path, source, header, positions)
        raise DataError(f"{path}: cannot read: {one_line(exc)}") from None
    frame = _drop_trailing_blank_rows(frame)
    if frame.shape[0] == 0:
        raise DataError(f"{path}: header only, no data rows")
    if frame.shape[1] != len(used):
        raise DataError(
            f"{path}: read {frame.shape[1]} columns where the header names {len(used)}: "
            f"malformed header"
        )
    # By position, not name: pandas renames duplicated names.
    arrays = {col: frame.iloc[:, used.index(pos)].to_numpy() for col, pos in positions.items()}
    return arrays


def _parser_input(path: Path, source: BinaryIO) -> str | BinaryIO:
    """What pandas should read: a regular file by its name, which pandas reads in parallel
    threads (through a Python file object it read serially, every 256 KB chunk a fresh
    allocation: about twice as slow), and a stream's buffer as it is.

    The name is made absolute: pandas expands a leading ``~`` and takes ``scheme://`` for a
    URL, so a relative ``~/log.csv`` (a folder named ``~``) would be another file. (With
    ``compression=None`` beside it, a ``.gz`` name is not decompressed either, as through the
    file object.)
    """
    return os.path.abspath(path) if isinstance(source, io.BufferedReader) else source


@dataclass(frozen=True)
class _Header:
    """Column names (stripped, BOM removed), the field delimiter found on line 1, and the line
    end for the parser: ``"\r"`` for a file whose lines end in a lone CR, else None (LF or
    CRLF, which the parser tells apart itself)."""

    names: tuple[str, ...]
    delimiter: str
    line_end: str | None = None


#: Delimiters recognised on the header line, in order of preference.
DELIMITERS = (",", ";", "\t")
HEADER_BYTES = 1 << 20


def _first_lines(source: BinaryIO) -> tuple[bytes, bytes, bytes, str | None]:
    """Line 1, line 2, a look beyond them when line 2 is blank, and the CR-only line end."""
    source.seek(0)
    first = source.readline(HEADER_BYTES)
    cr = first.find(b"\r")
    if cr < 0 or first[cr + 1 : cr + 2] == b"\n":
        second = source.readline(HEADER_BYTES)
        rest = source.read(HEADER_BYTES) if not second.strip() else b"x"
        return first, second, rest, None
    # Lines end in a lone CR (classic Mac): readline found no LF and read ahead.
    source.seek(0)
    head = source.read(2 * HEADER_BYTES).split(b"\r", 2)
    first, second = head[0] + b"\r", head[1] if len(head) > 1 else b""
    rest = head[2] if len(head) > 2 and not second.strip() else b"x"
    return first, second, rest, "\r"


def _read_header(path: Path, source: BinaryIO) -> _Header:
    """Line 1 as column names; the delimiter is the first of DELIMITERS that it contains.

    A UTF-8 byte-order mark is dropped. The first data line must not have more fields than
    the header: a decimal comma in a comma-separated file shows up exactly so.
    """
    first, second, rest, line_end = _first_lines(source)
    try:
        line = first.decode("utf-8-sig")
        data_line = second.decode("utf-8", errors="replace")
    except UnicodeDecodeError as exc:
        raise DataError(
            f"{path} line 1: the header is not UTF-8 text (byte {exc.object[exc.start]:#04x} "
            f"at position {exc.start})"
        ) from None
    if not line.strip():
        if not (second.strip() or rest.strip()):
            raise DataError(f"{path}: file is empty")
        raise DataError(f"{path} line 1: blank; the header with the column names must be line 1")
    if "\0" in line:
        raise DataError(f"{path} line 1: the header holds NUL bytes; not a CSV text file")
    if not line.endswith(("\n", "\r")) and len(first) == HEADER_BYTES:
        raise DataError(f"{path} line 1: longer than {HEADER_BYTES} bytes; not a CSV header")
    delimiter = next((d for d in DELIMITERS if d in line), ",")
    names = tuple(
        name.strip() for name in next(csv.reader([line.rstrip("\r\n")], delimiter=delimiter))
    )
    if data_line.strip():
        fields = next(csv.reader([data_line.rstrip("\r\n")], delimiter=delimiter))
        if len(fields) > len(names):
            raise DataError(
                f"{path} line 2: {len(fields)} fields but the header has {len(names)} "
                f"(delimiter {delimiter!r}; a decimal comma? write numbers with '.')"
            )
    return _Header(names=names, delimiter=delimiter, line_end=line_end)


def _column_positions(path: Path, header: _Header, columns: list[str]) -> dict[str, int]:
    """Position of each requested column in the header; missing or duplicated names are errors."""
    missing = [c for c in columns if c not in header.names]
    if missing:
        raise DataError(
            f"{path}: column(s) {', '.join(map(repr, missing))} not found; "
            f"available: {_names_text(header.names)} (delimiter {header.delimiter!r})"
        )
    positions = {}
    for col in columns:
        where = [i for i, name in enumerate(header.names) if name == col]
        if len(where) > 1:
            raise DataError(
                f"{path} line 1: column {col!r} appears {len(where)} times in the header "
                f"(fields {', '.join(str(i + 1) for i in where)}); names must be unique"
            )
        positions[col] = where[0]
    return positions


def _names_text(names: Sequence[str], width: int = 300) -> str:
    """The header's names for a message: printable ones as they are, others quoted, cut short."""
    text = ", ".join(n if n.isprintable() else repr(n) for n in names)
    return text if len(text) <= width else f"{text[: width - 3]}..."


_FIELDS_PROBLEM = re.compile(r"Expected (\d+) fields in line (\d+), saw (\d+)")


def _parser_problem(exc: Exception, header: _Header) -> str:
    """pandas' tokenizer error in this module's words (file line and field counts)."""
    found = _FIELDS_PROBLEM.search(str(exc))
    if found is None:
        return f"malformed CSV: {one_line(exc)}"
    expected, line, saw = found.groups()
    return (
        f"line {line}: {saw} fields but the header has {expected} "
        f"(delimiter {header.delimiter!r}; a decimal comma? write numbers with '.')"
    )


def _drop_trailing_blank_rows(frame: pd.DataFrame) -> pd.DataFrame:
    """Drop empty lines at the end of the file (kept as all-NaN rows), checking from the end."""
    end = frame.shape[0]
    while end > 0 and frame.iloc[end - 1].isna().all():
        end -= 1
    return frame if end == frame.shape[0] else frame.iloc[:end]


_DECIMAL_COMMA = re.compile(r"^[+-]?\d*,\d+(?:[eE][+-]?\d+)?$")


def _raise_non_numeric(
    path: Path, source: BinaryIO, header: _Header, positions: dict[str, int]
) -> None:
    """Find the first cell that is not a number (slow path, only after a parse failure)."""
    import pandas as pd

    used = sorted(set(positions.values()))
    source.seek(0)
    text = pd.read_csv(
        source,
        sep=header.delimiter,
        lineterminator=header.line_end,
        usecols=used,
        dtype=str,
        engine="c",
        skip_blank_lines=False,
        encoding="utf-8",
        encoding_errors="replace",
    )
    for col, pos in positions.items():
        raw = text.iloc[:, used.index(pos)]
        parsed = pd.to_numeric(raw, errors="coerce")
        bad = np.flatnonzero(parsed.isna().to_numpy() & raw.notna().to_numpy())
        if bad.size:
            row = int(bad[0])
            value = raw.iloc[row]
            hint = (
                " (a decimal comma? write numbers with '.')" if _DECIMAL_COMMA.match(value) else ""
            )
            raise DataError(
                f"{path} line {row + 2}, column {col!r}: {value!r} is not a number{hint}"
            )
