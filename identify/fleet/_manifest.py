"""The fleet manifest: one CSV row per log, ``path,robot,recorded_at[,notes]``.

``path`` is the log file, relative to the manifest's folder unless absolute; ``robot`` names
the robot (fleet.json maps it to a model); ``recorded_at`` is an ISO 8601 date or date and time
(``2025-03-01``, ``2025-03-01T06:00:00+01:00``). A time without a UTC offset is taken as UTC,
so that every log has one place on one time line. ``notes`` is free text and may be absent.

The whole manifest is checked before any log is read: a bad row stops the run with one line
that names the manifest, the line (the header is line 1), the column and the value. The
manifest is UTF-8 text (a byte order mark is allowed). A ``path`` is taken as written, blanks
around it dropped, unless the file of the exact field (a quoted name that ends in a blank)
exists; when both exist they are different files and the row is refused as ambiguous. A log
must be a regular file: the fleet reads it twice (its hash, then its data).
"""

from __future__ import annotations

import csv
import io
import os
import stat
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from smcid._common.errors import DataError
from smcid._common.inputs import read_input_bytes
from smcid._common.jsonio import short_repr

REQUIRED_COLUMNS = ("path", "robot", "recorded_at")
OPTIONAL_COLUMNS = ("notes",)
#: Largest manifest read, bytes (a million logs with long paths and notes).
MAX_MANIFEST_BYTES = 512 * 1024**2


@dataclass(frozen=True)
class ManifestEntry:
    """One log of the fleet.

    Attributes
    ----------
    path : pathlib.Path
        The log file (absolute).
    robot : str
        Robot name.
    recorded_at : datetime.datetime
        When the log was recorded, timezone-aware (UTC when the manifest gave no offset).
    notes : str
        Free text ("" when absent).
    line : int
        Line of the manifest (for messages).
    """

    path: Path
    robot: str
    recorded_at: datetime
    notes: str = ""
    line: int = 0

    @property
    def recorded_at_iso(self) -> str:
        """``recorded_at`` in UTC, ISO 8601 with seconds (``2025-03-01T06:00:00+00:00``)."""
        return self.recorded_at.astimezone(UTC).isoformat(timespec="seconds")


def parse_timestamp(text: str) -> datetime:
    """An ISO 8601 date or date-time as an aware datetime (UTC when no offset is given).

    Raises
    ------
    ValueError
        ``text`` is not ISO 8601, or it lies outside the years 1 to 9999 once in UTC.
    """
    value = datetime.fromisoformat(text.strip())
    value = value if value.tzinfo is not None else value.replace(tzinfo=UTC)
    try:
        value.astimezone(UTC)
        value.timestamp()
    except (OverflowError, ValueError, OSError):
        raise ValueError(f"{text!r} lies outside the years 1 to 9999 in UTC") from None
    return value


def read_manifest(path: str | Path) -> tuple[ManifestEntry, ...]:
    """Read and check the manifest.

    Parameters
    ----------
    path : str or pathlib.Path
        The manifest CSV: columns ``path,robot,recorded_at`` and optional ``notes``.

    Returns
    -------
    tuple of ManifestEntry
        One entry per listed log, in file order (blank lines skipped), with the log's absolute
        path and its timezone-aware time (UTC when the row gives no offset).

    Raises
    ------
    DataError
        The manifest is missing, empty, lacks a required column, or a row has an empty or
        missing field, a timestamp that is not ISO 8601, a log file that does not exist, or a
        path already listed on an earlier line.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from smcid.identify.fleet import read_manifest
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (root / "a.csv").write_text("time_s,axis1_u,axis1_y\\n")
    >>> _ = (root / "manifest.csv").write_text(
    ...     "path,robot,recorded_at\\na.csv,cell3-left,2025-03-01T06:00:00\\n")
    >>> (entry,) = read_manifest(root / "manifest.csv")
    >>> entry.robot, entry.recorded_at_iso, entry.path.name, entry.line
    ('cell3-left', '2025-03-01T06:00:00+00:00', 'a.csv', 2)
    """
    path = Path(path)
    if not path.exists():
        raise DataError(f"manifest {path}: no such file")
    rows = _rows(path, read_input_bytes(path, max_bytes=MAX_MANIFEST_BYTES, what="manifest"))
    if not rows or not any(field.strip() for field in rows[0]):
        raise DataError(f"manifest {path}: empty; line 1 must be the header path,robot,recorded_at")
    header = [name.strip() for name in rows[0]]
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise DataError(
            f"manifest {path} line 1: column(s) {', '.join(missing)} missing; found "
            f"{', '.join(header)} (needed: path,robot,recorded_at[,notes])"
        )
    unknown = [c for c in header if c not in (*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS)]
    if unknown:
        raise DataError(
            f"manifest {path} line 1: unknown column(s) {', '.join(map(repr, unknown))} "
            f"(columns: path,robot,recorded_at[,notes])"
        )
    position = {name: header.index(name) for name in header}
    entries: list[ManifestEntry] = []
    first_line: dict[Path, int] = {}
    for line, row in enumerate(rows[1:], start=2):
        if not any(field.strip() for field in row):
            continue
        entry = _entry(path, line, row, position)
        if entry.path in first_line:
            raise DataError(
                f"manifest {path} line {line}: duplicate path {str(entry.path)!r} "
                f"(already on line {first_line[entry.path]})"
            )
        first_line[entry.path] = line
        entries.append(entry)
    if not entries:
        raise DataError(f"manifest {path}: header only, no logs listed")
    return tuple(entries)


