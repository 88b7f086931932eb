"""Ground-truth worlds for simulated exploration: three environments built from boxes.

A :class:`World` holds the Open3D triangle mesh the sensors ray cast against, the analytic
ground-truth occupancy (same shape as an :class:`~eace_opt.mapping.occupancy.OccupancyMap`
over the world bounds) and the *explorable* set, the voxels some feasible sensor pose of
either robot can observe (the denominator of "explored %", the paper's
``(V_free ∪ V_occ) \\ V_res``; see :mod:`eace_opt.exploration.explorable`).

Conventions: metres, z up. The floor is a one-voxel slab ``z in [-r, 0]`` occupying the
bottom voxel layer of the map (``bounds_min[2] = -r``), so the ground is mapped and counted
like any other surface; bounding walls occupy the outermost voxels; there is no ceiling
(rays leaving through the top of the map end there). Both robots start at ``start_xy``,
which is the origin and free in every environment.

- **Env 1** (20 × 20 × 4 m): a 7.4 m tunnel 0.8 m high (the UAV needs
  ``min_flight_z_m + body_half_m = 1.2 m``; the 0.5 m UGV passes), scaffolding platforms at
  2.2 m and 2.6 m with objects on top (above the UGV LiDAR's view: 0.4 m + 5 m · tan 15°
  = 1.74 m), shelves, crates, pillars, an occluding wall with a door and an open centre.
- **Env 2** (30 × 25 × 4 m): six rooms around a corridor with doors (lintels at 2.2 m), a
  mezzanine, an aisle of shelves, pillars, a table the UGV can drive under.
- **Env 3** (12 × 12 × 3 m): one small cluttered room.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eace_opt.boxes import Box
from eace_opt.errors import InstanceFormatError, InvalidInstanceError
from eace_opt.exploration.explorable import cached_explorable
from eace_opt.exploration.world_builder import boxes_to_mesh, voxelise_boxes
from eace_opt.mapping.occupancy import FREE, OCCUPIED, OccupancyMap
from eace_opt.robots import UAVParams, UGVParams

if TYPE_CHECKING:
    import open3d as o3d

__all__ = ["ENVIRONMENTS", "World", "make_world", "world_boxes"]

_FORMAT = "eace-world-1"


class World:
    """A ground-truth world: boxes, mesh, ground-truth voxels, explorable voxels, start.

    Parameters
    ----------
    name
        Identifier (also part of the explorable cache key).
    boxes
        Solid boxes (floor and walls included).
    bounds_min, bounds_max
        Map bounds; ``bounds_max`` is snapped to a whole number of voxels.
    resolution
        Voxel size r in metres.
    start_xy
        Common start of both robots (must be free).
    mesh
        Triangle mesh; built from ``boxes`` when omitted.
    explorable
        Explorable voxels, when already known (e.g. loaded); otherwise computed on first
        access of :attr:`explorable` with default robot parameters.
    """

    def __init__(
        self,
        name: str,
        boxes: Sequence[Box],
        bounds_min: ArrayLike,
        bounds_max: ArrayLike,
        resolution: float = 0.1,
        start_xy: ArrayLike = (0.0, 0.0),
        *,
        mesh: o3d.geometry.TriangleMesh | None = None,
        explorable: NDArray[np.bool_] | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        if not boxes:
            raise InvalidInstanceError("a world needs at least one box", field="boxes")
        self.name = str(name)
        self.boxes: tuple[Box, ...] = tuple(boxes)
        template = OccupancyMap(bounds_min, bounds_max, resolution)
        self.resolution = template.resolution
        self.bounds_min = template.bounds_min
        self.bounds_max = template.bounds_max
        self.shape = template.shape
        self.start_xy = np.asarray(start_xy, dtype=np.float64).reshape(2)
        self.metadata: dict[str, Any] = dict(metadata or {})
        self.occupied: NDArray[np.bool_] = voxelise_boxes(
            self.boxes, self.bounds_min, self.shape, self.resolution
        )
        self.mesh = mesh if mesh is not None else boxes_to_mesh(self.boxes)
        if explorable is not None:
            explorable = np.asarray(explorable, dtype=bool)
            if explorable.shape != self.shape:
                raise InvalidInstanceError(
                    f"shape {explorable.shape} != world grid {self.shape}", field="explorable"
                )
        self._explorable = explorable
        self._scene: Any = None
        self._truth: OccupancyMap | None = None
        start = np.array([self.start_xy[0], self.start_xy[1], 0.5 * self.resolution])
        if self.ground_truth_map().states(start) != FREE:
            raise InvalidInstanceError(f"start {self.start_xy} is not free", field="start_xy")

    def __repr__(self) -> str:
        ext = self.bounds_max - self.bounds_min
        return (
            f"World({self.name!r}, {ext[0]:.1f}x{ext[1]:.1f}x{ext[2]:.1f} m, "
            f"{len(self.boxes)} boxes, grid {self.shape})"
        )

    # ------------------------------------------------------------------ maps
    def new_map(self) -> OccupancyMap:
        """An all-unknown occupancy map over the world bounds at the world resolution."""
        return OccupancyMap(self.bounds_min, self.bounds_max, self.resolution)

    def ground_truth_map(self) -> OccupancyMap:
        """Fully known map of the ground truth (occupied / free); cached, do not modify."""
        if self._truth is None:
            m = self.new_map()
            m.grid = np.where(self.occupied, OCCUPIED, FREE).astype(np.int8)
            self._truth = m
        return self._truth

    @property
    def free(self) -> NDArray[np.bool_]:
        """Ground-truth free voxels."""
        return ~self.occupied

    # ------------------------------------------------------------------ explorable set
    @property
    def explorable(self) -> NDArray[np.bool_]:
        """Voxels some feasible pose of either robot observes (computed and cached lazily)."""
        if self._explorable is None:
            self.compute_explorable()
        assert self._explorable is not None
        return self._explorable

    def has_explorable(self) -> bool:
        """Whether the explorable set is already available (no computation needed)."""
        return self._explorable is not None

    def compute_explorable(
        self,
        uav: UAVParams | None = None,
        ugv: UGVParams | None = None,
        *,
        cache_dir: str | Path | None = None,
        use_cache: bool = True,
        progress: Callable[[int, int], None] | None = None,
        **options: Any,
    ) -> NDArray[np.bool_]:
        """Compute (or load from the disk cache) and store the explorable set.

        See :func:`eace_opt.exploration.explorable.explorable_set` for ``options``.
        """
        self._explorable = cached_explorable(
            self,
            uav,
            ugv,
            cache_dir=cache_dir,
            use_cache=use_cache,
            progress=progress,
            **options,
        )
        return self._explorable

    # ------------------------------------------------------------------ ray casting / collisions
    def scene(self) -> Any:
        """Open3D ``RaycastingScene`` of the mesh (built once, then cached)."""
        if self._scene is None:
            import open3d as o3d

            scene = o3d.t.geometry.RaycastingScene()
            V = np.asarray(self.mesh.vertices, dtype=np.float32)
            T = np.asarray(self.mesh.triangles, dtype=np.uint32)
            # The stubs require dtype and device, which default to the array's and the CPU.
            scene.add_triangles(
                o3d.core.Tensor(V),  # type: ignore[call-overload]
                o3d.core.Tensor(T),  # type: ignore[call-overload]
            )
            self._scene = scene
        return self._scene

    def boxes_collide(self, centers: ArrayLike, half: ArrayLike) -> NDArray[np.bool_]:
        """``(N,)`` bool: box ``center ± half`` meets ground-truth occupied voxels or the border."""
        free = self.ground_truth_map().boxes_are_free(np.atleast_2d(centers), half)
        return ~np.asarray(free, dtype=bool)

    def segments_collide(
        self, A: ArrayLike, B: ArrayLike, half_extents: ArrayLike = (0.0, 0.0, 0.0)
    ) -> NDArray[np.bool_]:
        """``(N,)`` bool: the box swept from ``A`` to ``B`` touches ground-truth occupied space."""
        free = self.ground_truth_map().segments_are_free(
            np.atleast_2d(A), np.atleast_2d(B), half_extents
        )
        return ~np.asarray(free, dtype=bool)

    # ------------------------------------------------------------------ identity / io
    def definition(self) -> dict[str, Any]:
        """JSON-able definition (everything but the mesh and the explorable set)."""
        return {
            "format": _FORMAT,
            "name": self.name,
            "bounds_min": self.bounds_min.tolist(),
            "bounds_max": self.bounds_max.tolist(),
            "resolution": self.resolution,
            "start_xy": self.start_xy.tolist(),
            "boxes": [b.to_dict() for b in self.boxes],
            "metadata": self.metadata,
        }

    def key(self) -> str:
        """Stable hash of the definition (cache key component)."""
        text = json.dumps(self.definition(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def save(self, directory: str | Path) -> Path:
        """Write ``world.json``, ``mesh.ply`` and, when known, ``explorable.npz`` to a folder."""
        import open3d as o3d

        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        (d / "world.json").write_text(json.dumps(self.definition(), indent=1) + "\n")
        if not o3d.io.write_triangle_mesh(d / "mesh.ply", self.mesh, write_ascii=False):
            raise OSError(f"could not write {d / 'mesh.ply'}")
        if self._explorable is not None:
            np.savez_compressed(d / "explorable.npz", explorable=np.packbits(self._explorable))
        return d

    @classmethod
    def load(cls, directory: str | Path) -> World:
        """Read a world written by :meth:`save`."""
        import open3d as o3d

        d = Path(directory)
        path = d / "world.json"
        try:
            spec = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise InstanceFormatError(f"cannot read world: {exc}", path=str(path)) from exc
        if spec.get("format") != _FORMAT:
            raise InstanceFormatError(f"not an eace world (format {_FORMAT})", path=str(path))
        try:
            boxes = [Box.from_dict(b) for b in spec["boxes"]]
            kwargs = {k: spec[k] for k in ("bounds_min", "bounds_max", "resolution", "start_xy")}
        except (KeyError, TypeError) as exc:
            raise InstanceFormatError(f"missing or bad field: {exc}", path=str(path)) from exc
        mesh = o3d.io.read_triangle_mesh(d / "mesh.ply")
        if len(mesh.triangles) == 0:
            raise InstanceFormatError("mesh has no triangles", path=str(d / "mesh.ply"))
        world = cls(spec["name"], boxes, mesh=mesh, metadata=spec.get("metadata"), **kwargs)
        exp_path = d / "explorable.npz"
        if exp_path.exists():
            with np.load(exp_path) as data:
                bits = np.unpackbits(data["explorable"])[: int(np.prod(world.shape))]
            world._explorable = bits.astype(bool).reshape(world.shape)
        return world


# ---------------------------------------------------------------------- environment layouts
def _frame(x0: float, y0: float, x1: float, y1: float, h: float, r: float) -> list[Box]:
    """Floor slab (one voxel thick, below z = 0) and 0.2 m bounding walls of height ``h``."""
    t = 0.2
    return [
        Box((x0, y0, -r), (x1, y1, 0.0), "floor"),
        Box((x0, y0, 0.0), (x1, y0 + t, h), "wall"),
        Box((x0, y1 - t, 0.0), (x1, y1, h), "wall"),
        Box((x0, y0 + t, 0.0), (x0 + t, y1 - t, h), "wall"),
        Box((x1 - t, y0 + t, 0.0), (x1, y1 - t, h), "wall"),
    ]


def _platform(
    x0: float, y0: float, x1: float, y1: float, z: float, kind: str = "scaffold"
) -> list[Box]:
    """Slab ``[x0, x1] × [y0, y1]`` of 0.1 m at height ``z`` on four 0.2 m posts."""
    p = 0.2
    posts = [
        Box((x0, y0, 0.0), (x0 + p, y0 + p, z), kind),
        Box((x1 - p, y0, 0.0), (x1, y0 + p, z), kind),
        Box((x0, y1 - p, 0.0), (x0 + p, y1, z), kind),
        Box((x1 - p, y1 - p, 0.0), (x1, y1, z), kind),
    ]
    return [*posts, Box((x0, y0, z), (x1, y1, z + 0.1), kind)]


def _table(x0: float, y0: float, x1: float, y1: float, z: float) -> list[Box]:
    """Table top at height ``z`` on 0.1 m legs (free space underneath)."""
    return _platform(x0, y0, x1, y1, z, kind="clutter")


def _wall_x(
    y: float, x0: float, x1: float, h: float, doors: Sequence[tuple[float, float]], lintel: float
) -> list[Box]:
    """Wall along x at ``y`` (0.2 m thick) with door gaps ``[a, b]`` up to ``lintel``."""
    out, cur = [], x0
    for a, b in sorted(doors):
        if a > cur:
            out.append(Box((cur, y - 0.1, 0.0), (a, y + 0.1, h), "wall"))
        if lintel < h:
            out.append(Box((a, y - 0.1, lintel), (b, y + 0.1, h), "wall"))
        cur = b
    if x1 > cur:
        out.append(Box((cur, y - 0.1, 0.0), (x1, y + 0.1, h), "wall"))
    return out


def _wall_y(
    x: float, y0: float, y1: float, h: float, doors: Sequence[tuple[float, float]], lintel: float
) -> list[Box]:
    """Wall along y at ``x`` (0.2 m thick) with door gaps ``[a, b]`` up to ``lintel``."""
    out, cur = [], y0
    for a, b in sorted(doors):
        if a > cur:
            out.append(Box((x - 0.1, cur, 0.0), (x + 0.1, a, h), "wall"))
        if lintel < h:
            out.append(Box((x - 0.1, a, lintel), (x + 0.1, b, h), "wall"))
        cur = b
    if y1 > cur:
        out.append(Box((x - 0.1, cur, 0.0), (x + 0.1, y1, h), "wall"))
    return out


def _env1(r: float) -> dict[str, Any]:
    H = 4.0
    boxes = _frame(-10.0, -10.0, 10.0, 10.0, H, r)
    # Tunnel block x in [1, 8.4]: passage y in [-6.6, -5.4], 0.8 m high, roof up to 2 m.
    boxes += [
        Box((1.0, -7.6, 0.0), (8.4, -6.6, 2.0), "tunnel"),
        Box((1.0, -5.4, 0.0), (8.4, -4.4, 2.0), "tunnel"),
        Box((1.0, -6.6, 0.8), (8.4, -5.4, 2.0), "tunnel"),
        Box((3.5, -6.6, 0.0), (3.9, -6.3, 0.4), "object"),
        Box((6.0, -5.7, 0.0), (6.4, -5.4, 0.5), "object"),
    ]
    # Scaffolding: platforms at 2.2 m and 2.6 m with objects on top, a crate underneath.
    boxes += _platform(-8.5, 4.5, -5.5, 7.5, 2.2)
    boxes += _platform(-4.5, 5.5, -2.5, 8.5, 2.6)
    boxes += [
        Box.at(-7.6, 5.4, 0.6, 0.6, 0.5, "object", z=2.3),
        Box.at(-6.3, 6.6, 0.8, 0.4, 0.3, "object", z=2.3),
        Box.at(-3.5, 7.0, 0.6, 0.6, 0.4, "object", z=2.7),
        Box.at(-7.0, 6.0, 0.8, 0.8, 0.6, "clutter"),
    ]
    # Cluttered north-east: shelves, crates, a low obstacle the UAV flies over.
    boxes += [
        Box((3.0, 3.0, 0.0), (3.4, 6.0, 2.4), "clutter"),
        Box((5.6, 4.0, 0.0), (6.0, 8.0, 2.4), "clutter"),
        Box.at(7.6, 3.0, 1.0, 1.0, 0.8),
        Box.at(7.8, 6.6, 0.8, 0.8, 1.2),
        Box.at(4.4, 7.8, 0.8, 0.8, 0.5),
        Box.at(7.2, 8.8, 1.6, 1.0, 0.4),
    ]
    # Occluding wall in the west with a 1.2 m door, pillars and crates in the south-west.
    boxes += [
        Box((-9.8, -2.1, 0.0), (-7.0, -1.9, 2.6), "wall"),
        Box((-5.8, -2.1, 0.0), (-3.0, -1.9, 2.6), "wall"),
        Box.at(-6.0, -6.0, 0.4, 0.4, H),
        Box.at(-3.6, -7.6, 0.4, 0.4, H),
        Box.at(-7.6, -4.6, 1.2, 0.8, 1.0),
        Box.at(-4.6, -4.6, 1.0, 1.0, 0.9),
    ]
    # A few objects in the open centre.
    boxes += [Box.at(2.0, -2.0, 0.6, 0.6, 0.6), Box.at(-2.0, 2.6, 0.6, 1.2, 1.5)]
    return {"boxes": boxes, "bounds_min": (-10.0, -10.0, -r), "bounds_max": (10.0, 10.0, H)}


def _env2(r: float) -> dict[str, Any]:
    H = 4.0
    x0, y0, x1, y1 = -5.0, -5.0, 25.0, 20.0
    boxes = _frame(x0, y0, x1, y1, H, r)
    inner = (x0 + 0.2, x1 - 0.2)
    # Corridor y in [6.6, 8.4] with doors to every room (lintels at 2.2 m).
    boxes += _wall_x(6.5, *inner, H, [(1.0, 2.4), (9.0, 10.4), (19.0, 20.4)], 2.2)
    boxes += _wall_x(8.5, *inner, H, [(-1.0, 0.4), (11.0, 12.4), (17.0, 18.4)], 2.2)
    # Room dividers: low (2.4 m) in the south block, full height in the north block.
    boxes += _wall_y(5.0, y0 + 0.2, 6.4, 2.4, [(1.0, 2.4)], 2.2)
    boxes += _wall_y(15.0, y0 + 0.2, 6.4, 2.4, [], 2.2)
    boxes += _wall_y(5.0, 8.6, y1 - 0.2, H, [], 2.2)
    boxes += _wall_y(15.0, 8.6, y1 - 0.2, H, [(13.0, 14.4)], 2.2)
    # Room 1 (start): crate, table, shelf.
    boxes += [Box.at(-3.0, -3.0, 1.0, 1.0, 1.0), Box((-4.6, 1.0, 0.0), (-4.2, 5.0, 2.0))]
    boxes += _table(1.8, 3.0, 3.4, 3.8, 0.8)
    # Room 2: pillars, crate, pallet.
    boxes += [Box.at(px, py, 0.4, 0.4, H) for px in (8.0, 12.0) for py in (-2.0, 3.0)]
    boxes += [Box.at(10.0, 0.6, 1.0, 1.0, 1.0), Box.at(13.4, 4.6, 1.2, 1.2, 0.3)]
    # Room 3: aisle of shelves.
    boxes += [Box((17.0, yy - 0.2, 0.0), (21.0, yy + 0.2, 2.2)) for yy in (-2.0, 1.6, 4.4)]
    boxes += [Box.at(23.0, -3.0, 1.0, 1.0, 1.4)]
    # Room 4: L-shaped partition, crates, table.
    boxes += [
        Box((-2.0, 12.0, 0.0), (3.0, 12.2, 2.5), "wall"),
        Box((2.8, 12.2, 0.0), (3.0, 16.0, 2.5), "wall"),
        Box.at(-3.0, 17.0, 0.8, 0.8, 0.8),
        Box.at(1.0, 18.6, 1.2, 0.8, 1.6),
    ]
    boxes += _table(-0.8, 10.0, 0.8, 10.8, 0.8)
    # Room 5: central stack and a mezzanine at 2.4 m with an object on top.
    boxes += [Box.at(10.0, 14.0, 2.0, 2.0, 3.0)]
    boxes += _platform(11.0, 17.0, 14.6, 19.6, 2.4)
    boxes += [Box.at(12.6, 18.4, 0.8, 0.8, 0.5, "object", z=2.5)]
    # Room 6: crates of mixed heights and a table the UGV can pass under.
    boxes += [
        Box.at(17.0, 11.0, 0.8, 0.8, 0.6),
        Box.at(19.6, 11.6, 1.0, 0.8, 1.8),
        Box.at(22.0, 10.6, 0.8, 0.8, 1.0),
        Box.at(18.0, 16.0, 1.2, 1.2, 1.2),
        Box.at(21.0, 17.6, 0.8, 1.6, 0.8),
        Box.at(23.4, 14.0, 0.8, 0.8, 1.6),
    ]
    boxes += _table(20.0, 13.0, 22.4, 14.2, 0.7)
    # Corridor obstacle.
    boxes += [Box.at(12.0, 7.5, 0.6, 0.6, 0.9)]
    return {"boxes": boxes, "bounds_min": (x0, y0, -r), "bounds_max": (x1, y1, H)}


def _env3(r: float) -> dict[str, Any]:
    H = 3.0
    boxes = _frame(-6.0, -6.0, 6.0, 6.0, H, r)
    boxes += [
        Box((-5.8, 2.0, 0.0), (-1.6, 2.2, 2.2), "wall"),
        Box.at(2.6, 2.6, 1.0, 1.0, 1.0),
        Box.at(4.0, -1.0, 0.8, 1.6, 1.4),
        Box.at(-3.6, -3.6, 1.2, 0.8, 0.6),
        Box.at(1.6, -4.0, 0.6, 0.6, 2.0),
        Box((3.8, 3.0, 0.0), (4.2, 5.6, 2.0)),
        Box.at(-1.0, -2.0, 0.4, 0.4, H),
    ]
    boxes += _table(-4.6, 3.4, -2.4, 4.6, 0.7)
    boxes += _platform(-1.0, 4.6, 1.0, 5.8, 1.9)
    boxes += [Box.at(0.0, 5.2, 0.6, 0.6, 0.4, "object", z=2.0)]
    return {"boxes": boxes, "bounds_min": (-6.0, -6.0, -r), "bounds_max": (6.0, 6.0, H)}


ENVIRONMENTS: dict[int, Callable[[float], dict[str, Any]]] = {1: _env1, 2: _env2, 3: _env3}


def world_boxes(env: int, resolution: float = 0.1) -> dict[str, Any]:
    """Boxes and bounds of environment ``env`` (1, 2 or 3)."""
    if env not in ENVIRONMENTS:
        raise InvalidInstanceError(f"unknown environment {env}; choose 1, 2 or 3", field="env")
    return ENVIRONMENTS[env](float(resolution))


def make_world(
    env: int,
    *,
    resolution: float = 0.1,
    explorable: bool = True,
    cache_dir: str | Path | None = None,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> World:
    """Build environment ``env`` (1, 2, 3) deterministically.

    With ``explorable=True`` (default) the explorable set is loaded from the disk cache
    (``cache_dir``, else ``$EACE_CACHE``, else ``~/.cache/eace-opt``) or computed and cached;
    otherwise it is computed on first access of :attr:`World.explorable`.
    """
    spec = world_boxes(env, resolution)
    world = World(f"env{env}", resolution=resolution, start_xy=(0.0, 0.0), **spec)
    if explorable:
        world.compute_explorable(uav, ugv, cache_dir=cache_dir, progress=progress)
    return world
