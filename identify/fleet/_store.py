"""The fleet database: SQLite in WAL mode, written by one process, one transaction per batch.

Tables (the schema is ``smcid.fleet-db/1``, in ``meta``; columns added since are added to an
older database when it is next opened for writing, and read as their defaults before that):

``logs``
    One row per identified log, keyed by the SHA-256 of its bytes (``content_hash``): path,
    robot, model, ``recorded_at`` (ISO 8601, UTC) and ``recorded_at_s`` (Unix time, s), notes,
    samples, rate, the smcid version and ``identified_at`` (UTC, when the row was written).
``estimates``
    One row per (log, axis): ``content_hash``, ``axis``, the method, drive gain k, J, B, Fc and
    offset with their standard errors (NULL where undefined), ``fit_percent``, the parameter
    units and warnings (JSON), the smcid version, and ``flags``: the quality checks the axis
    fails (a JSON list of the one-line reasons ``smcid identify`` would exit 3 with; ``[]``
    when it passes them all).
``failures``
    One row per log, or per axis of a log, that could not be identified: ``content_hash``
    ("" when the file could not even be read; such a log is tried again on the next run),
    path, robot, ``recorded_at``, ``axis`` ("" for the whole log), the one-line ``error``,
    the smcid version and ``failed_at``.
``history``
    What a run changed in rows already stored: ``content_hash`` (the old content's), path,
    robot, ``recorded_at``, ``change`` (``replaced``: the file at the path now holds other
    bytes, whose rows replace these; ``recorded_at``: the manifest corrected the time;
    ``retried``: ``--retry-failed`` identified the failed log again), ``detail``, the smcid
    version and ``changed_at``.
``fleet`` (a view)
    ``estimates`` joined with the robot and time of their log, for queries.

A log whose hash is in ``logs`` or ``failures`` is not identified again, so a run can be
repeated, or resumed after it was killed: every batch is one transaction, so a kill loses at
most the batch under way, never a committed one, and never leaves half a batch behind.

The file is opened by its path, never as a URI: ``:memory:``, ``?``, ``#`` and ``%`` in a name
are parts of the file name. A new database is built under a temporary name and linked into
place complete. The ``-wal`` and ``-shm`` files SQLite keeps beside a WAL database while it is
open are removed when the last connection closes, also after a failed or read-only run.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import sqlite3
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any
from urllib.parse import quote

from smcid._common.errors import DataError

DB_SCHEMA = "smcid.fleet-db/1"
PARAMETERS = ("J", "B", "Fc", "offset")
#: How long a write waits for another process' lock on the database before giving up, s.
LOCK_TIMEOUT_S = 60.0
SIDE_SUFFIXES = ("-wal", "-shm")

_LOG_COLUMNS = (
    "content_hash",
    "path",
    "robot",
    "model",
    "recorded_at",
    "recorded_at_s",
    "notes",
    "n_samples",
    "fs_hz",
    "smcid_version",
    "identified_at",
)
_ESTIMATE_COLUMNS = (
    "content_hash",
    "axis",
    "method",
    "k",
    *(name for p in PARAMETERS for name in (p, f"{p}_stderr")),
    "fit_percent",
    "units",
    "warnings",
    "smcid_version",
    "flags",
)
_FAILURE_COLUMNS = (
    "content_hash",
    "path",
    "robot",
    "recorded_at",
    "axis",
    "error",
    "smcid_version",
    "failed_at",
)
_HISTORY_COLUMNS = (
    "content_hash",
    "path",
    "robot",
    "recorded_at",
    "change",
    "detail",
    "smcid_version",
    "changed_at",
)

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
        flags TEXT NOT NULL DEFAULT '[]',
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
    """CREATE TABLE IF NOT EXISTS history (
        content_hash TEXT NOT NULL,
        path TEXT NOT NULL,
        robot TEXT NOT NULL,
        recorded_at TEXT NOT NULL,
        change TEXT NOT NULL,
        detail TEXT NOT NULL,
        smcid_version TEXT NOT NULL,
        changed_at TEXT NOT NULL
    )""",
    "CREATE UNIQUE INDEX IF NOT EXISTS failures_key ON failures (path, content_hash, axis)",
    "CREATE INDEX IF NOT EXISTS logs_series ON logs (robot, recorded_at_s)",
    "CREATE INDEX IF NOT EXISTS logs_path ON logs (path)",
    """CREATE VIEW IF NOT EXISTS fleet AS
        SELECT l.robot, l.model, l.recorded_at, l.recorded_at_s, l.path, e.*
        FROM estimates e JOIN logs l USING (content_hash)""",
)
#: Columns added since the first databases: (table, column, declaration).
_ADDED_COLUMNS = (("estimates", "flags", "TEXT NOT NULL DEFAULT '[]'"),)


@dataclass(frozen=True)
class AxisRow:
    """The estimates of one axis of one log, as stored.

    ``flags`` are the quality checks it fails (one line each; empty when it passes them).
    """

    axis: str
    method: str
    k: float
    values: dict[str, float]
    stderrs: dict[str, float | None]
    fit_percent: float | None
    units: dict[str, str]
    warnings: tuple[str, ...]
    flags: tuple[str, ...] = ()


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
    line : int
        Manifest line (not stored): of two logs with one content in one run, the earlier
        line's is stored, whichever finished first.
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
    line: int = 0


@dataclass(frozen=True)
class StoredLog:
    """Where and when a content hash is stored: its path, robot and ``recorded_at`` (UTC)."""

    content_hash: str
    path: str
    robot: str
    recorded_at: str


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="microseconds")


def _uri(path: Path, mode: str) -> str:
    """A ``file:`` URI that names exactly ``path`` (absolute): every character SQLite would
    read as URI syntax (``?``, ``#``, ``%``, and ``:memory:``) is percent-encoded."""
    return f"file:{quote(str(path), safe='/')}?mode={mode}"


def _side_files(path: Path) -> frozenset[Path]:
    return frozenset(side for s in SIDE_SUFFIXES if (side := Path(f"{path}{s}")).exists())


def _database_error(path: Path, exc: sqlite3.Error, timeout_s: float) -> DataError:
    """One line for an SQLite error on the fleet database ``path``."""
    text = " ".join(str(exc).split())
    if "locked" in text or "busy" in text:
        return DataError(
            f"fleet database {path}: locked by another process for more than {timeout_s:g} s "
            f"(another fleet identify, or a program holding a write transaction); try again "
            f"when it has finished"
        )
    if "readonly" in text or "read-only" in text:
        return DataError(f"fleet database {path}: read-only (no permission to write it)")
    if "disk is full" in text or "disk I/O" in text:
        return DataError(
            f"fleet database {path}: {text}; the batch under way was not stored (free space "
            f"and run again: the stored batches are kept)"
        )
    return DataError(f"fleet database {path}: {text}")


class FleetStore:
    """The fleet database, opened (and created if needed) in WAL mode.

    Parameters
    ----------
    path : str or Path
        The SQLite file (a file name; never read as a URI).
    readonly : bool
        Open an existing database for reading only.
    timeout_s : float
        How long a write waits for another process' lock before it fails, s.

    Raises
    ------
    DataError
        The file is not an SQLite database, or not a fleet database of this schema; it cannot
        be written (not ``readonly``); its folder does not exist.
    """

    def __init__(
        self, path: str | Path, *, readonly: bool = False, timeout_s: float = LOCK_TIMEOUT_S
    ):
        self.path = Path(os.path.abspath(os.fspath(path)))
        self.readonly = readonly
        self.timeout_s = timeout_s
        self._side_before = _side_files(self.path)
        self.connection: sqlite3.Connection | None = None
        #: Stored rows changed by this store, by kind of change (as in ``history``).
        self.changes: Counter[str] = Counter()
        #: Records written through this store, by content hash (the earlier manifest line of
        #: two with one content wins, as in a serial run).
        self._written: dict[str, LogRecord] = {}
        #: Records of earlier batches that the last :meth:`write_batch` removed.
        self.displaced: list[LogRecord] = []
        self._check_path()
        try:
            if not readonly and not self.path.exists():
                _create_file(self.path)
            self.connection = sqlite3.connect(
                _uri(self.path, "ro" if readonly else "rw"),
                uri=True,
                isolation_level=None,
                timeout=timeout_s,
            )
            if readonly:
                self._check_schema()
            else:
                self._open_for_writing()
        except sqlite3.Error as exc:
            self.close()
            raise _database_error(self.path, exc, timeout_s) from None
        except BaseException:
            self.close()
            raise

    def _check_path(self) -> None:
        where = f"fleet database {self.path}"
        if self.path.is_dir():
            raise DataError(f"{where}: is a folder, not a database file")
        if self.path.exists() and not self.path.is_file():
            raise DataError(f"{where}: not a regular file")
        if self.readonly:
            if not self.path.exists():
                raise DataError(f"{where}: no such file")
            return
        if not self.path.parent.is_dir():
            raise DataError(f"{where}: folder {str(self.path.parent)!r} does not exist")
        if self.path.exists() and not os.access(self.path, os.W_OK):
            raise DataError(f"{where}: read-only (no permission to write it)")
        if not os.access(self.path.parent, os.W_OK | os.X_OK):
            raise DataError(
                f"{where}: its folder is read-only (SQLite writes its journal beside the file)"
            )

    def _open_for_writing(self) -> None:
        db = self._db
        # Another program's database is left untouched: refused before anything is written.
        if db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0]:
            self._check_schema()
        # WAL: readers (a drift run, a progress query) never block the writer, and a commit
        # is durable once it returns; synchronous=NORMAL is durable across a killed process.
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=NORMAL")
        db.execute("PRAGMA foreign_keys=ON")
        with self.transaction():
            _create_tables(db)
        self._check_schema()

    @property
    def _db(self) -> sqlite3.Connection:
        if self.connection is None:
            raise DataError(f"fleet database {self.path}: closed")
        return self.connection

    def _check_schema(self) -> None:
        try:
            found = self._db.execute("SELECT value FROM meta WHERE key='schema'").fetchone()
        except sqlite3.DatabaseError as exc:
            if "locked" in str(exc) or "busy" in str(exc):
                raise
            found = None  # not an SQLite file, or one without a meta table
        if found is None or found[0] != DB_SCHEMA:
            raise DataError(
                f"fleet database {self.path}: not a fleet database (schema "
                f"{found[0] if found else None!r}, expected {DB_SCHEMA!r})"
            )

    def close(self) -> None:
        """Close the connection, and remove the side files this store made if no one else
        has the database open."""
        if self.connection is not None:
            with contextlib.suppress(sqlite3.Error):
                self.connection.close()
            self.connection = None
        _tidy_side_files(self.path, self._side_before)

    def __enter__(self) -> FleetStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextlib.contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """One transaction: committed on success, rolled back on any error.

        Raises
        ------
        DataError
            An SQLite error (the lock was not had within ``timeout_s``, a full disk, a table
            changed by another program), in one line; nothing of the transaction is stored.
        """
        db = self._db
        try:
            db.execute("BEGIN IMMEDIATE")
        except sqlite3.Error as exc:
            raise _database_error(self.path, exc, self.timeout_s) from None
        try:
            yield db
            db.execute("COMMIT")
        except BaseException as exc:
            with contextlib.suppress(sqlite3.Error):
                db.execute("ROLLBACK")
            if isinstance(exc, sqlite3.Error):
                raise _database_error(self.path, exc, self.timeout_s) from None
            raise

    def _columns(self, table: str) -> tuple[str, ...]:
        return tuple(row[1] for row in self._db.execute(f"PRAGMA table_info({table})"))

    def known_hashes(self) -> frozenset[str]:
        """Content hashes already identified or failed: their logs are skipped."""
        rows = self._db.execute(
            "SELECT content_hash FROM logs UNION SELECT content_hash FROM failures "
            "WHERE content_hash != ''"
        )
        return frozenset(row[0] for row in rows)

    def stored(self, content_hashes: Iterable[str]) -> dict[str, StoredLog]:
        """Where each of ``content_hashes`` is stored (those that are)."""
        out: dict[str, StoredLog] = {}
        query = (
            "SELECT content_hash, path, robot, recorded_at FROM logs WHERE content_hash=? "
            "UNION ALL SELECT content_hash, path, robot, recorded_at FROM failures "
            "WHERE content_hash=? LIMIT 1"
        )
        for content_hash in content_hashes:
            row = self._db.execute(query, (content_hash, content_hash)).fetchone()
            if row is not None:
                out[content_hash] = StoredLog(*row)
        return out

    def failed_hashes(self, paths: Iterable[str]) -> frozenset[str]:
        """Content hashes of the failed logs at ``paths`` (for ``--retry-failed``)."""
        wanted = set(paths)
        rows = self._db.execute("SELECT DISTINCT path, content_hash FROM failures")
        return frozenset(h for path, h in rows if h and path in wanted)

    def write_batch(
        self,
        records: Sequence[LogRecord],
        *,
        version: str,
        retry: frozenset[str] = frozenset(),
    ) -> list[LogRecord]:
        """Store a batch of results in one transaction; returns the records written.

        A record whose hash was stored meanwhile (the same content under another path, in
        the same run) is left out, unless its hash is in ``retry`` (a failed log tried again:
        its old rows are replaced) or it comes from an earlier manifest line than the record of
        this run that was stored (which is then removed, and listed in ``displaced``). A
        record at a path that held other content replaces that content's rows; the old hash
        is kept in ``history``.
        """
        written: list[LogRecord] = []
        self.displaced = []
        stamp = _now()
        with self.transaction() as db:
            for record in records:
                if record.skipped:
                    continue
                twin = self._written.get(record.content_hash or "")
                if record.content_hash in retry and self._stored(record.content_hash):
                    self._forget(
                        record.content_hash, record, "retried", "identified again", stamp, version
                    )
                elif twin is not None and 0 < record.line < twin.line:
                    self._drop(twin)
                    if twin in written:
                        written.remove(twin)
                    else:
                        self.displaced.append(twin)
                elif self._stored(record.content_hash):
                    continue
                self._replace_path(record, stamp, version)
                if record.axes:
                    _insert(db, "logs", _LOG_COLUMNS, [_log_row(record, version, stamp)])
                    _insert(
                        db,
                        "estimates",
                        _ESTIMATE_COLUMNS,
                        [_estimate_row(record.content_hash, row, version) for row in record.axes],
                    )
                _insert(
                    db,
                    "failures",
                    _FAILURE_COLUMNS,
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
                    replace=True,
                )
                written.append(record)
                if record.content_hash:
                    self._written[record.content_hash] = record
        return written

    def _drop(self, record: LogRecord) -> None:
        """Remove the rows this store wrote for ``record`` (another line has its content)."""
        db = self._db
        db.execute("DELETE FROM estimates WHERE content_hash=?", (record.content_hash,))
        db.execute("DELETE FROM logs WHERE content_hash=?", (record.content_hash,))
        db.execute(
            "DELETE FROM failures WHERE content_hash=? AND path=?",
            (record.content_hash, record.path),
        )

    def stored_hash(self, path: str) -> str | None:
        """The content hash stored for the log at ``path`` (identified or failed), if any."""
        row = self._db.execute(
            "SELECT content_hash FROM logs WHERE path=? UNION ALL SELECT content_hash FROM "
            "failures WHERE path=? AND content_hash != '' LIMIT 1",
            (path, path),
        ).fetchone()
        return None if row is None else row[0]

    def _replace_path(self, record: LogRecord, stamp: str, version: str) -> None:
        """Forget what ``record``'s path held before with other content (kept in history),
        and the failures of that path when it could not be read."""
        db = self._db
        old = {
            row[0]
            for row in db.execute(
                "SELECT content_hash FROM logs WHERE path=? UNION "
                "SELECT content_hash FROM failures WHERE path=? AND content_hash != ''",
                (record.path, record.path),
            )
        } - {record.content_hash}
        for content_hash in sorted(old):
            detail = f"now {record.content_hash}" if record.content_hash else "now unreadable"
            self._forget(content_hash, record, "replaced", detail, stamp, version)
        db.execute("DELETE FROM failures WHERE path=? AND content_hash=''", (record.path,))

    def _forget(
        self,
        content_hash: str,
        record: LogRecord,
        change: str,
        detail: str,
        stamp: str,
        version: str,
    ) -> None:
        db = self._db
        where = self.stored([content_hash]).get(content_hash)
        recorded_at = where.recorded_at if where is not None else record.recorded_at
        robot = where.robot if where is not None else record.robot
        _insert(
            db,
            "history",
            _HISTORY_COLUMNS,
            [(content_hash, record.path, robot, recorded_at, change, detail, version, stamp)],
        )
        db.execute("DELETE FROM estimates WHERE content_hash=?", (content_hash,))
        db.execute("DELETE FROM logs WHERE content_hash=?", (content_hash,))
        db.execute("DELETE FROM failures WHERE content_hash=?", (content_hash,))
        self.changes[change] += 1

    def correct_recorded_at(
        self, corrections: Sequence[tuple[str, str, float]], *, version: str
    ) -> int:
        """Set the ``recorded_at`` (ISO 8601, UTC; and Unix s) of stored hashes, keeping the
        old time in history; ``corrections`` holds ``(content_hash, recorded_at,
        recorded_at_s)``. Returns the logs changed."""
        changed = 0
        stamp = _now()
        with self.transaction() as db:
            for content_hash, recorded_at, recorded_at_s in corrections:
                where = self.stored([content_hash]).get(content_hash)
                if where is None or where.recorded_at == recorded_at:
                    continue
                _insert(
                    db,
                    "history",
                    _HISTORY_COLUMNS,
                    [
                        (
                            content_hash,
                            where.path,
                            where.robot,
                            where.recorded_at,
                            "recorded_at",
                            f"corrected to {recorded_at}",
                            version,
                            stamp,
                        )
                    ],
                )
                db.execute(
                    "UPDATE logs SET recorded_at=?, recorded_at_s=? WHERE content_hash=?",
                    (recorded_at, recorded_at_s, content_hash),
                )
                db.execute(
                    "UPDATE failures SET recorded_at=? WHERE content_hash=?",
                    (recorded_at, content_hash),
                )
                changed += 1
        return changed

    def _stored(self, content_hash: str | None) -> bool:
        if not content_hash:
            return False
        query = (
            "SELECT 1 FROM logs WHERE content_hash=? UNION ALL "
            "SELECT 1 FROM failures WHERE content_hash=? LIMIT 1"
        )
        return self._db.execute(query, (content_hash, content_hash)).fetchone() is not None

    def series_rows(self) -> list[dict[str, Any]]:
        """Every stored (log, axis) estimate with its robot, model, time and flags, oldest
        first (``flags`` is the stored JSON text; ``'[]'`` in a database from before it)."""
        flags = "e.flags" if "flags" in self._columns("estimates") else "'[]'"
        try:
            cursor = self._db.execute(
                "SELECT l.robot, l.model, e.axis, l.recorded_at, l.recorded_at_s, e.content_hash, "
                + ", ".join(f"e.{p}, e.{p}_stderr" for p in PARAMETERS)
                + f", e.fit_percent, e.units, {flags} AS flags "
                "FROM estimates e JOIN logs l ON l.content_hash = e.content_hash "
                "ORDER BY l.robot, e.axis, l.recorded_at_s, e.content_hash"
            )
            names = [d[0] for d in cursor.description]
            return [dict(zip(names, row, strict=True)) for row in cursor]
        except sqlite3.Error as exc:
            raise _database_error(self.path, exc, self.timeout_s) from None

    def counts(self) -> dict[str, int]:
        """Rows per table."""
        return {
            table: self._db.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]
            for table in ("logs", "estimates", "failures")
        }

    def failures(self) -> list[dict[str, Any]]:
        """The failures table, as dicts."""
        cursor = self._db.execute(
            "SELECT path, robot, recorded_at, axis, error FROM failures ORDER BY path, axis"
        )
        names = [d[0] for d in cursor.description]
        return [dict(zip(names, row, strict=True)) for row in cursor]

    def history(self) -> list[dict[str, Any]]:
        """The history table, as dicts, oldest change first."""
        if "change" not in self._columns("history"):
            return []
        cursor = self._db.execute(
            f"SELECT {', '.join(_HISTORY_COLUMNS)} FROM history ORDER BY changed_at, rowid"
        )
        names = [d[0] for d in cursor.description]
        return [dict(zip(names, row, strict=True)) for row in cursor]


