"""World files (``"format": "eace-world"``, version 1): read, validate and write.

A world file describes a ground-truth world by its sources — solid boxes and mesh files with
their transforms — plus bounds, resolution, start and scenario; ``docs/world-format.md``
documents it and ``docs/world-format.schema.json`` is its JSON Schema. The reader checks every
field and refuses unknown keys; each error is one line naming the file and the field. Mesh
paths are relative to the world file. :func:`eace_opt.exploration.world_loader.build_world`
turns a :class:`WorldSpec` into a :class:`~eace_opt.exploration.worlds.World`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from eace_opt.atomic import atomic_write_text
from eace_opt.boxes import Box
from eace_opt.errors import InstanceFormatError, InvalidInstanceError
from eace_opt.exploration.mesh_world import UP_AXES, MeshTransform
from eace_opt.robots import SCENARIOS

__all__ = [
    "FORMAT",
    "VERSION",
    "MeshSource",
    "WorldSpec",
    "parse_world_spec",
    "read_world_file",
    "spec_to_dict",
    "write_world_file",
]

FORMAT = "eace-world"
VERSION = 1

_TOP_KEYS = (
    "format", "version", "name", "scenario", "resolution", "bounds", "start", "frame",
    "boxes", "meshes", "crop", "metadata",
)  # fmt: skip
_MESH_KEYS = ("path", "scale", "up", "rotation", "translation")
_BOX_KEYS = ("lo", "hi", "kind")
_RANGE_KEYS = ("min", "max")

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class MeshSource:
    """One mesh file (``path`` as written: relative to the world file) and its transform."""

    path: str
    transform: MeshTransform = field(default_factory=MeshTransform)


@dataclass(frozen=True)
class WorldSpec:
    """Everything a world file says. ``None`` bounds / start are derived when the world is
    built (bounds from the geometry, start near the centre where the UGV fits)."""

    name: str
    resolution: float = 0.1
    scenario: str = "simulation"
    bounds_min: Vec3 | None = None
    bounds_max: Vec3 | None = None
    start_xy: tuple[float, float] | None = None
    frame: bool = False
    boxes: tuple[Box, ...] = ()
    meshes: tuple[MeshSource, ...] = ()
    crop_min: Vec3 | None = None
    crop_max: Vec3 | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    base_dir: Path = Path(".")

    def mesh_paths(self) -> list[Path]:
        """The mesh files, resolved against :attr:`base_dir`."""
        return [self.base_dir / m.path for m in self.meshes]


class _Reader:
    """Field checks that raise one-line :class:`InstanceFormatError` naming file and field."""

    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, fld: str, message: str) -> InstanceFormatError:
        return InstanceFormatError(f"{fld}: {message}" if fld else message, path=self.where)

    def keys(self, obj: Any, fld: str, known: Sequence[str]) -> Mapping[str, Any]:
        if not isinstance(obj, dict):
            raise self.fail(fld, f"must be an object, got {type(obj).__name__}")
        for key in obj:
            if key not in known:
                name = f"{fld}.{key}" if fld else str(key)
                raise self.fail(name, f"unknown key (known: {', '.join(known)})")
        return obj

    def number(self, value: Any, fld: str, *, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(fld, f"must be a number, got {json.dumps(value)[:40]}")
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(fld, f"must be finite, got {x}")
        if positive and x <= 0:
            raise self.fail(fld, f"must be > 0, got {x:g}")
        return x

    def vector(self, value: Any, fld: str, n: int) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(fld, f"must be a list of {n} numbers")
        return tuple(self.number(v, f"{fld}[{i}]") for i, v in enumerate(value))

    def string(self, value: Any, fld: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(fld, "must be a non-empty string")
        return value

    def range3(self, value: Any, fld: str) -> tuple[Vec3, Vec3]:
        obj = self.keys(value, fld, _RANGE_KEYS)
        for key in _RANGE_KEYS:
            if key not in obj:
                raise self.fail(f"{fld}.{key}", "missing")
        lo = self.vector(obj["min"], f"{fld}.min", 3)
        hi = self.vector(obj["max"], f"{fld}.max", 3)
        for i, axis in enumerate("xyz"):
            if hi[i] <= lo[i]:
                raise self.fail(fld, f"max {axis} {hi[i]:g} must exceed min {axis} {lo[i]:g}")
        return lo, hi  # type: ignore[return-value]


def parse_world_spec(data: Any, where: str, base_dir: str | Path = ".") -> WorldSpec:
    """Validate a decoded world file; ``where`` names it in errors."""
    rd = _Reader(where)
    obj = rd.keys(data, "", _TOP_KEYS)
    if obj.get("format") != FORMAT:
        raise rd.fail("format", f"must be {FORMAT!r}, got {json.dumps(obj.get('format'))[:40]}")
    if "version" not in obj:
        raise rd.fail("version", "missing")
    if obj["version"] != VERSION or isinstance(obj["version"], bool):
        raise rd.fail("version", f"unsupported version {json.dumps(obj['version'])[:20]}")
    name = rd.string(obj["name"], "name") if "name" in obj else Path(where).stem
    scenario = obj.get("scenario", "simulation")
    if scenario not in SCENARIOS:
        known = ", ".join(SCENARIOS)
        raise rd.fail("scenario", f"unknown scenario {json.dumps(scenario)[:40]} (known: {known})")
    resolution = rd.number(obj.get("resolution", 0.1), "resolution", positive=True)
    bounds: tuple[Vec3 | None, Vec3 | None] = (None, None)
    if "bounds" in obj:
        b_lo, b_hi = rd.range3(obj["bounds"], "bounds")
        bounds = (b_lo, b_hi)
        if not b_lo[2] < 0.0 < b_hi[2]:
            raise rd.fail("bounds", "the floor is at z = 0: need min z < 0 < max z")
    start = None
    if "start" in obj:
        start = rd.vector(obj["start"], "start", 2)
    frame = obj.get("frame", False)
    if not isinstance(frame, bool):
        raise rd.fail("frame", "must be true or false")
    boxes = []
    raw_boxes = obj.get("boxes", [])
    if not isinstance(raw_boxes, list):
        raise rd.fail("boxes", "must be a list")
    for i, b in enumerate(raw_boxes):
        fld = f"boxes[{i}]"
        rd.keys(b, fld, _BOX_KEYS)
        for key in ("lo", "hi"):
            if key not in b:
                raise rd.fail(f"{fld}.{key}", "missing")
        lo = rd.vector(b["lo"], f"{fld}.lo", 3)
        hi = rd.vector(b["hi"], f"{fld}.hi", 3)
        kind = rd.string(b["kind"], f"{fld}.kind") if "kind" in b else "clutter"
        try:
            boxes.append(Box(lo, hi, kind))  # type: ignore[arg-type]
        except InvalidInstanceError as exc:
            raise rd.fail(fld, str(exc).removeprefix("box: ")) from None
    meshes = []
    raw_meshes = obj.get("meshes", [])
    if not isinstance(raw_meshes, list):
        raise rd.fail("meshes", "must be a list")
    for i, m in enumerate(raw_meshes):
        meshes.append(_mesh_source(rd, m, f"meshes[{i}]"))
    if not boxes and not meshes:
        raise rd.fail("", "a world needs at least one box or mesh (boxes, meshes)")
    if bounds[0] is None and not meshes:
        raise rd.fail("bounds", "missing (needed when the world has no mesh)")
    crop: tuple[Vec3 | None, Vec3 | None] = (None, None)
    if "crop" in obj:
        crop = rd.range3(obj["crop"], "crop")
    metadata = obj.get("metadata", {})
    if not isinstance(metadata, dict):
        raise rd.fail("metadata", "must be an object")
    return WorldSpec(
        name=name,
        resolution=resolution,
        scenario=scenario,
        bounds_min=bounds[0],
        bounds_max=bounds[1],
        start_xy=start,  # type: ignore[arg-type]
        frame=frame,
        boxes=tuple(boxes),
        meshes=tuple(meshes),
        crop_min=crop[0],
        crop_max=crop[1],
        metadata=dict(metadata),
        base_dir=Path(base_dir),
    )


def _mesh_source(rd: _Reader, m: Any, fld: str) -> MeshSource:
    rd.keys(m, fld, _MESH_KEYS)
    if "path" not in m:
        raise rd.fail(f"{fld}.path", "missing")
    path = rd.string(m["path"], f"{fld}.path")
    if Path(path).is_absolute():
        raise rd.fail(f"{fld}.path", "must be relative to the world file")
    scale = rd.number(m.get("scale", 1.0), f"{fld}.scale", positive=True)
    up = m.get("up", "z")
    if up not in UP_AXES:
        raise rd.fail(
            f"{fld}.up", f"must be one of {', '.join(UP_AXES)}, got {json.dumps(up)[:20]}"
        )
    rotation = None
    if "rotation" in m:
        if "up" in m:
            raise rd.fail(f"{fld}.rotation", "give either rotation or up, not both")
        rows = m["rotation"]
        if not isinstance(rows, list) or len(rows) != 3:
            raise rd.fail(f"{fld}.rotation", "must be 3 rows of 3 numbers")
        rotation = tuple(rd.vector(r, f"{fld}.rotation[{i}]", 3) for i, r in enumerate(rows))
    translation = rd.vector(m.get("translation", [0.0, 0.0, 0.0]), f"{fld}.translation", 3)
    try:
        transform = MeshTransform(scale, up, rotation, translation)  # type: ignore[arg-type]
    except InvalidInstanceError as exc:
        raise rd.fail(fld, str(exc)) from None
    return MeshSource(path, transform)


def read_world_file(path: str | Path) -> WorldSpec:
    """Read and validate a world file (mesh paths resolve against its folder)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InstanceFormatError("not a UTF-8 text file", path=str(p)) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InstanceFormatError(f"not JSON: {exc.msg}", path=str(p), line=exc.lineno) from None
    except RecursionError:
        raise InstanceFormatError("not JSON: nested too deeply", path=str(p)) from None
    return parse_world_spec(data, str(p), p.parent)


