"""Finished-mission markers: what lets an interrupted grid resume without losing work.

A mission of a grid runs in a staging folder under ``<out>/.unfinished/`` and writes its files
there (each atomically); its marker ``done.json`` (the mission's parameters, the package
version and its ``runs.csv`` row) is written last, and only then is the folder moved to its
place (:func:`publish`, one ``rename``). So a mission folder outside the staging area either
holds a marker and every file, or is a left-over of an older layout and counts as not
finished. Whatever a stopped run leaves in the staging area is removed by
:func:`clear_staging` (after a stop, and before the next run).

:func:`read_finished` is the resume check: the row of a finished mission made with the same
parameters and package version, ``None`` for a mission still to run, and
:class:`ResumeMismatch` (one line naming the marker and the first field that differs) when
the folder holds a mission made differently.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from eace_opt import __version__
from eace_opt.atomic import atomic_write_text
from eace_opt.errors import EaceError
from eace_opt.jsonable import dumps

__all__ = [
    "MARKER",
    "STAGING",
    "GridWriteError",
    "ResumeMismatch",
    "clear_staging",
    "clear_stale_temps",
    "first_difference",
    "publish",
    "read_finished",
    "write_marker",
]

MARKER = "done.json"
STAGING = ".unfinished"
FORMAT = "eace-mission-done/1"


class ResumeMismatch(EaceError):
    """A finished mission in the folder was made with other parameters or package version."""


def _plain(value: Any) -> Any:
    """``value`` as the JSON data a marker holds (tuples become lists, numpy values numbers)."""
    return json.loads(dumps(value))


def first_difference(ours: Any, theirs: Any, where: str = "") -> str | None:
    """The dotted name of the first field where two JSON values differ (``None``: equal)."""
    if isinstance(ours, dict) and isinstance(theirs, dict):
        for key in sorted(set(ours) | set(theirs)):
            sub = f"{where}.{key}" if where else key
            if key not in ours or key not in theirs:
                return sub
            found = first_difference(ours[key], theirs[key], sub)
            if found is not None:
                return found
        return None
    return None if ours == theirs else (where or "(value)")


def _field(data: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(data, dict) or part not in data:
            return "(absent)"
        data = data[part]
    return data


def write_marker(folder: str | Path, params: Mapping[str, Any], row: Mapping[str, Any]) -> Path:
    """Write ``done.json`` into a finished mission's folder (after every other file)."""
    marker = {"format": FORMAT, "version": __version__, "params": params, "row": row}
    return atomic_write_text(Path(folder) / MARKER, dumps(marker, indent=1))


def read_finished(folder: str | Path, params: Mapping[str, Any]) -> dict[str, Any] | None:
    """The ``runs.csv`` row of the finished mission in ``folder`` made with ``params``.

    ``None`` when the folder holds no marker (the mission has to run); an unreadable marker
    counts as none (it is written atomically, so only a foreign file can be unreadable).
    Raises :class:`ResumeMismatch` when the marker's package version or parameters differ.
    """
    path = Path(folder) / MARKER
    try:
        marker = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(marker, dict) or marker.get("format") != FORMAT:
        return None
    if marker.get("version") != __version__:
        raise ResumeMismatch(
            f"{path}: made by eace-opt {marker.get('version')}, this is {__version__} "
            "(resume with the same version, or use a new --out)"
        )
    ours = _plain(params)
    field = first_difference(ours, marker.get("params"))
    if field is not None:
        raise ResumeMismatch(
            f"{path}: params.{field} is {_field(marker.get('params'), field)!r} there and "
            f"{_field(ours, field)!r} here (resume with the same parameters, or use a new --out)"
        )
    row = marker.get("row")
    return dict(row) if isinstance(row, dict) else None


def publish(staged: Path, final: Path) -> Path:
    """Move a finished mission's folder from the staging area to its place (one rename).

    A folder already at ``final`` has no marker (or the run was started with ``--force``):
    it is removed first.
    """
    if final.exists():
        shutil.rmtree(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    os.replace(staged, final)
    return final


def clear_staging(out: str | Path) -> None:
    """Remove what stopped runs left in ``<out>/.unfinished`` (half-run missions)."""
    shutil.rmtree(Path(out) / STAGING, ignore_errors=True)


class GridWriteError(EaceError):
    """A file of a grid could not be written (disk full, file-size limit, read-only folder).

    The grid stops at the first such error; the message names the file and says how many
    missions were finished and kept, so a later resume completes the rest.
    """


def clear_stale_temps(out: str | Path, names: tuple[str, ...]) -> None:
    """Remove the temporary files a killed writer left beside ``names`` in ``out``."""
    for name in names:
        for tmp in Path(out).glob(f".{name}.*.tmp*"):
            tmp.unlink(missing_ok=True)