def _create_tables(db: sqlite3.Connection) -> None:
    for statement in _TABLES:
        db.execute(statement)
    for table, column, declaration in _ADDED_COLUMNS:
        present = {row[1] for row in db.execute(f"PRAGMA table_info({table})")}
        if column not in present:
            db.execute(f"ALTER TABLE {table} ADD COLUMN {column} {declaration}")
    db.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (DB_SCHEMA,))


def _create_file(path: Path) -> None:
    """A new, empty fleet database at ``path``: built under a temporary name beside it and
    linked into place whole, so no one ever opens a half-made database. If another process
    created ``path`` meanwhile, its file is kept."""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        db = sqlite3.connect(_uri(tmp, "rwc"), uri=True, isolation_level=None)
        try:
            db.execute("PRAGMA journal_mode=WAL")
            db.execute("BEGIN IMMEDIATE")
            _create_tables(db)
            db.execute("COMMIT")
        finally:
            db.close()
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass
        except OSError:  # a file system without hard links
            if not path.exists():
                os.replace(tmp, path)
    finally:
        for name in (tmp, *(Path(f"{tmp}{s}") for s in SIDE_SUFFIXES)):
            with contextlib.suppress(FileNotFoundError):
                name.unlink()


def _tidy_side_files(path: Path, before: frozenset[Path]) -> None:
    """Remove the ``-wal``/``-shm`` files of ``path`` that were not there before this store
    opened it, when no other connection has the database open.

    A read-only connection (or one that failed) cannot remove them itself. A short read-write
    connection can: when it is the last one, SQLite checkpoints and deletes them on close.
    Where the file cannot be written, an empty WAL whose shared-memory file no process holds
    locked (SQLite's own test, the lock on byte 128 of ``-shm``) is removed directly.
    """
    made = _side_files(path) - before
    if not made or not path.is_file():
        return
    if os.access(path, os.W_OK):
        with contextlib.suppress(sqlite3.Error):
            db = sqlite3.connect(_uri(path, "rw"), uri=True, timeout=0.1)
            try:
                db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
            finally:
                db.close()
    wal, shm = (Path(f"{path}{s}") for s in SIDE_SUFFIXES)
    if not shm.exists() or (wal.exists() and wal.stat().st_size > 0):
        return
    try:
        import fcntl
    except ImportError:  # not POSIX: SQLite's locks there are not fcntl's
        return
    try:
        fd = os.open(shm, os.O_RDWR)
    except OSError:
        return
    try:
        fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB, 1, 128, os.SEEK_SET)
    except OSError:
        return  # another connection has the database open
    else:
        for side in (wal, shm):
            if side in made:
                with contextlib.suppress(FileNotFoundError):
                    side.unlink()
    finally:
        os.close(fd)


