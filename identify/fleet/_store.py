"""The fleet database: SQLite in WAL mode, written by one process, one transaction per batch.

Tables (the schema is ``smcid.fleet-db/1``, in ``meta``):

``logs``
    One row per identified log, keyed by the SHA-256 of its bytes (``content_hash``): path,
    robot, model, ``recorded_at`` (ISO 8601, UTC) and ``recorded_at_s`` (Unix time, s), notes,
    samples, rate, the smcid version and ``identified_at`` (UTC, when the row was written).
``estimates``
    One row per (log, axis): ``content_hash``, ``axis``, the method, drive gain k, J, B, Fc and
    offset with their standard errors (NULL where undefined), ``fit_percent``, the parameter
    units and warnings (JSON), and the smcid version.
``failures``
    One row per log, or per axis of a log, that could not be identified: ``content_hash``
    ("" when the file could not even be read; such a log is tried again on the next run),
    path, robot, ``recorded_at``, ``axis`` ("" for the whole log), the one-line ``error``,
    the smcid version and ``failed_at``.
``fleet`` (a view)
    ``estimates`` joined with the robot and time of their log, for queries and drift.

A log whose hash is in ``logs`` or ``failures`` is not identified again, so a run can be
repeated, or resumed after it was killed: every batch is one transaction, so a kill loses at
most the batch under way, never a committed one, and never leaves half a batch behind.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from smcid._common.errors import DataError

DB_SCHEMA = "smcid.fleet-db/1"
PARAMETERS = ("J", "B", "Fc", "offset")

_TABLES = (
    "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    """CREATE TABLE IF NOT EXISTS logs (
        content_hash TEXT PRIMARY KEY,
        path TEXT NOT NULL,
        robot TEXT NOT NULL,
        model TEXT NOT NULL,
        recorded_at TEXT NOT NULL,
        recorded_at_s REAL NOT NULL,
        notes TEXT NOT NULL,
        n_samples INTEGER NOT NULL,
        fs_hz REAL NOT NULL,
        smcid_version TEXT NOT NULL,
        identified_at TEXT NOT NULL
    )""",
    """CREATE TABLE IF NOT EXISTS estimates (
        content_hash TEXT NOT NULL REFERENCES logs(content_hash),
        axis TEXT NOT NULL,
        method TEXT NOT NULL,
        k REAL NOT NULL,
        J REAL NOT NULL, J_stderr REAL,
        B REAL NOT NULL, B_stderr REAL,
        Fc REAL NOT NULL, Fc_stderr REAL,
        offset REAL NOT NULL, offset_stderr REAL,
        fit_percent REAL,
        units TEXT NOT NULL,
        warnings TEXT NOT NULL,
        smcid_version TEXT NOT NULL,
        PRIMARY KEY (content_hash, axis)
    )""",
    """CREATE TABLE IF NOT EXISTS failures (
        content_hash TEXT NOT NULL,
        path TEXT NOT NULL,
        robot TEXT NOT NULL,
        recorded_at TEXT NOT NULL,
        axis TEXT NOT NULL,
        error TEXT NOT NULL,
        smcid_version TEXT NOT NULL,
        failed_at TEXT NOT NULL
    )""",
    "CREATE UNIQUE INDEX IF NOT EXISTS failures_key ON failures (path, content_hash, axis)",
    "CREATE INDEX IF NOT EXISTS logs_series ON logs (robot, recorded_at_s)",
    """CREATE VIEW IF NOT EXISTS fleet AS
        SELECT l.robot, l.model, l.recorded_at, l.recorded_at_s, l.path, e.*
        FROM estimates e JOIN logs l USING (content_hash)""",
)


@dataclass(frozen=True)
class AxisRow:
    """The estimates of one axis of one log, as stored."""

    axis: str
    method: str
    k: float
    values: dict[str, float]
    stderrs: dict[str, float | None]
    fit_percent: float | None
    units: dict[str, str]
    warnings: tuple[str, ...]


@dataclass(frozen=True)
class LogRecord:
    """What one log gave: its identity and, per axis, estimates or an error.

    Attributes
    ----------
    path : str
    robot, model : str
    recorded_at : str
        ISO 8601, UTC.
    recorded_at_s : float
        Unix time, s.
    notes : str
    content_hash : str or None
        SHA-256 of the file's bytes (None when the file could not be read).
    n_samples : int
    fs_hz : float
    axes : tuple of AxisRow
        Axes identified.
    errors : tuple of (str, str)
        ``(axis, one-line error)`` of what failed; axis "" for the whole log.
    skipped : bool
        The content hash was already stored: nothing to write.
    seconds : float
        Time the identification took where it ran, s (not stored).
    """

    path: str
    robot: str
    model: str
    recorded_at: str
    recorded_at_s: float
    notes: str
    content_hash: str | None
    n_samples: int = 0
    fs_hz: float = 0.0
    axes: tuple[AxisRow, ...] = ()
    errors: tuple[tuple[str, str], ...] = field(default=())
    skipped: bool = False
    seconds: float = 0.0


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="microseconds")


class FleetStore:
    """The fleet database, opened (and created if needed) in WAL mode.

    Parameters
    ----------
    path : str or Path
        The SQLite file.
    readonly : bool
        Open an existing database for reading only.

    Raises
    ------
    DataError
        The file is not an SQLite database, or not a fleet database of this schema.
    """

    def __init__(self, path: str | Path, *, readonly: bool = False):
        self.path = Path(path)
        if readonly and not self.path.is_file():
            raise DataError(f"fleet database {self.path}: no such file")
        uri = f"file:{self.path}?mode=ro" if readonly else f"file:{self.path}"
        try:
            self.connection = sqlite3.connect(uri, uri=True, isolation_level=None)
            if readonly:
                self._check_schema()
            else:
                self._create()
        except sqlite3.DatabaseError as exc:
            raise DataError(f"fleet database {self.path}: {exc}") from None

    def _create(self) -> None:
        db = self.connection
        # Another program's database is left untouched: refused before anything is written.
        if db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0]:
            self._check_schema()
        # WAL: readers (a drift run, a progress query) never block the writer, and a commit
        # is durable once it returns; synchronous=NORMAL is durable across a killed process.
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=NORMAL")
        db.execute("PRAGMA foreign_keys=ON")
        with self.transaction():
            for statement in _TABLES:
                db.execute(statement)
            db.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (DB_SCHEMA,))
        self._check_schema()

    def _check_schema(self) -> None:
        try:
            found = self.connection.execute("SELECT value FROM meta WHERE key='schema'").fetchone()
        except sqlite3.DatabaseError:
            found = None
        if found is None or found[0] != DB_SCHEMA:
            raise DataError(
                f"fleet database {self.path}: not a fleet database (schema "
                f"{found[0] if found else None!r}, expected {DB_SCHEMA!r})"
            )

    def close(self) -> None:
        """Close the connection."""
        self.connection.close()

    def __enter__(self) -> FleetStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """One transaction: committed on success, rolled back on any error."""
        db = self.connection
        db.execute("BEGIN IMMEDIATE")
        try:
            yield db
        except BaseException:
            db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")

    def known_hashes(self) -> frozenset[str]:
        """Content hashes already identified or failed: their logs are skipped."""
        rows = self.connection.execute(
            "SELECT content_hash FROM logs UNION SELECT content_hash FROM failures "
            "WHERE content_hash != ''"
        )
        return frozenset(row[0] for row in rows)

    def write_batch(self, records: Sequence[LogRecord], *, version: str) -> list[LogRecord]:
        """Store a batch of results in one transaction; returns the records written.

        A record whose hash was stored meanwhile (the same content under another path, in
        the same run) is left out.
        """
        written = []
        stamp = _now()
        with self.transaction() as db:
            for record in records:
                if record.skipped or self._stored(record.content_hash):
                    continue
                if record.axes:
                    db.execute(
                        "INSERT INTO logs VALUES (?,?,?,?,?,?,?,?,?,?,?)",
                        (
                            record.content_hash,
                            record.path,
                            record.robot,
                            record.model,
                            record.recorded_at,
                            record.recorded_at_s,
                            record.notes,
                            record.n_samples,
                            record.fs_hz,
                            version,
                            stamp,
                        ),
                    )
                    db.executemany(
                        "INSERT INTO estimates VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                        [_estimate_row(record.content_hash, row, version) for row in record.axes],
                    )
                db.executemany(
                    "INSERT OR REPLACE INTO failures VALUES (?,?,?,?,?,?,?,?)",
                    [
                        (
                            record.content_hash or "",
                            record.path,
                            record.robot,
                            record.recorded_at,
                            axis,
                            error,
                            version,
                            stamp,
                        )
                        for axis, error in record.errors
                    ],
                )
                written.append(record)
        return written

    def _stored(self, content_hash: str | None) -> bool:
        if not content_hash:
            return False
        query = (
            "SELECT 1 FROM logs WHERE content_hash=? UNION ALL "
            "SELECT 1 FROM failures WHERE content_hash=? LIMIT 1"
        )
        return self.connection.execute(query, (content_hash, content_hash)).fetchone() is not None

    def forget_failures(self) -> int:
        """Forget every log with a failure (its stored axes too), so it is tried again whole.

        Returns the failure rows deleted.
        """
        failed = "SELECT content_hash FROM failures"
        with self.transaction() as db:
            db.execute(f"DELETE FROM estimates WHERE content_hash IN ({failed})")
            db.execute(f"DELETE FROM logs WHERE content_hash IN ({failed})")
            return db.execute("DELETE FROM failures").rowcount

    def series_rows(self) -> list[dict[str, Any]]:
        """Every stored (log, axis) estimate with its robot, model and time, oldest first."""
        cursor = self.connection.execute(
            "SELECT robot, model, axis, recorded_at, recorded_at_s, content_hash, "
            + ", ".join(f"{p}, {p}_stderr" for p in PARAMETERS)
            + ", fit_percent, units FROM fleet ORDER BY robot, axis, recorded_at_s, content_hash"
        )
        names = [d[0] for d in cursor.description]
        return [dict(zip(names, row, strict=True)) for row in cursor]

    def counts(self) -> dict[str, int]:
        """Rows per table."""
        return {
            table: self.connection.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]
            for table in ("logs", "estimates", "failures")
        }

    def failures(self) -> list[dict[str, Any]]:
        """The failures table, as dicts."""
        cursor = self.connection.execute(
            "SELECT path, robot, recorded_at, axis, error FROM failures ORDER BY path, axis"
        )
        names = [d[0] for d in cursor.description]
        return [dict(zip(names, row, strict=True)) for row in cursor]


def _estimate_row(content_hash: str | None, row: AxisRow, version: str) -> tuple[Any, ...]:
    values: list[Any] = [content_hash, row.axis, row.method, row.k]
    for name in PARAMETERS:
        values += [row.values[name], row.stderrs[name]]
    values += [
        row.fit_percent,
        json.dumps(row.units, sort_keys=True),
        json.dumps(list(row.warnings)),
        version,
    ]
    return tuple(values)


def table_rows(path: str | Path, table: str, *, ignore: Iterable[str] = ()) -> list[tuple]:
    """Every row of ``table`` without the columns ``ignore``, sorted (to compare databases)."""
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        columns = [r[1] for r in db.execute(f"PRAGMA table_info({table})") if r[1] not in ignore]
        rows = db.execute(f"SELECT {', '.join(columns)} FROM {table}").fetchall()
    finally:
        db.close()
    return sorted(rows, key=repr)
