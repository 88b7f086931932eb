"""One clock for a whole solve: a :class:`Deadline` created when the solve starts and passed
down to every step (distance preparation, model building, the search, validation, writing).

A deadline is built from a time limit in seconds (``None``: no limit) and a clock
(``time.perf_counter`` unless a test passes a fake one). ``spent`` charges seconds already
used before the deadline was made (``eace solve`` charges reading the instance file).
:meth:`Deadline.remaining` is what a step may still use; :meth:`Deadline.share` a part of it
for a sub-step (a warm start, the root cut loop) so the rest is left for the others.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

__all__ = ["WRITE_RESERVE_S", "Deadline"]

WRITE_RESERVE_S = 0.05
"""Seconds a solver leaves at the end of its limit for building the result (recounting the
route) and for the caller's validation and writing: a route of thousands of nodes takes a few
milliseconds to check and write."""


class Deadline:
    """A point in time by which a solve must be finished.

    ``limit`` is in seconds (``None`` or ``inf``: never expires); ``clock`` returns seconds
    (monotonic); ``spent`` is subtracted from the limit at once (time used before the
    deadline was created but charged to it).
    """

    def __init__(
        self,
        limit: float | None,
        *,
        clock: Callable[[], float] = time.perf_counter,
        spent: float = 0.0,
    ) -> None:
        if limit is not None and not (float(limit) >= 0):
            raise ValueError(f"time limit must be >= 0 or None, got {limit!r}")
        if not (float(spent) >= 0):
            raise ValueError(f"spent must be >= 0, got {spent!r}")
        self.limit = None if limit is None or math.isinf(float(limit)) else float(limit)
        self.clock = clock
        self.spent = float(spent)
        self.started = clock()
        self.end = math.inf if self.limit is None else self.started + self.limit - self.spent

    @classmethod
    def of(cls, deadline: Deadline | None, time_limit: float | None) -> Deadline:
        """``deadline`` when one is given, else a new deadline for ``time_limit`` from now."""
        return deadline if deadline is not None else cls(time_limit)

    @property
    def unlimited(self) -> bool:
        """Whether there is no limit at all."""
        return self.limit is None

    def elapsed(self) -> float:
        """Seconds charged so far (``spent`` plus the time since creation)."""
        return self.spent + self.clock() - self.started

    def remaining(self, reserve: float = 0.0) -> float:
        """Seconds left before the deadline, less ``reserve``, never below 0 (``inf`` when
        unlimited)."""
        if self.limit is None:
            return math.inf
        return max(0.0, self.end - self.clock() - reserve)

    def expired(self, reserve: float = 0.0) -> bool:
        """Whether fewer than ``reserve`` seconds are left (the deadline has passed when 0)."""
        return self.limit is not None and self.end - self.clock() <= reserve

    def seconds(self, reserve: float = 0.0) -> float | None:
        """:meth:`remaining` as a solver's ``time_limit`` argument: ``None`` when unlimited."""
        return None if self.limit is None else self.remaining(reserve)

    def share(self, fraction: float, cap: float = math.inf, *, default: float = 1.0) -> float:
        """``fraction`` of the seconds left, at most ``cap``; ``min(default, cap)`` when
        unlimited (a sub-step still needs a finite budget)."""
        if self.limit is None:
            return min(default, cap)
        return min(cap, fraction * self.remaining())

    def early(self, reserve: float) -> Deadline:
        """A deadline on the same clock that expires ``reserve`` seconds before this one (a
        step leaves that time to the steps after it)."""
        other = Deadline(None, clock=self.clock)
        other.limit, other.spent, other.started = self.limit, self.spent, self.started
        other.end = self.end - max(0.0, float(reserve))
        if other.limit is not None:
            other.limit = max(0.0, other.limit - max(0.0, float(reserve)))
        return other

    def __repr__(self) -> str:
        if self.limit is None:
            return "Deadline(None)"
        return f"Deadline({self.limit:g}, remaining={self.remaining():.3f})"