def _rows(path: Path, data: bytes) -> list[list[str]]:
    """The manifest's CSV rows; DataError for text that is not UTF-8 or a field too long."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise DataError(
            f"manifest {path} line {line}: byte 0x{data[exc.start]:02x} is not UTF-8 (the "
            f"manifest must be UTF-8 text; save it as UTF-8, e.g. iconv -f latin1 -t utf-8)"
        ) from None
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        return list(reader)
    except csv.Error as exc:
        raise DataError(f"manifest {path} line {reader.line_num}: {exc}") from None


def _log_path(where: str, folder: Path, field: str) -> Path:
    """The log a ``path`` field names: the exact field if such a file exists, else the field
    without its surrounding blanks; DataError when both exist (two different files) or when
    it is not a regular file."""

    def resolved(text: str) -> Path:
        if "\0" in text:
            raise DataError(f"{where}, column 'path': {text!r} holds a NUL character")
        log = Path(text)
        log = log if log.is_absolute() else folder / log
        try:
            return log.resolve()
        except RuntimeError:  # Python 3.11: "Symlink loop from ..."
            raise DataError(
                f"{where}, column 'path': {str(log)!r} is a symlink loop (its links point at "
                f"each other)"
            ) from None

    stripped = resolved(field.strip())
    exact = resolved(field) if field != field.strip() and field else stripped
    if exact != stripped and exact.exists() and stripped.exists():
        raise DataError(
            f"{where}, column 'path': {field!r} names {str(exact)!r}, and without its blanks "
            f"{str(stripped)!r}: both exist; rename one so the manifest is unambiguous"
        )
    log = exact if exact.exists() else stripped
    if not log.exists():
        listed = folder / field.strip()
        if listed.is_symlink():
            raise DataError(
                f"{where}, column 'path': {str(listed)!r} is a symlink to "
                f"{os.readlink(listed)!r}, which does not exist"
            )
        raise DataError(f"{where}, column 'path': log file {str(log)!r} not found")
    mode = log.stat().st_mode
    if stat.S_ISDIR(mode):
        raise DataError(f"{where}, column 'path': {str(log)!r} is a folder, not a log file")
    if not stat.S_ISREG(mode):
        raise DataError(
            f"{where}, column 'path': {str(log)!r} is not a regular file (a FIFO or device): "
            f"the fleet reads each log twice, for its hash and its data; copy it to a file"
        )
    return log


def _entry(path: Path, line: int, row: list[str], position: dict[str, int]) -> ManifestEntry:
    where = f"manifest {path} line {line}"
    if len(row) > len(position):
        raise DataError(
            f"{where}: {len(row)} fields but the header has {len(position)} "
            f"(quote a notes field that contains commas)"
        )
    values = {name: (row[i].strip() if i < len(row) else "") for name, i in position.items()}
    for name in REQUIRED_COLUMNS:
        if not values[name]:
            raise DataError(f"{where}: column {name!r} is empty")
    try:
        recorded_at = parse_timestamp(values["recorded_at"])
    except ValueError as exc:
        beyond = "outside the years" in str(exc)
        raise DataError(
            f"{where}, column 'recorded_at': {short_repr(values['recorded_at'])} is not an "
            + (
                "instant of the years 1 to 9999 in UTC"
                if beyond
                else "ISO 8601 date or date-time (e.g. 2025-03-01 or 2025-03-01T06:00:00+01:00)"
            )
        ) from None
    log = _log_path(where, path.parent, row[position["path"]])
    return ManifestEntry(
        path=log,
        robot=values["robot"],
        recorded_at=recorded_at,
        notes=values.get("notes", ""),
        line=line,
    )
