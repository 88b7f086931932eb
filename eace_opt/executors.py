"""Where a list of independent tasks runs: here, in local processes, or on a Dask cluster.

An :class:`Executor` runs ``fn(arg)`` for every ``(key, arg)`` of a task list and returns an
:class:`Outcome`: the results by key (in key order, whatever the order the tasks finished in)
and a :class:`TaskFailure` for each task that raised or was lost with its worker. A failing
task never stops the others. The three executors:

- :class:`SequentialExecutor`: one task after the other in this process;
- :class:`ProcessExecutor`: a pool of local worker processes (``--jobs N``);
- :class:`DaskExecutor`: a Dask ``distributed`` cluster, either an existing one (a scheduler
  address such as ``tcp://host:8786``) or a ``LocalCluster`` it starts and stops. A task whose
  worker died is run again on another worker.

A run that is stopped (Ctrl-C, SIGTERM as :class:`~eace_opt.interrupts.Stopped`, or an
exception raised by ``on_done``) stops its workers before the exception goes on: the local
pool's processes are terminated and joined (they ignore Ctrl-C, which the parent handles,
and end at once on SIGTERM), the Dask tasks not finished are cancelled (and a
``LocalCluster`` started for the run is closed), so nothing keeps writing after the caller
has returned.

The exception of a task is caught where the task runs and returned as text, so it travels
back from any worker and Dask's retries are spent on lost workers only, not on tasks that
fail the same way every time.
"""

from __future__ import annotations

import io
import logging
import signal
import tarfile
import traceback
import uuid
from abc import ABC, abstractmethod
from collections.abc import Callable, Generator, Hashable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Generic, TypeVar

__all__ = [
    "DaskExecutor",
    "Executor",
    "Outcome",
    "ProcessExecutor",
    "SequentialExecutor",
    "TaskFailure",
    "dask_available",
    "make_executor",
    "pack_folder",
    "unpack_folder",
]

R = TypeVar("R")

CLUSTER_HINT = "install the cluster extra: pip install 'eace-opt[cluster]'"


@dataclass(frozen=True)
class TaskFailure:
    """A task that did not return: its key, ``Type: message`` and the traceback if known."""

    key: Any
    error: str
    traceback: str = ""


@dataclass
class Outcome(Generic[R]):
    """Results by task key (ascending key order) and the failed tasks (same order)."""

    results: dict[Any, R] = field(default_factory=dict)
    failures: list[TaskFailure] = field(default_factory=list)


OnDone = Callable[[Any, Any, int, int], None]
"""``on_done(key, result_or_failure, finished, total)``, called as each task finishes."""

_Guarded = tuple[bool, Any]


def _guarded(fn: Callable[[Any], Any], arg: Any) -> _Guarded:
    """``(True, fn(arg))``, or ``(False, (error, traceback))`` when ``fn`` raises."""
    try:
        return True, fn(arg)
    except Exception as exc:
        return False, (f"{type(exc).__name__}: {exc}", traceback.format_exc())


def _unwrap(key: Any, guarded: _Guarded) -> Any:
    ok, value = guarded
    if ok:
        return value
    error, tb = value
    return TaskFailure(key, error, tb)


def _sort_key(key: Any) -> tuple[int, Any]:
    return (0, key) if isinstance(key, int | tuple) else (1, str(key))


