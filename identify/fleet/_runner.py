"""Identify every log of a manifest, in this process or on a Dask cluster, into the database.

The unit of work is one log (:func:`process_log`): read its bytes and hash them, skip it if
the hash is already stored, else read it as its robot model says and identify each axis with
:func:`smcid.identify._estimate.identify_axis`. The axes of one log run one after the other, so that
a worker is one core's worth of work and the parallelism is across logs (nested thread pools
would only oversubscribe the cores that the workers already fill).

Workers only compute and return :class:`~smcid.identify.fleet._store.LogRecord` values; the client
alone writes the database, a batch per transaction
(:class:`~smcid.identify.fleet._store.FleetStore`).
A log that fails (unreadable, too short, an axis that did not move, a physically impossible
estimate) becomes a failure row with its one-line error; the run goes on. An axis is judged as
``smcid identify`` judges it (:func:`smcid.identify._quality.quality_failures`): an estimate
that command would exit 3 on is stored with its flags, which drift leaves out.

What a run finds about logs already stored is said, not passed over: a path whose content
changed replaces its rows (the old hash kept in the ``history`` table), a corrected
``recorded_at`` is applied, and a copy of a stored log listed for another robot is a warning
naming both.

Execution: :func:`run_serial` (no Dask: debugging, and the baseline of the bench) or
:func:`run_dask` on a ``distributed.Client``, which :func:`dask_client` opens either on a new
``LocalCluster`` of worker processes on this machine or on an existing scheduler.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import re
import socket
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from smcid._common.errors import DataError, SmcidError, one_line
from smcid._common.extras import require
from smcid._common.verdict import Verdict

from ._config import FleetConfig, ModelConfig, read_model_log
from ._manifest import ManifestEntry
from ._store import AxisRow, FleetStore, LogRecord

#: Logs per database transaction, and the longest time results wait to be committed, s.
BATCH_SIZE = 64
FLUSH_SECONDS = 5.0
HASH_CHUNK = 1 << 20

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class LogTask:
    """One log to identify: where it is, whose it is, and how its model is identified.

    Attributes
    ----------
    entry : ManifestEntry
        The manifest's line: path, robot, time, notes.
    model : ModelConfig
        The robot's model in fleet.json: columns, units and identification options.
    """

    entry: ManifestEntry
    model: ModelConfig


@dataclass(frozen=True)
class RunSummary:
    """What a run did.

    Attributes
    ----------
    logs : int
        Logs in the manifest.
    identified : int
        Logs stored with at least one identified axis.
    skipped : int
        Logs whose content hash was already stored.
    failed_logs : int
        Logs with at least one failure row (a whole log, or some of its axes).
    failed_axes : int
        Failure rows written.
    flagged_axes : int
        Axes stored with quality flags (``smcid identify`` would exit 3 on them).
    replaced : int
        Stored logs whose path now holds other content, replaced (old hash in ``history``).
    retimed : int
        Stored logs whose ``recorded_at`` the manifest corrected.
    warnings : tuple of str
        What the run noticed about the manifest and the stored logs (one line each).
    seconds : float
        Wall time of the run, s.
    compute_seconds : float
        Sum over logs of the time their processing took where it ran, s.
    executor : str
        ``"serial"`` or the Dask scheduler address.
    workers : int
        Worker processes (1 when serial).
    """

    logs: int
    identified: int
    skipped: int
    failed_logs: int
    failed_axes: int
    seconds: float
    compute_seconds: float
    executor: str
    workers: int
    flagged_axes: int = 0
    replaced: int = 0
    retimed: int = 0
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary."""
        return {
            "logs": self.logs,
            "identified": self.identified,
            "skipped": self.skipped,
            "failed_logs": self.failed_logs,
            "failed_axes": self.failed_axes,
            "flagged_axes": self.flagged_axes,
            "replaced": self.replaced,
            "retimed": self.retimed,
            "warnings": list(self.warnings),
            "seconds": round(self.seconds, 3),
            "compute_seconds": round(self.compute_seconds, 3),
            "executor": self.executor,
            "workers": self.workers,
        }

    def verdict(self) -> Verdict:
        """Failed when a log failed, in part or whole, or an axis was stored with quality
        flags (``smcid fleet identify`` exits 3)."""
        failures = []
        if self.failed_logs:
            failures.append(
                f"{self.failed_logs} log(s) failed, in part or whole: see the failures table"
            )
        if self.flagged_axes:
            failures.append(
                f"{self.flagged_axes} axis estimate(s) stored with quality flags (what smcid "
                f"identify exits 3 on; see the flags column of estimates): drift leaves them out"
            )
        return Verdict(tuple(failures), "Fleet run")


