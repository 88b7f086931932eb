"""Ground-truth worlds for simulated exploration, built from boxes (layouts in ``layouts``).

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

Environments are named (``env1``, ``env2``, ``env3``, ``env1-large``, ``env2-large``,
``lab``; ``1``/``2``/``3`` stand for the first three); each names the scenario whose robot
parameters it is explored with (:data:`eace_opt.robots.SCENARIOS`). The layouts are
described in :mod:`eace_opt.exploration.layouts`.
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
from eace_opt.exploration.explorable import ExplorableParts, cache_key, cached_explorable_parts
from eace_opt.exploration.layouts import ENVIRONMENTS
from eace_opt.exploration.world_builder import boxes_to_mesh, voxelise_boxes
from eace_opt.mapping.occupancy import FREE, OCCUPIED, OccupancyMap
from eace_opt.robots import SCENARIOS, Scenario, UAVParams, UGVParams

if TYPE_CHECKING:
    import open3d as o3d

__all__ = [
    "ENVIRONMENTS",
    "ENV_NAMES",
    "World",
    "env_name",
    "env_scenario",
    "make_world",
    "world_boxes",
]

ENV_NAMES = tuple(ENVIRONMENTS)
"""Every environment name, in order (``env1`` ... ``lab``)."""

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
    occupied
        Ground-truth occupancy on the world grid, when already known (a mesh world, see
        :mod:`eace_opt.exploration.mesh_world`); otherwise the voxels whose centres lie in
        ``boxes``. ``boxes`` may then be empty.
    collision_triangles
        ``(m, 3, 3)`` triangles of a mesh world's model, which the trajectory checks test the
        robots' bodies against besides ``boxes`` (:attr:`collision_triangles`).
    explorable
        Explorable voxels, when already known (e.g. loaded); otherwise computed on first
        access of :attr:`explorable` with the parameters of the world's scenario
        (``metadata["scenario"]``, default ``"simulation"``). A mission asks for the set of
        its own robots with :meth:`explorable_for`.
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
        occupied: NDArray[np.bool_] | None = None,
        collision_triangles: NDArray[np.float64] | None = None,
    ) -> None:
        if not boxes and occupied is None:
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
        self._given_occupancy = occupied is not None
        if occupied is None:
            occupied = voxelise_boxes(self.boxes, self.bounds_min, self.shape, self.resolution)
        occupied = np.asarray(occupied, dtype=bool)
        if occupied.shape != self.shape:
            raise InvalidInstanceError(
                f"shape {occupied.shape} != world grid {self.shape}", field="occupied"
            )
        self.occupied: NDArray[np.bool_] = occupied
        self._occupied_boxes: tuple[Box, ...] | None = None
        self._triangles = (
            None
            if collision_triangles is None
            else np.asarray(collision_triangles, dtype=np.float64).reshape(-1, 3, 3)
        )
        self.mesh = mesh if mesh is not None else boxes_to_mesh(self.boxes)
        if explorable is not None:
            explorable = np.asarray(explorable, dtype=bool)
            if explorable.shape != self.shape:
                raise InvalidInstanceError(
                    f"shape {explorable.shape} != world grid {self.shape}", field="explorable"
                )
        self._explorable = explorable
        self._parts: ExplorableParts | None = None
        self._explorable_key: str | None = None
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
    def scenario(self) -> Scenario:
        """The scenario whose robots explore this world (``metadata["scenario"]``)."""
        name = str(self.metadata.get("scenario", "simulation"))
        if name not in SCENARIOS:
            raise InvalidInstanceError(f"unknown scenario {name!r}", field="scenario")
        return SCENARIOS[name]

    @property
    def explorable(self) -> NDArray[np.bool_]:
        """Voxels some feasible pose of either robot observes (computed and cached lazily)."""
        if self._explorable is None:
            self.compute_explorable()
        assert self._explorable is not None
        return self._explorable

    @property
    def explorable_parts(self) -> ExplorableParts | None:
        """What each robot alone observes, when the set was computed here (not loaded)."""
        return self._parts

    def has_explorable(self) -> bool:
        """Whether the explorable set is already available (no computation needed)."""
        return self._explorable is not None

    def explorable_for(self, uav: UAVParams, ugv: UGVParams, **kwargs: Any) -> NDArray[np.bool_]:
        """The explorable set of these robots: the one held if it was computed for them,
        else computed (or read from the disk cache) now."""
        if self._explorable is None or self._explorable_key != cache_key(self, uav, ugv):
            self.compute_explorable(uav, ugv, **kwargs)
        assert self._explorable is not None
        return self._explorable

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

        Robot parameters default to the world's scenario. See
        :func:`eace_opt.exploration.explorable.explorable_parts` for ``options``.
        """
        uav = uav or self.scenario.uav
        ugv = ugv or self.scenario.ugv
        self._parts = cached_explorable_parts(
            self,
            uav,
            ugv,
            cache_dir=cache_dir,
            use_cache=use_cache,
            progress=progress,
            **options,
        )
        self._explorable = self._parts.union
        self._explorable_key = cache_key(self, uav, ugv, **options)
        return self._explorable

    # ------------------------------------------------------------------ ray casting / collisions
    @property
    def collision_triangles(self) -> NDArray[np.float64] | None:
        """The model's triangles ``(m, 3, 3)`` the trajectory checks test bodies against
        besides :attr:`boxes` (None for a box world)."""
        return self._triangles

    @property
    def occupied_boxes(self) -> tuple[Box, ...]:
        """The ground-truth occupied voxels merged into a few boxes (:attr:`boxes` for a box
        world)."""
        if not self._given_occupancy:
            return self.boxes
        if self._occupied_boxes is None:
            from eace_opt.exploration.voxel_boxes import voxels_to_boxes

            self._occupied_boxes = voxels_to_boxes(self.occupied, self.bounds_min, self.resolution)
        return self._occupied_boxes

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
        """JSON-able definition (everything but the mesh and the explorable set; a given
        occupancy enters through its SHA-256)."""
        out = {
            "format": _FORMAT,
            "name": self.name,
            "bounds_min": self.bounds_min.tolist(),
            "bounds_max": self.bounds_max.tolist(),
            "resolution": self.resolution,
            "start_xy": self.start_xy.tolist(),
            "boxes": [b.to_dict() for b in self.boxes],
            "metadata": self.metadata,
        }
        if self._given_occupancy:
            bits = np.packbits(self.occupied).tobytes()
            out["occupancy_sha256"] = hashlib.sha256(bits).hexdigest()
        return out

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
        if self._given_occupancy:
            np.savez_compressed(d / "occupied.npz", occupied=np.packbits(self.occupied))
        if self._triangles is not None:
            np.save(d / "collision_triangles.npy", self._triangles)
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
        occupied = None
        occ_path = d / "occupied.npz"
        if occ_path.exists():
            with np.load(occ_path) as data:
                packed = data["occupied"]
            template = OccupancyMap(
                kwargs["bounds_min"], kwargs["bounds_max"], kwargs["resolution"]
            )
            n = int(np.prod(template.shape))
            occupied = np.unpackbits(packed)[:n].astype(bool).reshape(template.shape)
        tri_path = d / "collision_triangles.npy"
        triangles = np.load(tri_path, allow_pickle=False) if tri_path.exists() else None
        world = cls(
            spec["name"],
            boxes,
            mesh=mesh,
            metadata=spec.get("metadata"),
            occupied=occupied,
            collision_triangles=triangles,
            **kwargs,
        )
        exp_path = d / "explorable.npz"
        if exp_path.exists():
            with np.load(exp_path) as data:
                bits = np.unpackbits(data["explorable"])[: int(np.prod(world.shape))]
            world._explorable = bits.astype(bool).reshape(world.shape)
        return world