class Executor(ABC):
    """Runs independent tasks and collects what they return.

    ``shares_files`` says whether the tasks run where this process's files are; when not, a
    task that writes files sends them back (:func:`pack_folder`).
    """

    name: str = "executor"
    shares_files: bool = True

    def run(
        self,
        fn: Callable[[Any], R],
        tasks: Sequence[tuple[Hashable, Any]],
        on_done: OnDone | None = None,
    ) -> Outcome[R]:
        """Run ``fn(arg)`` for every ``(key, arg)``; keys must be distinct and sortable."""
        keys = [k for k, _ in tasks]
        if len(set(keys)) != len(keys):
            raise ValueError("task keys must be distinct")
        results: dict[Any, R] = {}
        failures: list[TaskFailure] = []
        with closing(self._iterate(fn, tasks)) as finishing:  # closed (workers stopped) on a raise
            for k, (key, value) in enumerate(finishing, start=1):
                if isinstance(value, TaskFailure):
                    failures.append(value)
                else:
                    results[key] = value
                if on_done is not None:
                    on_done(key, value, k, len(tasks))
        ordered = {key: results[key] for key in sorted(results, key=_sort_key)}
        failures.sort(key=lambda f: _sort_key(f.key))
        return Outcome(ordered, failures)

    @abstractmethod
    def _iterate(
        self, fn: Callable[[Any], R], tasks: Sequence[tuple[Hashable, Any]]
    ) -> Generator[tuple[Any, Any], None, None]:
        """``(key, result or TaskFailure)`` as the tasks finish."""

    @property
    def workers(self) -> int:
        """How many tasks run at once (as asked; a remote cluster says at run time)."""
        return 1

    def describe(self) -> dict[str, Any]:
        """What ran the tasks, for the records of a run."""
        return {"executor": self.name, "workers": self.workers}


class SequentialExecutor(Executor):
    """One task after the other, in this process."""

    name = "sequential"

    def _iterate(
        self, fn: Callable[[Any], R], tasks: Sequence[tuple[Hashable, Any]]
    ) -> Generator[tuple[Any, Any], None, None]:
        for key, arg in tasks:
            yield key, _unwrap(key, _guarded(fn, arg))


class ProcessExecutor(Executor):
    """A pool of ``jobs`` local worker processes; a dead worker fails the tasks it took."""

    name = "processes"

    def __init__(self, jobs: int) -> None:
        if jobs < 1:
            raise ValueError(f"jobs must be >= 1, got {jobs}")
        self.jobs = int(jobs)

    @property
    def workers(self) -> int:
        return self.jobs

    def _iterate(
        self, fn: Callable[[Any], R], tasks: Sequence[tuple[Hashable, Any]]
    ) -> Generator[tuple[Any, Any], None, None]:
        pool = ProcessPoolExecutor(max_workers=self.jobs, initializer=_worker_signals)
        try:
            futures = {pool.submit(_guarded, fn, arg): key for key, arg in tasks}
            for fut in as_completed(futures):
                key = futures[fut]
                try:
                    yield key, _unwrap(key, fut.result())
                except Exception as exc:  # the pool broke: a worker process died
                    yield key, TaskFailure(key, f"{type(exc).__name__}: {exc}")
        except BaseException:
            _stop_pool(pool)
            raise
        pool.shutdown(wait=True)


def _worker_signals() -> None:
    """In a pool's worker: Ctrl-C is left to the parent, which stops the pool; SIGTERM ends
    the worker at once (the parent sends it and cleans up what the task left)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _stop_pool(pool: ProcessPoolExecutor, grace_s: float = 5.0) -> None:
    """Cancel the tasks not started and end the worker processes (SIGTERM, then SIGKILL).

    ``shutdown`` alone would wait for every queued task; the processes are terminated and
    joined so none of them writes after this returns.
    """
    procs = list((pool._processes or {}).values())  # the pool keeps no public list of them
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.join(grace_s)
        if proc.is_alive():
            proc.kill()
            proc.join()


def dask_available() -> bool:
    """Whether ``dask.distributed`` can be imported."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