def smcid_version() -> str:
    """The installed smcid version (stored with every row)."""
    try:
        return metadata.version("smcid")
    except metadata.PackageNotFoundError:
        return "unknown"


def plan(entries: Sequence[ManifestEntry], config: FleetConfig) -> tuple[LogTask, ...]:
    """Pair every manifest entry with its robot's model.

    Parameters
    ----------
    entries : sequence of ManifestEntry
        The manifest's logs (:func:`read_manifest`).
    config : FleetConfig
        The fleet's models (:func:`load_fleet_config`).

    Returns
    -------
    tuple of LogTask
        One task per entry, in manifest order: the entry and its robot's model (its own, or
        ``default_model``).

    Raises
    ------
    DataError
        A robot has no model in fleet.json (names the manifest line).

    Examples
    --------
    >>> import json, pathlib, tempfile
    >>> from smcid.identify.fleet import plan, load_fleet_config, read_manifest
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> axis = {"name": "axis1", "input_col": "axis1_u", "output_col": "axis1_y", "gain": 10.0}
    >>> model = {"time_col": "time_s", "input_unit": "V", "axes": [axis]}
    >>> fleet = {"schema": "smcid.fleet/1", "models": {"scara-s4": model},
    ...          "default_model": "scara-s4"}
    >>> _ = (root / "fleet.json").write_text(json.dumps(fleet))
    >>> _ = (root / "a.csv").write_text("time_s,axis1_u,axis1_y\\n")
    >>> _ = (root / "manifest.csv").write_text(
    ...     "path,robot,recorded_at\\na.csv,cell3-left,2025-03-01T06:00:00\\n")
    >>> tasks = plan(read_manifest(root / "manifest.csv"), load_fleet_config(root / "fleet.json"))
    >>> [(t.entry.robot, t.model.name) for t in tasks]
    [('cell3-left', 'scara-s4')]
    """
    tasks = []
    for entry in entries:
        try:
            model = config.model_of(entry.robot)
        except DataError as exc:
            raise DataError(f"manifest line {entry.line}: {exc}") from None
        tasks.append(LogTask(entry=entry, model=model))
    return tuple(tasks)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if isinstance(exc, SmcidError) else f"{type(exc).__name__}: {text}"


