"""The worlds of an experiment grid: built-in environments and file worlds.

A grid's world is a built-in environment (``1``, ``"env2"``, ``"lab"``, ...) or a
:class:`FileWorld`: a world file or mesh with the geometry options of ``--world``, loaded
through :func:`~eace_opt.exploration.world_loader.load_world` like ``eace explore --world``.
A file world is named in ``runs.csv`` and as its folder by its :attr:`FileWorld.label`, the
file's name without its suffix, reduced to letters, digits and ``.-_`` (so the export of
``env3`` to ``env3.json`` runs into the same ``env3/...`` folders and rows as ``--envs 3``).

:func:`grid_name`, :func:`grid_world` and :func:`grid_config` take either kind.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from eace_opt.errors import InvalidInstanceError
from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.worlds import World, env_name, env_scenario, make_world
from eace_opt.robots import SCENARIOS, Scenario

__all__ = [
    "FileWorld",
    "GridWorld",
    "file_label",
    "grid_config",
    "grid_name",
    "grid_world",
]


def file_label(path: str | Path) -> str:
    """The name of a file world in a grid: its file's stem, letters, digits and ``.-_`` only."""
    label = re.sub(r"[^A-Za-z0-9._-]", "_", Path(path).stem).lstrip(".")
    return label or "world"


@dataclass(frozen=True)
class FileWorld:
    """A world file or mesh with the geometry options of ``--world`` (``None``: the file's)."""

    path: str
    """The file, as an absolute path (the grid's workers load it there)."""
    label: str = ""
    up: str | None = None
    scale: float | None = None
    translate: tuple[float, float, float] | None = None
    crop: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    start: tuple[float, float] | None = None
    resolution: float | None = None
    scenario: str | None = None
    memory_limit: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", str(Path(self.path).resolve()))
        if not self.label:
            object.__setattr__(self, "label", file_label(self.path))

    def __lt__(self, other: object) -> bool:
        return _rank(self) < _rank(other)

    def __gt__(self, other: object) -> bool:
        return _rank(self) > _rank(other)

    def describe(self) -> dict[str, Any]:
        """What decides this world, as a grid's records keep it."""
        d = {k: v for k, v in self.__dict__.items() if k not in ("label", "memory_limit")}
        return {k: v for k, v in d.items() if v is not None}

    def world(self) -> World:
        """The world as loaded (once per process); errors name the file and field."""
        return _load(self)

    def load(self, progress: Callable[[int, int], None] | None = None) -> World:
        """The world (loaded once per process), with its explorable set computed or cached."""
        world = _load(self)
        cfg = grid_config(self, MissionConfig())
        world.explorable_for(cfg.uav, cfg.ugv, progress=progress)
        return world

    def scenario_and_resolution(self) -> tuple[Scenario, float]:
        """The robot parameters and voxel size the world is explored with (no mesh read)."""
        return _scenario_and_resolution(self)


def _rank(world: object) -> tuple[int, str]:
    """Order of a grid's worlds in its keys: built-in worlds, then file worlds by label."""
    return (1, world.label) if isinstance(world, FileWorld) else (0, str(world))


GridWorld = int | str | FileWorld
"""A world of a grid: a built-in environment or a file world."""


@functools.lru_cache(maxsize=4)
def _load(ref: FileWorld) -> World:
    from eace_opt.exploration.mesh_world import MeshTransform
    from eace_opt.exploration.world_loader import load_world

    transform = None
    if ref.up is not None or ref.scale is not None or ref.translate is not None:
        transform = MeshTransform(
            scale=ref.scale if ref.scale is not None else 1.0,
            up=ref.up or "z",
            translation=ref.translate or (0.0, 0.0, 0.0),
        )
    return load_world(
        ref.path,
        transform=transform,
        crop=ref.crop,
        start_xy=ref.start,
        resolution=ref.resolution,
        scenario=ref.scenario,
        memory_limit=ref.memory_limit,
    )


@functools.lru_cache(maxsize=16)
def _scenario_and_resolution(ref: FileWorld) -> tuple[Scenario, float]:
    name, resolution = "simulation", 0.1
    if Path(ref.path).suffix.lower() == ".json":
        from eace_opt.exploration.world_file import read_world_file

        spec = read_world_file(ref.path)
        name, resolution = spec.scenario, spec.resolution
    name = ref.scenario or name
    if name not in SCENARIOS:
        raise InvalidInstanceError(f"{ref.path}: unknown scenario {name!r}", field="scenario")
    return SCENARIOS[name], float(ref.resolution or resolution)


def grid_name(env: GridWorld) -> str:
    """The name of a grid's world in ``runs.csv`` and its folder (a row's name stays as is)."""
    if isinstance(env, FileWorld):
        return env.label
    try:
        return env_name(env)
    except InvalidInstanceError:
        return str(env)


def grid_world(env: GridWorld, progress: Callable[[int, int], None] | None = None) -> World:
    """The world of a grid's entry (built-in worlds and explorable sets from the cache)."""
    if isinstance(env, FileWorld):
        return env.load(progress)
    return make_world(env, progress=progress)


def grid_config(env: GridWorld, cfg: MissionConfig) -> MissionConfig:
    """``cfg`` with the world's scenario and, for a file world, its voxel size (the roadmap's
    too), as ``eace explore --world`` runs it."""
    if not isinstance(env, FileWorld):
        return cfg.with_scenario(env_scenario(env))
    scenario, resolution = env.scenario_and_resolution()
    cfg = cfg.with_scenario(scenario)
    if resolution != cfg.mission.resolution_m:
        cfg = replace(cfg, mission=replace(cfg.mission, resolution_m=resolution))
    return cfg
