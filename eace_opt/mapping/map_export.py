"""Export of an occupancy map in formats other tools open.

* **PLY point cloud** (:func:`write_ply_points`): the centres of the occupied voxels as a
  binary little-endian PLY (``x y z`` float32, ``red green blue`` by height), readable by
  Open3D, CloudCompare and MeshLab. The header's comments give the voxel size and origin.
* **OctoMap** (:func:`write_octomap`): an OctoMap binary tree (``.bt``, octovis, RViz's
  octomap plugin) through the ``octomap-python`` binding, with the map's occupied voxels
  occupied and its free voxels free (unknown voxels are absent, as in OctoMap). OctoMap's
  voxels lie on multiples of the resolution; a map whose origin is not on that lattice is
  shifted by less than half a voxel (each voxel centre goes to the OctoMap voxel holding it).

Both are written atomically (:mod:`eace_opt.atomic`): a failed write leaves no partial file.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from eace_opt.atomic import atomic_call, atomic_open
from eace_opt.errors import EaceError
from eace_opt.mapping.occupancy import FREE, OCCUPIED, OccupancyMap

__all__ = [
    "MAP_FORMATS",
    "MapExportError",
    "export_map",
    "export_maps",
    "parse_map_formats",
    "require_octomap",
    "voxel_centres",
    "write_octomap",
    "write_ply_points",
]

MAP_FORMATS = ("ply", "bt")
"""Export formats, named by their file suffix."""


class MapExportError(EaceError):
    """A map cannot be exported (unknown format, missing binding)."""


def parse_map_formats(text: str) -> tuple[str, ...]:
    """``"ply,bt"`` -> ``("ply", "bt")``; an unknown or repeated name raises one line."""
    names = tuple(s.strip().lower().lstrip(".") for s in text.split(",") if s.strip())
    if not names:
        raise MapExportError(f"no map format given; choose from {', '.join(MAP_FORMATS)}")
    for name in names:
        if name not in MAP_FORMATS:
            raise MapExportError(
                f"unknown map format {name!r}; choose from {', '.join(MAP_FORMATS)}"
            )
    if len(set(names)) != len(names):
        raise MapExportError(f"map format given twice in {text!r}")
    return names


def voxel_centres(occ: OccupancyMap, state: int = int(OCCUPIED)) -> NDArray[np.float64]:
    """Centres ``(n, 3)`` of the voxels of ``occ`` in ``state``, in index order."""
    ijk = np.argwhere(np.asarray(occ.grid_view) == state)
    return np.asarray(occ.origin) + (ijk + 0.5) * occ.resolution


def _height_colours(z: NDArray[np.float64]) -> NDArray[np.uint8]:
    """Viridis-like colours by height (blue low, yellow high), ``(n, 3)`` uint8."""
    stops = np.array(
        [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=float
    )
    if not len(z):
        return np.zeros((0, 3), dtype=np.uint8)
    span = float(z.max() - z.min())
    t = (z - z.min()) / span if span > 0 else np.zeros_like(z)
    pos = t * (len(stops) - 1)
    i = np.minimum(pos.astype(int), len(stops) - 2)
    f = (pos - i)[:, None]
    rgb = stops[i] * (1 - f) + stops[i + 1] * f
    return np.asarray(np.rint(rgb), dtype=np.uint8)


def write_ply_points(occ: OccupancyMap, path: str | Path, *, force: bool = True) -> Path:
    """Write the occupied voxel centres of ``occ`` as a binary PLY point cloud."""
    xyz = voxel_centres(occ)
    rgb = _height_colours(xyz[:, 2])
    rows = np.empty(
        len(xyz),
        dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")],
    )
    for k, name in enumerate("xyz"):
        rows[name] = xyz[:, k]
    for k, name in enumerate("rgb"):
        rows[name] = rgb[:, k]
    o = occ.origin
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "comment eace occupancy map: centres of the occupied voxels\n"
        f"comment voxel_size {occ.resolution:.17g}\n"
        f"comment origin {o[0]:.17g} {o[1]:.17g} {o[2]:.17g}\n"
        f"comment grid {occ.shape[0]} {occ.shape[1]} {occ.shape[2]}\n"
        f"element vertex {len(rows)}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        "end_header\n"
    )
    with atomic_open(path, "wb", force=force) as fh:
        fh.write(header.encode("ascii"))
        fh.write(rows.tobytes())
    return Path(path)


def require_octomap() -> Any:
    """The ``octomap`` module; :class:`MapExportError` (one line) when it is not installed."""
    try:
        import octomap
    except ImportError:
        raise MapExportError(
            "OctoMap export needs the optional package 'octomap-python' (import octomap), "
            "which is not installed"
        ) from None
    return octomap


def write_octomap(occ: OccupancyMap, path: str | Path, *, force: bool = True) -> Path:
    """Write ``occ`` as an OctoMap binary tree (``.bt``): occupied and free voxels."""
    octomap = require_octomap()
    tree = octomap.OcTree(float(occ.resolution))
    free = voxel_centres(occ, int(FREE))
    occupied = voxel_centres(occ)
    if len(free):
        tree.updateNodes(free, False, lazy_eval=True)
    if len(occupied):
        tree.updateNodes(occupied, True, lazy_eval=True)
    tree.updateInnerOccupancy()

    def write(tmp: Path) -> None:
        if not tree.writeBinary(str(tmp).encode()):
            raise OSError(f"OctoMap could not write {tmp}")

    return atomic_call(path, write, force=force)


def export_map(
    occ: OccupancyMap, path: str | Path, fmt: str | None = None, *, force: bool = True
) -> Path:
    """Write ``occ`` to ``path`` in ``fmt`` (``"ply"`` or ``"bt"``; default: the suffix)."""
    p = Path(path)
    name = (fmt or p.suffix.lstrip(".")).lower()
    if name not in MAP_FORMATS:
        raise MapExportError(
            f"{p}: cannot tell the map format from the suffix {p.suffix or '(none)'!r}; "
            f"use .ply or .bt"
        )
    writer = write_ply_points if name == "ply" else write_octomap
    return writer(occ, p, force=force)


def export_maps(
    occ: OccupancyMap, out_dir: str | Path, formats: Sequence[str], *, stem: str = "map"
) -> dict[str, Path]:
    """Write ``occ`` as ``out_dir/<stem>.<fmt>`` for each format; their paths by format."""
    return {f: export_map(occ, Path(out_dir) / f"{stem}.{f}", f) for f in formats}