def file_hash(path: Path) -> str:
    """SHA-256 of a file's bytes, hex."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        while chunk := handle.read(HASH_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def process_log(task: LogTask, known: frozenset[str] = frozenset()) -> LogRecord:
    """Hash, read and identify one log; never raises for a bad log (its error is recorded).

    Parameters
    ----------
    task : LogTask
    known : frozenset of str
        Content hashes already stored: such a log is returned as skipped, unread.

    Returns
    -------
    LogRecord
        The log's identity (path, robot, model, time), its content hash, and per axis the
        estimates with their quality flags or the one-line error; ``skipped`` when its hash is
        in ``known``.
    """
    from smcid.identify._estimate import identify_axis
    from smcid.identify._quality import quality_failures

    start = time.perf_counter()
    entry = task.entry
    identity = {
        "path": str(entry.path),
        "robot": entry.robot,
        "model": task.model.name,
        "recorded_at": entry.recorded_at_iso,
        "recorded_at_s": entry.recorded_at.timestamp(),
        "notes": entry.notes,
        "line": entry.line,
    }
    try:
        content_hash = file_hash(entry.path)
    except OSError as exc:
        error = f"{exc.strerror or exc}: {entry.path}"
        return LogRecord(**identity, content_hash=None, errors=(("", error),))
    if content_hash in known:
        return LogRecord(**identity, content_hash=content_hash, skipped=True)
    logs, errors = _read_axes(task)
    if not logs:
        return LogRecord(
            **identity,
            content_hash=content_hash,
            errors=errors,
            seconds=time.perf_counter() - start,
        )
    axes: list[AxisRow] = []
    errors = list(errors)
    configs = {axis.name: axis for axis in task.model.axes}
    for log in logs:
        axis = configs[log.name]
        try:
            model = identify_axis(log, **task.model.identify_options(axis))
            _check_physical(model)
        except Exception as exc:  # one axis failing leaves the others stored
            errors.append((axis.name, _one_line(exc)))
            continue
        axes.append(
            AxisRow(
                axis=axis.name,
                method=model.method,
                k=model.k,
                values={p: float(getattr(model, p)) for p in ("J", "B", "Fc", "offset")},
                stderrs={p: getattr(model, f"{p}_stderr") for p in ("J", "B", "Fc", "offset")},
                fit_percent=model.fit_percent,
                units=dict(model.units),
                warnings=tuple(model.warnings),
                flags=tuple(quality_failures(model)),
            )
        )
    return LogRecord(
        **identity,
        content_hash=content_hash,
        n_samples=logs[0].n_samples,
        fs_hz=logs[0].fs_hz,
        axes=tuple(axes),
        errors=tuple(errors),
        seconds=time.perf_counter() - start,
    )


def _read_axes(task: LogTask) -> tuple[tuple[Any, ...], tuple[tuple[str, str], ...]]:
    """The log's axes and the errors of those that cannot be read.

    The log is read whole; when that fails, each axis alone, so that one axis that did not
    move (or a missing column) does not lose the others. When no axis can be read, the whole
    log's error is the one recorded (axis "").
    """
    path, model = task.entry.path, task.model
    try:
        return read_model_log(path, model), ()
    except Exception as whole:  # a bad log is a failure row, never the end of the run
        logs, errors = [], []
        for axis in model.axes:
            try:
                logs += read_model_log(path, model, [axis])
            except Exception as exc:
                errors.append((axis.name, _one_line(exc)))
        if not logs:
            return (), (("", _one_line(whole)),)
        return tuple(logs), tuple(errors)


def _check_physical(model: Any) -> None:
    """DataError for an estimate no axis can have (J <= 0 or B < 0): never stored as a success."""
    if not model.J > 0:
        raise DataError(f"axis {model.name!r}: J={model.J:.6g} <= 0 is not physical")
    if not model.B >= 0:
        raise DataError(f"axis {model.name!r}: B={model.B:.6g} < 0 is not physical")


def run_serial(tasks: Sequence[LogTask], known: frozenset[str]) -> Iterator[LogRecord]:
    """Process the logs one after the other in this process."""
    for task in tasks:
        yield process_log(task, known)


def run_dask(client: Any, tasks: Sequence[LogTask], known: frozenset[str]) -> Iterator[LogRecord]:
    """Process the logs on a Dask cluster; records come back as they complete.

    The set of stored hashes is sent to every worker once. A log whose task fails outright
    (its worker died again and again) becomes a failure record.
    """
    from distributed import as_completed

    if not tasks:
        return
    # In a list, so that scatter sends the set as one object rather than element by element.
    (known_future,) = client.scatter([known], broadcast=True, hash=False)
    futures = client.map(process_log, tasks, known=known_future, pure=False)
    owner = {future.key: task for future, task in zip(futures, tasks, strict=True)}
    # as_completed drops each future as it yields it: results do not pile up on the workers.
    completed = as_completed(futures, loop=client.loop)
    del futures
    for future in completed:
        try:
            record = future.result()
        except Exception as exc:
            record = _lost(owner[future.key], exc)
        future.release()
        yield record


def _lost(task: LogTask, exc: BaseException) -> LogRecord:
    entry = task.entry
    return LogRecord(
        path=str(entry.path),
        robot=entry.robot,
        model=task.model.name,
        recorded_at=entry.recorded_at_iso,
        recorded_at_s=entry.recorded_at.timestamp(),
        notes=entry.notes,
        content_hash=None,
        errors=(("", f"lost on the cluster: {_one_line(exc)}"),),
        line=entry.line,
    )


class _Tally:
    """The counts of a run, and the records it left out (already stored) to look at after."""

    def __init__(self) -> None:
        self.counts = dict.fromkeys(
            (
                "identified",
                "skipped",
                "failed_logs",
                "failed_axes",
                "flagged_axes",
                "compute_seconds",
            ),
            0.0,
        )
        self.left_out: list[LogRecord] = []


def store_records(
    records: Iterable[LogRecord],
    store: FleetStore,
    *,
    total: int,
    version: str,
    batch_size: int = BATCH_SIZE,
    flush_seconds: float = FLUSH_SECONDS,
    progress: Progress | None = None,
    retry: frozenset[str] = frozenset(),
    tally: _Tally | None = None,
) -> dict[str, float]:
    """Write records as they come, one transaction per batch; returns the run's counts.

    A batch is committed when it holds ``batch_size`` logs or has waited ``flush_seconds``;
    what is pending is committed also when the records stop early (an exception, Ctrl-C).
    ``retry`` are the hashes of failed logs tried again (their rows are replaced).
    """
    if batch_size < 1:
        raise DataError(f"batch_size={batch_size} must be >= 1")
    tally = _Tally() if tally is None else tally
    counts = tally.counts
    pending: list[LogRecord] = []
    last = time.monotonic()
    done = 0
    try:
        for record in records:
            done += 1
            counts["compute_seconds"] += record.seconds
            if record.skipped:
                counts["skipped"] += 1
                tally.left_out.append(record)
            else:
                pending.append(record)
            if len(pending) >= batch_size or time.monotonic() - last >= flush_seconds:
                _commit(store, pending, tally, version, retry)
                last = time.monotonic()
            if progress is not None:
                progress(done, total)
    finally:
        _commit(store, pending, tally, version, retry)
    return counts


def _commit(
    store: FleetStore,
    pending: list[LogRecord],
    tally: _Tally,
    version: str,
    retry: frozenset[str],
) -> None:
    if not pending:
        return
    written = store.write_batch(pending, version=version, retry=retry)
    counts = tally.counts
    # Left out: the same content was stored meanwhile (under another path, or twice in one run).
    kept = {id(record) for record in written}
    left_out = [record for record in pending if id(record) not in kept]
    tally.left_out += left_out + store.displaced
    counts["skipped"] += len(left_out) + len(store.displaced)
    for record, sign in [*((r, 1) for r in written), *((r, -1) for r in store.displaced)]:
        counts["identified"] += sign * bool(record.axes)
        counts["failed_logs"] += sign * bool(record.errors)
        counts["failed_axes"] += sign * len(record.errors)
        counts["flagged_axes"] += sign * sum(bool(axis.flags) for axis in record.axes)
    pending.clear()


def _reconcile(
    store: FleetStore, tasks: Sequence[LogTask], left_out: Sequence[LogRecord], version: str
) -> tuple[int, list[str]]:
    """What the logs left out as already stored say: a corrected ``recorded_at`` of the same
    file is applied (the old one kept in history); a copy listed for another robot is a
    warning naming both. Returns the logs retimed and the warnings."""
    line = {str(task.entry.path): task.entry.line for task in tasks}
    stored = store.stored({r.content_hash for r in left_out if r.content_hash})
    corrections, warnings = [], []
    for record in left_out:
        where = stored.get(record.content_hash or "")
        if where is None:
            continue
        if where.path == record.path:
            if where.recorded_at != record.recorded_at:
                corrections.append((record.content_hash, record.recorded_at, record.recorded_at_s))
            if where.robot != record.robot:
                warnings.append(
                    f"manifest line {line.get(record.path, '?')}: {record.path} is listed for "
                    f"robot {record.robot!r} but stored for robot {where.robot!r}; kept as "
                    f"{where.robot!r} (delete its rows to identify it again)"
                )
        elif where.robot != record.robot:
            warnings.append(
                f"manifest line {line.get(record.path, '?')}: {record.path} (robot "
                f"{record.robot!r}) has the same content as {where.path} (robot "
                f"{where.robot!r}), stored already: not stored again for {record.robot!r}"
            )
    retimed = store.correct_recorded_at(corrections, version=version) if corrections else 0
    return retimed, warnings


def _same_time_warnings(store: FleetStore, tasks: Sequence[LogTask]) -> list[str]:
    """Two stored logs of one robot at one ``recorded_at`` (one of them in this manifest):
    drift would count that time twice."""
    listed = {str(task.entry.path) for task in tasks}
    rows = store.connection.execute(
        "SELECT a.robot, a.recorded_at, a.path, b.path FROM logs a JOIN logs b "
        "ON a.robot = b.robot AND a.recorded_at_s = b.recorded_at_s AND a.path < b.path "
        "ORDER BY a.robot, a.recorded_at_s, a.path, b.path"
    )
    return [
        f"robot {robot!r} has two logs recorded at {when}: {first} and {second} (drift "
        f"counts both; if one is a re-export of the other, list only one)"
        for robot, when, first, second in rows
        if first in listed or second in listed
    ]


#: Seconds the client waits for a scheduler given by address to answer.
CONNECT_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"(?:(tcp|tls|ws|wss|ucx)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):(\d{1,5})")


def check_scheduler_address(address: str) -> tuple[str, int]:
    """The host and port of a scheduler address ``[tcp://]HOST:PORT``; DataError when it is
    not one, or when nothing answers there within :data:`CONNECT_TIMEOUT_S`."""
    match = _ADDRESS.fullmatch(address.strip())
    if match is None or not 0 < int(match[3]) < 65536:
        raise DataError(
            f"--scheduler {address!r} is not a scheduler address (tcp://HOST:PORT, e.g. "
            f"tcp://sched-host:8786)"
        )
    host, port = match[2].strip("[]"), int(match[3])
    try:
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise DataError(
            f"--scheduler {address!r}: no Dask scheduler answers there "
            f"({one_line(exc.strerror or exc)}); start one (dask scheduler --port {port}) or "
            f"check the address"
        ) from None
    return host, port


@contextlib.contextmanager
def dask_client(*, workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: on ``scheduler`` if given, else on a new ``LocalCluster``.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the local cluster, one thread each (default: one per core).
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``); its workers must have smcid
        installed and see the log files at the manifest's paths.

    Yields
    ------
    distributed.Client
        A client of the scheduler (closed on exit), or of a new local cluster (shut down on
        exit).

    Raises
    ------
    DataError
        ``scheduler`` is not an address, or no scheduler answers there.
    """
    distributed = require("distributed", extra="fleet", purpose="a fleet run on Dask workers")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster

    if scheduler is not None:
        check_scheduler_address(scheduler)
        try:
            client = Client(
                scheduler.strip(), set_as_default=False, timeout=f"{CONNECT_TIMEOUT_S:g}s"
            )
        except (OSError, ValueError, TimeoutError) as exc:
            raise DataError(
                f"--scheduler {scheduler!r}: cannot connect ({one_line(exc)})"
            ) from None
        with client:
            _warm_up(client)
            yield client
        return
    import os

    n = workers if workers is not None else os.cpu_count() or 1
    if n < 1:
        raise DataError(f"workers={n} must be >= 1")
    import dask

    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_ for its workers, which turns off glibc's
    # adaptive mmap threshold: every large numpy temporary of an identification is then
    # mapped and faulted in afresh, costing page faults and CPU time on every log.
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            # Its HTTP server (and dashboard, where bokeh is installed) on a free port: a fixed one
            # may be taken by another cluster on the machine.
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        )
    try:
        with Client(cluster, set_as_default=False) as client:
            _warm_up(client)
            yield client
    finally:
        cluster.close()