def env_name(env: int | str) -> str:
    """Canonical name of an environment: ``1``/``"1"``/``"env1"`` -> ``"env1"``, etc."""
    text = str(env).strip().lower()
    name = f"env{text}" if text.isdigit() else text
    if name not in ENVIRONMENTS:
        raise InvalidInstanceError(
            f"unknown environment {env!r}; choose one of 1, 2, 3, {', '.join(ENV_NAMES)}",
            field="env",
        )
    return name


def env_scenario(env: int | str) -> Scenario:
    """The robot and mission parameters environment ``env`` is explored with."""
    return SCENARIOS[ENVIRONMENTS[env_name(env)].scenario]


def world_boxes(env: int | str, resolution: float = 0.1) -> dict[str, Any]:
    """Boxes and bounds of environment ``env`` (a name or 1, 2, 3)."""
    return ENVIRONMENTS[env_name(env)].build(float(resolution))


def make_world(
    env: int | str,
    *,
    resolution: float = 0.1,
    explorable: bool = True,
    cache_dir: str | Path | None = None,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> World:
    """Build environment ``env`` (a name or 1, 2, 3) deterministically.

    With ``explorable=True`` (default) the explorable set of ``uav``/``ugv`` (default: the
    environment's scenario) is loaded from the disk cache (``cache_dir``, else
    ``$EACE_CACHE``, else ``~/.cache/eace-opt``) or computed and cached; otherwise it is
    computed on first access of :attr:`World.explorable` or :meth:`World.explorable_for`.
    """
    name = env_name(env)
    spec = world_boxes(name, resolution)
    meta = {"scenario": ENVIRONMENTS[name].scenario}
    world = World(name, resolution=resolution, start_xy=(0.0, 0.0), metadata=meta, **spec)
    if explorable:
        world.compute_explorable(uav, ugv, cache_dir=cache_dir, progress=progress)
    return world
