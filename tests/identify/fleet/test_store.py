"""The fleet database: WAL, one row per (log, axis), duplicates left out, foreign files refused."""

import sqlite3

import pytest

from smcid._common.errors import DataError
from smcid.identify.fleet._store import FleetStore, LogRecord


def _failed(path, content_hash, error="bad"):
    return LogRecord(
        path=path,
        robot="r0",
        model="m",
        recorded_at="2025-01-01T00:00:00+00:00",
        recorded_at_s=0.0,
        notes="",
        content_hash=content_hash,
        errors=(("", error),),
    )


def test_same_content_twice_in_a_batch_is_stored_once(tmp_path):
    with FleetStore(tmp_path / "f.sqlite") as store:
        written = store.write_batch([_failed("/a", "h1"), _failed("/b", "h1")], version="t")
        assert [r.path for r in written] == ["/a"]
        assert store.known_hashes() == {"h1"}
        # An unreadable file (no hash) is recorded but tried again next time.
        store.write_batch([_failed("/c", None)], version="t")
        store.write_batch([_failed("/c", None)], version="t")
        assert store.counts()["failures"] == 2 and store.known_hashes() == {"h1"}


def test_a_foreign_sqlite_file_is_refused(tmp_path):
    other = tmp_path / "other.sqlite"
    with sqlite3.connect(other) as connection:
        connection.execute("CREATE TABLE t (x)")
    with pytest.raises(DataError, match="not a fleet database"):
        FleetStore(other)
    garbage = tmp_path / "garbage.sqlite"
    garbage.write_bytes(b"not a database at all" * 100)
    with pytest.raises(DataError, match=r"garbage\.sqlite: file is not a database"):
        FleetStore(garbage)
    with pytest.raises(DataError, match="no such file"):
        FleetStore(tmp_path / "missing.sqlite", readonly=True)