def _import_identification() -> None:
    import smcid.identify._estimate  # noqa: F401


def _warm_up(client: Any) -> None:
    """Import the identification code on every worker now: a worker without smcid fails here,
    before any log is sent, and the first logs do not carry the import time."""
    client.run(_import_identification)


def identify_fleet(
    tasks: Sequence[LogTask],
    store: FleetStore,
    *,
    client: Any = None,
    batch_size: int = BATCH_SIZE,
    progress: Progress | None = None,
    retry_failed: bool = False,
) -> RunSummary:
    """Identify the logs of ``tasks`` not yet stored and write them to ``store``.

    Parameters
    ----------
    tasks : sequence of LogTask
        From :func:`plan`.
    store : FleetStore
        The database (this process is its only writer).
    client : distributed.Client, optional
        Run on this cluster; None runs serially in this process.
    batch_size : int
        Logs per transaction.
    progress : callable, optional
        ``progress(done, total)`` after each log.
    retry_failed : bool
        Identify again the failed logs that ``tasks`` list (their failure rows, and any axes
        stored, are replaced in the transaction that stores the new result; a failed log the
        manifest no longer lists is kept as it is).

    Returns
    -------
    RunSummary
        The counts of logs listed, identified, skipped (already stored), failed and flagged, the
        wall and compute time (s), the executor and its workers, the rows replaced or retimed,
        and warnings.
    """
    start = time.perf_counter()
    retry = store.failed_hashes(str(t.entry.path) for t in tasks) if retry_failed else frozenset()
    known = store.known_hashes() - retry
    version = smcid_version()
    changes_before = store.changes.copy()
    if client is None:
        records = run_serial(tasks, known)
        executor, workers = "serial", 1
    else:
        records = run_dask(client, tasks, known)
        executor = str(client.scheduler.address)
        workers = len(client.scheduler_info().get("workers", {}))
    tally = _Tally()
    counts = store_records(
        records,
        store,
        total=len(tasks),
        version=version,
        batch_size=batch_size,
        progress=progress,
        retry=retry,
        tally=tally,
    )
    retimed, warnings = _reconcile(store, tasks, tally.left_out, version)
    warnings += _same_time_warnings(store, tasks)
    return RunSummary(
        logs=len(tasks),
        identified=int(counts["identified"]),
        skipped=int(counts["skipped"]),
        failed_logs=int(counts["failed_logs"]),
        failed_axes=int(counts["failed_axes"]),
        seconds=time.perf_counter() - start,
        compute_seconds=counts["compute_seconds"],
        executor=executor,
        workers=workers,
        flagged_axes=int(counts["flagged_axes"]),
        replaced=store.changes["replaced"] - changes_before["replaced"],
        retimed=retimed,
        warnings=tuple(warnings),
    )
