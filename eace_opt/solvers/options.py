"""Checks of solver arguments, shared by the registry and the solvers' option checkers.

Each check raises :class:`~eace_opt.errors.InvalidParameterError` naming the argument, so a bad
``time_limit``, ``seed`` or option is reported in one line before any solving starts.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Collection
from typing import Any

from eace_opt.errors import InvalidParameterError

__all__ = ["check_choice", "check_flag", "check_int", "check_number", "check_seed", "check_time"]


def check_number(
    value: Any, field: str, *, low: float = 0.0, high: float = math.inf, low_open: bool = False
) -> float:
    """``value`` as a float when it is a finite real number in ``[low, high]`` (``low_open``:
    above ``low``)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    x = float(value) if ok else math.nan
    if not (math.isfinite(x) and (x > low if low_open else x >= low) and x <= high):
        if math.isinf(high):
            where = f"{'>' if low_open else '>='} {low:g}" if math.isfinite(low) else ""
        else:
            where = f"in {'(' if low_open else '['}{low:g}, {high:g}]"
        raise InvalidParameterError(
            f"must be a finite number {where}, got {value!r}".replace("  ", " "), field=field
        )
    return x


def check_int(value: Any, field: str, *, low: int = 0) -> int:
    """``value`` as an int when it is an integer ``>= low`` (a bool is not an integer here)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise InvalidParameterError(f"must be an integer >= {low}, got {value!r}", field=field)
    return int(value)


def check_flag(value: Any, field: str) -> bool:
    """``value`` when it is a bool (``"false"`` is not one)."""
    if not isinstance(value, bool):
        raise InvalidParameterError(f"must be true or false, got {value!r}", field=field)
    return value


def check_choice(value: Any, field: str, choices: Collection[str]) -> str:
    """``value`` when it is one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise InvalidParameterError(
            f"must be one of {', '.join(choices)}, got {value!r}", field=field
        )
    return value


def check_time(value: Any, field: str = "time_limit") -> float | None:
    """A time limit: ``None`` (no limit) or a finite number of seconds ``>= 0``."""
    return None if value is None else check_number(value, field)


def check_seed(value: Any, field: str = "seed") -> int | None:
    """A random seed: ``None`` or an integer ``>= 0``."""
    return None if value is None else check_int(value, field)