class DaskExecutor(Executor):
    """Tasks on a Dask ``distributed`` cluster.

    ``address`` names a running scheduler (``tcp://host:8786``); without one, a
    ``LocalCluster`` of ``workers`` single-threaded worker processes is started for the run
    and closed after it. ``client`` reuses a connected ``distributed.Client`` (left open).

    ``retries`` is passed to ``submit`` (a task whose worker reports an error outside the task
    body, e.g. it cannot unpickle it, runs again) and, for the ``LocalCluster`` started here,
    is the scheduler's ``allowed-failures``: how many dead workers a task may outlive before it
    is reported as ``KilledWorker``. A running scheduler keeps its own setting (default 3).
    """

    name = "dask"
    shares_files = False

    def __init__(
        self,
        address: str | None = None,
        *,
        workers: int = 1,
        retries: int = 2,
        client: Any = None,
    ) -> None:
        if not dask_available():
            raise ImportError(f"the Dask executor needs dask.distributed; {CLUSTER_HINT}")
        if workers < 1 or retries < 0:
            raise ValueError(f"need workers >= 1 and retries >= 0, got {workers}, {retries}")
        self.address = address
        self.n_workers = int(workers)
        self.retries = int(retries)
        self.client = client
        self._seen_workers = 0

    @property
    def workers(self) -> int:
        return self._seen_workers or self.n_workers

    def describe(self) -> dict[str, Any]:
        where = self.address or ("client" if self.client is not None else "LocalCluster")
        return {**super().describe(), "scheduler": where, "retries": self.retries}

    def _connect(self) -> tuple[Any, Callable[[], None]]:
        """A client and the function that closes what was opened for it."""
        from distributed import Client, LocalCluster

        if self.client is not None:
            return self.client, lambda: None
        if self.address is not None:
            try:
                client = Client(self.address)
            except OSError as exc:
                raise OSError(f"cannot reach the Dask scheduler at {self.address}: {exc}") from exc
            return client, client.close
        import dask

        with dask.config.set({"distributed.scheduler.allowed-failures": self.retries}):
            cluster = LocalCluster(
                n_workers=self.n_workers,
                processes=True,
                threads_per_worker=1,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
        client = Client(cluster)

        def close() -> None:
            client.close()
            cluster.close()

        return client, close

    def _iterate(
        self, fn: Callable[[Any], R], tasks: Sequence[tuple[Hashable, Any]]
    ) -> Generator[tuple[Any, Any], None, None]:
        from distributed import as_completed as dask_completed

        client, close = self._connect()
        futures: dict[Any, Any] = {}
        try:
            self._seen_workers = len(client.scheduler_info().get("workers", {}))
            token = uuid.uuid4().hex[:8]
            futures = {
                client.submit(
                    _guarded, fn, arg, key=f"eace-task-{token}-{i}", retries=self.retries
                ): key
                for i, (key, arg) in enumerate(tasks)
            }
            for fut in dask_completed(list(futures)):
                key = futures[fut]
                yield key, self._collect(key, fut)
                fut.release()
        except BaseException:
            client.cancel([f for f in futures if not f.done()], force=True)
            raise
        finally:
            close()

    @staticmethod
    def _collect(key: Any, fut: Any) -> Any:
        """The result of a finished future, or the failure of an erred or cancelled one."""
        if fut.status == "finished":
            return _unwrap(key, fut.result())
        if fut.status == "cancelled":
            return TaskFailure(key, "CancelledError: the cluster dropped the task")
        exc = fut.exception()
        tb = "".join(traceback.format_tb(fut.traceback())) if fut.traceback() else ""
        return TaskFailure(key, f"{type(exc).__name__}: {exc}", tb)


def pack_folder(folder: str | Path) -> bytes:
    """The files under ``folder`` as an uncompressed tar archive (paths relative to it)."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        tar.add(str(folder), arcname=".")
    return buf.getvalue()


def unpack_folder(blob: bytes, folder: str | Path) -> Path:
    """Extract a :func:`pack_folder` archive into ``folder`` (created; files replaced)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with tarfile.open(fileobj=io.BytesIO(blob), mode="r") as tar:
        tar.extractall(folder, filter="data")
    return folder


def make_executor(
    jobs: int = 1, *, kind: str | None = None, scheduler: str | None = None, retries: int = 2
) -> Executor:
    """The executor a command line asks for.

    ``kind`` is ``"local"`` (sequential with ``jobs == 1``, else a process pool) or ``"dask"``;
    ``None`` means dask when a ``scheduler`` address is given, local otherwise.
    """
    kind = kind or ("dask" if scheduler else "local")
    if kind == "local":
        if scheduler:
            raise ValueError("a scheduler address needs the dask executor")
        return SequentialExecutor() if jobs <= 1 else ProcessExecutor(jobs)
    if kind == "dask":
        return DaskExecutor(scheduler, workers=jobs, retries=retries)
    raise ValueError(f"unknown executor {kind!r}; expected 'local' or 'dask'")
