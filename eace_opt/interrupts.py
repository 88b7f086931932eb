"""SIGINT and SIGTERM as one exception, so a long run stops the same way for either.

:func:`stop_on_signals` turns both signals into :class:`Stopped` (a :class:`KeyboardInterrupt`,
so ``except Exception`` in a task never swallows it and every ``finally`` on the way out runs:
temporary files are removed, worker pools are shut down). A second signal while the run is
stopping is remembered, not raised, so the clean-up finishes. :func:`exit_code` gives the
shell's convention, 128 + signal number: 130 for SIGINT, 143 for SIGTERM.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = [
    "STOP_SIGNALS",
    "Deferred",
    "Stopped",
    "deferred_signals",
    "exit_code",
    "signal_name",
    "stop_on_signals",
]

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Stopped(KeyboardInterrupt):
    """A run stopped by a signal; ``signum`` says which (SIGINT for a plain Ctrl-C)."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        self.signum = int(signum)
        super().__init__(signal_name(signum))


def signal_name(signum: int) -> str:
    """``SIGINT``, ``SIGTERM``, ... for a signal number."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def exit_code(exc: BaseException) -> int:
    """128 + the signal that stopped the run (a bare KeyboardInterrupt counts as SIGINT)."""
    return 128 + (exc.signum if isinstance(exc, Stopped) else int(signal.SIGINT))


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """Raise :class:`Stopped` on the first SIGINT or SIGTERM inside the block.

    Only the main thread can receive signals in Python; elsewhere this does nothing. The
    previous handlers are restored on exit. Processes forked inside the block inherit the
    handlers, so a worker stopped by SIGTERM unwinds (and removes its temporary files) too.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired: list[int] = []

    def handler(signum: int, frame: FrameType | None) -> None:
        fired.append(signum)
        if len(fired) == 1:
            raise Stopped(signum)

    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, old in previous.items():
            signal.signal(s, old)


class Deferred:
    """The signal caught while :func:`deferred_signals` was active (``signum``, None if none)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.event = threading.Event()

    def is_set(self) -> bool:
        """Whether a signal arrived."""
        return self.event.is_set()

    def raise_if_set(self) -> None:
        """Raise :class:`Stopped` for the caught signal, if any."""
        if self.signum is not None:
            raise Stopped(self.signum)


@contextmanager
def deferred_signals(
    signals: tuple[int, ...] = STOP_SIGNALS, on_signal: Callable[[int], None] | None = None
) -> Iterator[Deferred]:
    """While the block runs (typically a native solver that would swallow an exception
    raised in its callbacks), SIGINT and SIGTERM are only recorded, and ``on_signal`` is
    called to ask the solver to stop; the caller raises :meth:`Deferred.raise_if_set` after.
    The previous handlers come back on exit. Main thread only (elsewhere nothing is caught).
    """
    caught = Deferred()
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        if caught.signum is None:
            caught.signum = int(signum)
        caught.event.set()
        if on_signal is not None:
            on_signal(signum)

    previous = {s: signal.signal(s, handler) for s in signals}
    try:
        yield caught
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
