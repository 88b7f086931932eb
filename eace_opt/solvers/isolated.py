"""Work that must end at a deadline, run in a forked child process that is killed there.

A MILP backend is asked to stop at its time limit, but it only checks the clock between its
own steps: on a model of millions of variables one step (HiGHS's presolve, the first LP
solve) can run tens of seconds past the limit, and building such a model in Python cannot be
interrupted either. :func:`start_child` forks a child that does the work and sends back its
(picklable) result; :meth:`Child.wait` returns that result, or None when the deadline came
first, and :meth:`Child.stop` kills the child (``SIGKILL``) and reaps it. Until then the
parent is free to do something else (the exact solvers compute their start route).

The child ignores SIGINT (a Ctrl-C reaches the whole process group; the parent decides),
dies with its parent on Linux (``PR_SET_PDEATHSIG``), resets HiGHS's thread scheduler (a
forked copy of a started scheduler has no worker threads and would wait for them forever)
and leaves with ``os._exit``, so no output buffered in the parent is written twice.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import select
import signal
import sys
from collections.abc import Callable
from typing import Any

from eace_opt.deadline import Deadline

__all__ = ["Child", "ChildFailedError", "fork_available", "start_child"]


class ChildFailedError(RuntimeError):
    """The child ended without sending a result (killed by the system, out of memory...)."""


def fork_available() -> bool:
    """Whether this platform can fork (POSIX)."""
    return hasattr(os, "fork")


class Child:
    """A forked child running one piece of work; see :func:`start_child`."""

    def __init__(self, pid: int, fd: int) -> None:
        self.pid = pid
        self.fd = fd
        self.done = False

    def wait(self, until: Deadline) -> Any:
        """The child's result, or None when ``until`` expires first (the child is then still
        running: call :meth:`stop`). An exception raised by the work is raised here."""
        chunks: list[bytes] = []
        while True:
            left = None if until.unlimited else until.remaining()
            if left is not None and left <= 0:
                return None
            ready, _, _ = select.select([self.fd], [], [], left)
            if not ready:
                return None
            data = os.read(self.fd, 1 << 20)
            if not data:
                break
            chunks.append(data)
        status = self._reap(block=True)
        if not chunks:
            raise ChildFailedError(f"the child process ended without an answer ({status})")
        kind, value = pickle.loads(b"".join(chunks))
        if kind == "error":
            raise value
        return value

    def stop(self) -> None:
        """Kill the child if it still runs, reap it and close the pipe (idempotent)."""
        if not self.done:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGKILL)
            self._reap(block=True)
        with contextlib.suppress(OSError):
            os.close(self.fd)

    def _reap(self, *, block: bool) -> str:
        if self.done:
            return "reaped"
        while True:
            try:
                pid, status = os.waitpid(self.pid, 0 if block else os.WNOHANG)
                break
            except InterruptedError:  # pragma: no cover - retried by Python already
                continue
            except ChildProcessError:
                self.done = True
                return "reaped"
        if pid == 0:
            return "running"
        self.done = True
        if os.WIFSIGNALED(status):
            return f"killed by {signal.Signals(os.WTERMSIG(status)).name}"
        return f"exit status {os.WEXITSTATUS(status)}"


def start_child(work: Callable[[], Any]) -> Child:
    """Fork a child that runs ``work()`` and sends its result (or its exception) back."""
    for stream in (sys.stdout, sys.stderr):  # nothing buffered is copied into the child
        with contextlib.suppress(Exception):
            stream.flush()
    read_fd, write_fd = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - runs in the child, reported through the pipe
        os.close(read_fd)
        code = 0
        try:
            _prepare_child(parent)
            try:
                out: tuple[str, Any] = ("ok", work())
            except BaseException as exc:  # sent to the parent, raised there
                out = ("error", exc)
            try:
                payload = pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL)
            except Exception as exc:  # an unpicklable result or exception
                payload = pickle.dumps(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
            view = memoryview(payload)
            while view:
                view = view[os.write(write_fd, view) :]
        except BaseException:  # the parent sees an empty answer
            code = 1
        finally:
            os._exit(code)
    os.close(write_fd)
    return Child(pid, read_fd)


def _prepare_child(parent: int) -> None:  # pragma: no cover - runs in the child
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent is gone already
        os._exit(1)
    highspy = sys.modules.get("highspy")
    if highspy is not None:
        with contextlib.suppress(Exception):
            highspy.Highs.resetGlobalScheduler(False)