def _insert(
    db: sqlite3.Connection,
    table: str,
    columns: Sequence[str],
    rows: Sequence[tuple[Any, ...]],
    *,
    replace: bool = False,
) -> None:
    """INSERT naming its columns (a column another program added keeps its default)."""
    if not rows:
        return
    verb = "INSERT OR REPLACE" if replace else "INSERT"
    marks = ",".join("?" * len(columns))
    db.executemany(f"{verb} INTO {table} ({', '.join(columns)}) VALUES ({marks})", rows)


def _log_row(record: LogRecord, version: str, stamp: str) -> tuple[Any, ...]:
    return (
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
    )


def _estimate_row(content_hash: str | None, row: AxisRow, version: str) -> tuple[Any, ...]:
    values: list[Any] = [content_hash, row.axis, row.method, row.k]
    for name in PARAMETERS:
        values += [row.values[name], row.stderrs[name]]
    values += [
        row.fit_percent,
        json.dumps(row.units, sort_keys=True),
        json.dumps(list(row.warnings)),
        version,
        json.dumps(list(row.flags)),
    ]
    return tuple(values)


def table_rows(path: str | Path, table: str, *, ignore: Iterable[str] = ()) -> list[tuple]:
    """Every row of ``table`` without the columns ``ignore``, sorted (to compare databases)."""
    with FleetStore(path, readonly=True) as store:
        db = store._db
        columns = [c for c in store._columns(table) if c not in ignore]
        rows = db.execute(f"SELECT {', '.join(columns)} FROM {table}").fetchall()
    return sorted(rows, key=repr)
