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
estimate) becomes a failure row with its one-line error; the run goes on.

Execution: :func:`run_serial` (no Dask: debugging, and the baseline of the bench) or
:func:`run_dask` on a ``distributed.Client``, which :func:`dask_client` opens either on a new
``LocalCluster`` of worker processes on this machine or on an existing scheduler.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from smcid._common.errors import DataError, SmcidError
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
    """One log to identify: where it is, whose it is, and how its model is identified."""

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

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary."""
        return {
            "logs": self.logs,
            "identified": self.identified,
            "skipped": self.skipped,
            "failed_logs": self.failed_logs,
            "failed_axes": self.failed_axes,
            "seconds": round(self.seconds, 3),
            "compute_seconds": round(self.compute_seconds, 3),
            "executor": self.executor,
            "workers": self.workers,
        }

    def verdict(self) -> Verdict:
        """Failed when a log failed, in part or whole (``smcid fleet identify`` exits 3)."""
        if not self.failed_logs:
            return Verdict()
        return Verdict(
            (f"{self.failed_logs} log(s) failed, in part or whole: see the failures table",),
            "Fleet run",
        )


def smcid_version() -> str:
    """The installed smcid version (stored with every row)."""
    try:
        return metadata.version("smcid")
    except metadata.PackageNotFoundError:
        return "unknown"


def plan(entries: Sequence[ManifestEntry], config: FleetConfig) -> tuple[LogTask, ...]:
    """Pair every manifest entry with its robot's model.

    Raises
    ------
    DataError
        A robot has no model in fleet.json (names the manifest line).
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
    """
    from smcid.identify._estimate import identify_axis

    start = time.perf_counter()
    entry = task.entry
    identity = {
        "path": str(entry.path),
        "robot": entry.robot,
        "model": task.model.name,
        "recorded_at": entry.recorded_at_iso,
        "recorded_at_s": entry.recorded_at.timestamp(),
        "notes": entry.notes,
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
    )


def store_records(
    records: Iterable[LogRecord],
    store: FleetStore,
    *,
    total: int,
    version: str,
    batch_size: int = BATCH_SIZE,
    flush_seconds: float = FLUSH_SECONDS,
    progress: Progress | None = None,
) -> dict[str, float]:
    """Write records as they come, one transaction per batch; returns the run's counts.

    A batch is committed when it holds ``batch_size`` logs or has waited ``flush_seconds``;
    what is pending is committed also when the records stop early (an exception, Ctrl-C).
    """
    if batch_size < 1:
        raise DataError(f"batch_size={batch_size} must be >= 1")
    counts = dict.fromkeys(
        ("identified", "skipped", "failed_logs", "failed_axes", "compute_seconds"), 0.0
    )
    pending: list[LogRecord] = []
    last = time.monotonic()
    done = 0
    try:
        for record in records:
            done += 1
            counts["compute_seconds"] += record.seconds
            if record.skipped:
                counts["skipped"] += 1
            else:
                pending.append(record)
            if len(pending) >= batch_size or time.monotonic() - last >= flush_seconds:
                _commit(store, pending, counts, version)
                last = time.monotonic()
            if progress is not None:
                progress(done, total)
    finally:
        _commit(store, pending, counts, version)
    return counts


def _commit(
    store: FleetStore, pending: list[LogRecord], counts: dict[str, float], version: str
) -> None:
    if not pending:
        return
    written = store.write_batch(pending, version=version)
    # Left out: the same content was stored meanwhile (under another path, or twice in one run).
    counts["skipped"] += len(pending) - len(written)
    for record in written:
        counts["identified"] += bool(record.axes)
        counts["failed_logs"] += bool(record.errors)
        counts["failed_axes"] += len(record.errors)
    pending.clear()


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
    """
    distributed = require("distributed", extra="fleet", purpose="a fleet run on Dask workers")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster

    if scheduler is not None:
        with Client(scheduler, set_as_default=False) as client:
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
    """
    start = time.perf_counter()
    known = store.known_hashes()
    version = smcid_version()
    if client is None:
        records = run_serial(tasks, known)
        executor, workers = "serial", 1
    else:
        records = run_dask(client, tasks, known)
        executor = str(client.scheduler.address)
        workers = len(client.scheduler_info().get("workers", {}))
    counts = store_records(
        records, store, total=len(tasks), version=version, batch_size=batch_size, progress=progress
    )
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
    )