def spec_to_dict(spec: WorldSpec) -> dict[str, Any]:
    """The JSON object of a world file (defaults left out where they are derived)."""
    out: dict[str, Any] = {"format": FORMAT, "version": VERSION, "name": spec.name}
    out["scenario"] = spec.scenario
    out["resolution"] = spec.resolution
    if spec.bounds_min is not None and spec.bounds_max is not None:
        out["bounds"] = {"min": list(spec.bounds_min), "max": list(spec.bounds_max)}
    if spec.start_xy is not None:
        out["start"] = list(spec.start_xy)
    out["frame"] = spec.frame
    out["boxes"] = [b.to_dict() for b in spec.boxes]
    meshes = []
    for m in spec.meshes:
        t = m.transform
        entry: dict[str, Any] = {"path": m.path, "scale": t.scale}
        if t.rotation is not None:
            entry["rotation"] = [list(r) for r in t.rotation]
        else:
            entry["up"] = t.up
        entry["translation"] = list(t.translation)
        meshes.append(entry)
    out["meshes"] = meshes
    if spec.crop_min is not None and spec.crop_max is not None:
        out["crop"] = {"min": list(spec.crop_min), "max": list(spec.crop_max)}
    if spec.metadata:
        out["metadata"] = spec.metadata
    return out


def write_world_file(spec: WorldSpec, path: str | Path, *, force: bool = False) -> Path:
    """Write ``spec`` as a world file, atomically (one box or mesh per line)."""
    d = spec_to_dict(spec)
    lines = []
    for key, value in d.items():
        if key in ("boxes", "meshes") and value:
            items = ",\n".join(f"    {json.dumps(v)}" for v in value)
            lines.append(f'  "{key}": [\n{items}\n  ]')
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value)}")
    text = "{\n" + ",\n".join(lines) + "\n}\n"
    return atomic_write_text(path, text, force=force)
