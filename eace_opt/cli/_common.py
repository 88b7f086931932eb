"""Helpers shared by the subcommands: argument types, option parsing, output checks, consoles.

The ``argparse`` types here raise :class:`argparse.ArgumentTypeError`, so a bad value is one
line and exit 2 at parse time, before any file is read or any solver runs.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import unicodedata
from collections.abc import Callable, Collection, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from eace_opt.cli import CLIError

if TYPE_CHECKING:  # rich is imported when a console or a progress bar is made
    from rich.console import Console

__all__ = [
    "check_empty_dir",
    "check_output_dir",
    "clamp_jobs",
    "console",
    "explorable_progress",
    "name_list",
    "non_negative_int",
    "parse_assignments",
    "positive_float",
    "positive_int",
    "safe_stem",
    "seconds",
]


def console() -> Console:
    """A rich console on the current ``sys.stdout`` (wide enough for result tables)."""
    from rich.console import Console

    return Console(file=sys.stdout, width=max(120, Console(file=sys.stdout).width))


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def seconds(text: str) -> float:
    """A time limit: a finite number of seconds ``> 0`` (leave the option out for no limit)."""
    x = _number(text)
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(
            f"{text} must be a finite number of seconds > 0 (leave it out for no limit)"
        )
    return x


def positive_float(text: str) -> float:
    """A finite number ``> 0``."""
    x = _number(text)
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"{text} must be a finite number > 0")
    return x


def non_negative_float(text: str) -> float:
    """A finite number ``>= 0`` (a weight)."""
    x = _number(text)
    if not (math.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"{text} must be a finite number >= 0")
    return x


def _integer(text: str, low: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"{text} must be an integer >= {low}")
    return value


def non_negative_int(text: str) -> int:
    """An integer ``>= 0`` (a seed)."""
    return _integer(text, 0)


def positive_int(text: str) -> int:
    """An integer ``>= 1`` (a count: tours, seeds, jobs)."""
    return _integer(text, 1)


def name_list(known: Collection[str], what: str) -> Callable[[str], list[str]]:
    """An argparse type: a non-empty comma-separated list of names from ``known``."""

    def parse(text: str) -> list[str]:
        names = [s.strip() for s in text.split(",") if s.strip()]
        if not names:
            raise argparse.ArgumentTypeError(f"give at least one {what} ({', '.join(known)})")
        bad = [s for s in names if s not in known]
        if bad:
            raise argparse.ArgumentTypeError(
                f"unknown {what} {bad[0]!r}; known: {', '.join(known)}"
            )
        return names

    return parse


def parse_assignments(items: Sequence[str] | None) -> dict[str, Any]:
    """``KEY=VALUE`` strings as a dict; values are JSON literals when they parse, else text."""
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            raise CLIError(f"--set: expected KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(value)
        except (json.JSONDecodeError, RecursionError):
            out[key] = value
    return out


def clamp_jobs(jobs: int, work: int) -> int:
    """``jobs`` capped by the number of tasks and of CPUs; says so on stderr when it caps."""
    cpus = os.cpu_count() or 1
    limit = max(1, min(work, cpus))
    if jobs <= limit:
        return jobs
    reason = f"{work} task(s)" if work <= cpus else f"{cpus} CPU(s)"
    print(f"eace: --jobs {jobs} reduced to {limit} ({reason})", file=sys.stderr)
    return limit


def check_output_dir(path: Path, option: str = "--output") -> Path:
    """Fail early when ``path`` cannot be an output folder (a file, or not writable)."""
    if path.exists() and not path.is_dir():
        raise CLIError(f"{option}: {path} is a file, not a folder")
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        raise CLIError(f"{option}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise CLIError(f"{option}: {existing} is not writable")
    return path


def check_empty_dir(
    path: Path, force: bool, option: str = "--out", hint: str = "use --force to overwrite"
) -> Path:
    """:func:`check_output_dir`, and refuse a folder with files in it unless ``force``;
    ``hint`` says what to do instead."""
    check_output_dir(path, option)
    if path.is_dir() and any(path.iterdir()) and not force:
        raise CLIError(f"{option}: {path} exists and is not empty ({hint})")
    return path


def safe_stem(name: str, fallback: str) -> str:
    """A file name stem made from an instance ``name``: no path separators, no control
    characters, no leading dot, at most 200 characters; ``fallback`` when nothing is left."""
    cleaned = "".join(
        "_" if c in "/\\" or unicodedata.category(c).startswith("C") else c for c in name
    )
    cleaned = cleaned.strip().lstrip(".").strip()[:200]
    if not cleaned.strip("_"):
        cleaned = "".join(c for c in fallback if c not in "/\\" and c.isprintable()).lstrip(".")
    return cleaned or "instance"


@contextmanager
def explorable_progress() -> Iterator[Callable[[int, int], None] | None]:
    """A transient progress bar for a world's explorable set on an interactive stderr.

    Yields the callback to hand to ``make_world``/``run_experiment`` (None when stderr is not
    a terminal); the bar only shows when the set is computed, not read from the cache.
    """
    if not sys.stderr.isatty():
        yield None
        return
    from rich.progress import Progress

    bar = Progress(transient=True)
    task = bar.add_task("explorable set", total=None)

    def update(done: int, total: int) -> None:
        if not bar.live.is_started:
            bar.start()
        bar.update(task, completed=done, total=total)

    try:
        yield update
    finally:
        bar.stop()
