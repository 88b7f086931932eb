"""Memory estimates checked before large allocations, with one clear error when they cannot fit.

:func:`check_fits` compares an estimate in bytes with the memory the operating system reports
as available (``MemAvailable`` of ``/proc/meminfo``; where that is unknown the check passes)
and raises :class:`InsufficientMemoryError` with a one-line message naming what needed it.
"""

from __future__ import annotations

from pathlib import Path

from eace_opt.errors import EaceError

__all__ = ["InsufficientMemoryError", "available_bytes", "check_fits", "dense_matrix_bytes"]


class InsufficientMemoryError(EaceError, MemoryError):
    """An allocation was refused before it started because its estimate exceeds free memory."""


def available_bytes() -> int | None:
    """Bytes of memory available to a new allocation (Linux ``MemAvailable``), None if unknown."""
    try:
        text = Path("/proc/meminfo").read_text()
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("MemAvailable:"):
            parts = line.split()
            return int(parts[1]) * 1024
    return None


def dense_matrix_bytes(n: int, itemsize: int = 8) -> int:
    """Bytes of a dense ``n × n`` matrix with entries of ``itemsize`` bytes."""
    return int(n) * int(n) * int(itemsize)


def check_fits(need: int, what: str, available: int | None = None) -> None:
    """Raise :class:`InsufficientMemoryError` when ``need`` bytes exceed the available memory.

    ``available`` overrides the operating system's figure (None: ask it; unknown: pass)."""
    if need < 0:
        raise ValueError(f"a memory estimate cannot be negative, got {need}")
    avail = available_bytes() if available is None else available
    if avail is not None and need > avail:
        raise InsufficientMemoryError(
            f"{what} needs about {need / 2**20:.1f} MiB, only {avail / 2**20:.1f} MiB available"
        )
