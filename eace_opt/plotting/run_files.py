"""Read the folder one ``eace explore`` mission writes, for the viewer.

A run folder holds ``tours.json`` (the per-tour log), ``coverage.csv`` (explored share over
time) and ``map.npz`` (the final occupancy map); all three are required. The roadmap is
optional: ``roadmap.json`` (the final dual-layer PRM as :func:`eace_opt.roadmap.persist.save_prm`
writes it) when present, else the graphs of the last saved coupled instance
``instances/tour-NNN.json`` (the roadmap the planner saw at that tour), else none.
A missing or malformed file raises :class:`~eace_opt.errors.InstanceFormatError` naming it.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Hashable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from eace_opt.errors import InstanceFormatError
from eace_opt.mapping.occupancy import OccupancyMap

__all__ = [
    "REQUIRED_FILES",
    "ROADMAP_FILE",
    "Roadmap",
    "RunFiles",
    "read_coverage",
    "read_roadmap",
    "read_run",
]

REQUIRED_FILES = ("tours.json", "coverage.csv", "map.npz")
"""Files every run folder must hold."""

ROADMAP_FILE = "roadmap.json"
"""Name of the final roadmap in a run folder (optional)."""


@dataclass(frozen=True)
class Roadmap:
    """Both PRM layers as positions and edges, with the rendezvous edges (air → ground)."""

    air: dict[Hashable, NDArray[np.float64]]
    ground: dict[Hashable, NDArray[np.float64]]
    air_edges: list[tuple[Hashable, Hashable]]
    ground_edges: list[tuple[Hashable, Hashable]]
    projection: list[tuple[Hashable, Hashable]]
    source: str
    """File the roadmap was read from, relative to the run folder."""


@dataclass(frozen=True)
class RunFiles:
    """Everything the viewer shows, read from one run folder."""

    folder: Path
    log: dict[str, Any]
    mission_s: NDArray[np.float64]
    explored: NDArray[np.float64]
    occupancy: OccupancyMap
    roadmap: Roadmap | None = None


def read_run(folder: str | Path) -> RunFiles:
    """Read a run folder; a missing required file raises naming that file."""
    root = Path(folder)
    if not root.is_dir():
        raise InstanceFormatError(
            "not a folder (expected the output folder of 'eace explore')", path=str(root)
        )
    for name in REQUIRED_FILES:
        if not (root / name).is_file():
            raise InstanceFormatError(
                "missing (RUN_DIR must be a folder written by 'eace explore')",
                path=str(root / name),
            )
    log = _read_json(root / "tours.json")
    if not isinstance(log, dict) or not isinstance(log.get("tours"), list):
        raise InstanceFormatError(
            "not a tour log: field 'tours' missing", path=str(root / "tours.json")
        )
    mission_s, explored = read_coverage(root / "coverage.csv")
    return RunFiles(
        folder=root,
        log=log,
        mission_s=mission_s,
        explored=explored,
        occupancy=OccupancyMap.load(root / "map.npz"),
        roadmap=read_roadmap(root),
    )


def read_coverage(path: str | Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mission time (s) and explored share (0..1) columns of a ``coverage.csv``."""
    p = Path(path)
    t: list[float] = []
    e: list[float] = []
    with open(p, newline="") as fh:
        reader = csv.DictReader(fh)
        if not reader.fieldnames or not {"mission_s", "explored"} <= set(reader.fieldnames):
            raise InstanceFormatError(
                "header must name 'mission_s' and 'explored'", path=str(p), line=1
            )
        for line, row in enumerate(reader, start=2):
            try:
                t.append(float(row["mission_s"]))
                e.append(float(row["explored"]))
            except (TypeError, ValueError) as exc:
                raise InstanceFormatError(f"bad number: {exc}", path=str(p), line=line) from None
    return np.asarray(t, dtype=float), np.asarray(e, dtype=float)


def read_roadmap(folder: str | Path) -> Roadmap | None:
    """The final roadmap of a run folder, else the last tour instance's graphs, else None."""
    root = Path(folder)
    final = root / ROADMAP_FILE
    if final.is_file():
        return _roadmap_from_prm(_read_json(final), ROADMAP_FILE, final)
    instances = sorted((root / "instances").glob("tour-*.json"))
    if not instances:
        return None
    last = instances[-1]
    return _roadmap_from_coupled(_read_json(last), f"instances/{last.name}", last)


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InstanceFormatError(f"cannot read JSON: {exc}", path=str(path)) from None


def _roadmap_from_prm(d: Any, source: str, path: Path) -> Roadmap:
    """From the ``eace-dual-prm`` layout: nodes ``[id, x, y, z, reward, yaw]``."""
    if not isinstance(d, dict) or d.get("format") != "eace-dual-prm":
        raise InstanceFormatError("not an eace-dual-prm roadmap", path=str(path))
    try:
        return Roadmap(
            air={int(r[0]): np.asarray(r[1:4], dtype=float) for r in d["air_nodes"]},
            ground={int(r[0]): np.asarray(r[1:4], dtype=float) for r in d["ground_nodes"]},
            air_edges=[(int(r[0]), int(r[1])) for r in d["air_edges"]],
            ground_edges=[(int(r[0]), int(r[1])) for r in d["ground_edges"]],
            projection=[(int(a), int(g)) for a, g in d["projection"]],
            source=source,
        )
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InstanceFormatError(f"malformed roadmap: {exc!r}", path=str(path)) from None


def _roadmap_from_coupled(d: Any, source: str, path: Path) -> Roadmap:
    """From the ``eace-coupled`` layout: ``uav``/``ugv`` with nodes ``{id, pos}`` and edges."""
    if not isinstance(d, dict) or d.get("format") != "eace-coupled":
        raise InstanceFormatError("not an eace-coupled instance", path=str(path))

    def nodes(layer: dict[str, Any]) -> dict[Hashable, NDArray[np.float64]]:
        return {n["id"]: np.asarray(n["pos"], dtype=float) for n in layer["nodes"]}

    def edges(layer: dict[str, Any]) -> list[tuple[Hashable, Hashable]]:
        return [(e[0], e[1]) for e in layer["edges"]]

    try:
        return Roadmap(
            air=nodes(d["uav"]),
            ground=nodes(d["ugv"]),
            air_edges=edges(d["uav"]),
            ground_edges=edges(d["ugv"]),
            projection=[(a, g) for a, g in d["projection"]],
            source=source,
        )
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InstanceFormatError(f"malformed coupled instance: {exc!r}", path=str(path)) from None
