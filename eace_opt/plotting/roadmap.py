"""Roadmap figures: a top view over a map slice and a 3-D view of both layers.

Both take the roadmap's data (``uav_graph``, ``ugv_graph``, ``projection``, e.g. a
:class:`~eace_opt.roadmap.prm.DualLayerPRM`), an occupancy map and an optional matplotlib
Axes; they never sample or solve. Air nodes are purple, ground nodes green, rendezvous edges
dashed (the paper's Fig. 2 convention). ``regions`` (name -> (lo, hi) boxes, e.g. a world's
tunnel and scaffolding) are outlined and labelled.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import networkx as nx
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle
from mpl_toolkits.mplot3d import Axes3D
from mpl_toolkits.mplot3d.art3d import Line3DCollection

__all__ = ["finish_top_axes", "plot_roadmap_3d", "plot_roadmap_top", "slice_image"]

UAV_COLOR = "#8e44ad"
UGV_COLOR = "#1e8449"
RND_COLOR = "#222222"
FRONTIER_COLOR = "#e67e22"
REGION_COLOR = "#c0392b"
_SLICE_COLORS = ["#ffffff", "#e8f0e8", "#2b2b2b", "#a9b7c6"]
_SLICE_LABELS = ["unknown", "free", "occupied", "free, structure overhead"]

Box = tuple[Sequence[float], Sequence[float]]


def finish_top_axes(ax: Axes, title: str | None) -> Axes:
    """Metre labels, equal aspect and ``title`` (if any) on a top view; returns ``ax``."""
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    return ax


class RoadmapLike(Protocol):
    """The roadmap data the figures read."""

    uav_graph: nx.Graph
    ugv_graph: nx.Graph
    projection: Mapping[int, int]


def _grid(occ: Any) -> np.ndarray:
    view = getattr(occ, "grid_view", None)
    return np.asarray(view if view is not None else occ.grid)


def slice_image(occ: Any, z: float) -> np.ndarray:
    """``(nx, ny)`` classes of the map slice at height ``z``.

    0 unknown, 1 free, 2 occupied, 3 free with an occupied voxel above in the same column
    (tunnel roofs, platforms): the classes the top view colours.
    """
    g = _grid(occ)
    k = int(np.clip(np.floor((z - occ.origin[2]) / occ.resolution), 0, g.shape[2] - 1))
    layer = g[:, :, k]
    img = np.zeros(layer.shape, dtype=np.int8)
    img[layer == 1] = 1
    img[layer == 2] = 2
    over = (g[:, :, k + 1 :] == 2).any(axis=2) if k + 1 < g.shape[2] else np.zeros_like(layer)
    img[(layer == 1) & over] = 3
    return img


def _pos(g: nx.Graph) -> tuple[list[Any], np.ndarray]:
    nodes = list(g.nodes)
    if not nodes:
        return nodes, np.zeros((0, 3))
    return nodes, np.array([g.nodes[u]["pos"] for u in nodes], dtype=float)


def _segments(g: nx.Graph) -> np.ndarray:
    if g.number_of_edges() == 0:
        return np.zeros((0, 2, 3))
    return np.array([[g.nodes[u]["pos"], g.nodes[v]["pos"]] for u, v in g.edges], dtype=float)


def plot_roadmap_top(
    roadmap: RoadmapLike,
    occ: Any,
    *,
    z: float = 0.3,
    frontiers: Sequence[Any] = (),
    regions: Mapping[str, Box] | None = None,
    ax: Axes | None = None,
    title: str | None = None,
    show_edges: bool = True,
) -> Axes:
    """Top view: the map slice at ``z`` with both layers, rendezvous edges and frontiers.

    Air nodes with a rendezvous edge are filled, those without are hollow; a rendezvous
    edge whose ground node is offset from below the air node is drawn dashed.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 7))
    img = slice_image(occ, z)
    x0, y0 = float(occ.origin[0]), float(occ.origin[1])
    r = float(occ.resolution)
    extent = (x0, x0 + img.shape[0] * r, y0, y0 + img.shape[1] * r)
    ax.imshow(
        img.T,
        origin="lower",
        extent=extent,
        cmap=ListedColormap(_SLICE_COLORS),
        vmin=0,
        vmax=3,
        interpolation="nearest",
    )
    _draw_layers_top(ax, roadmap, show_edges)
    _draw_frontiers_and_regions(ax, frontiers, regions)
    ax.legend(
        handles=_top_legend(z, bool(frontiers)),
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=7,
    )
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    return finish_top_axes(ax, title)


def _draw_layers_top(ax: Axes, roadmap: RoadmapLike, show_edges: bool) -> None:
    """Edges, nodes (air filled with a rendezvous edge, hollow without) and rendezvous edges."""
    if show_edges:
        for g, color, lw, alpha in (
            (roadmap.uav_graph, UAV_COLOR, 0.4, 0.25),
            (roadmap.ugv_graph, UGV_COLOR, 0.9, 0.6),
        ):
            seg = _segments(g)
            if len(seg):
                ax.add_collection(
                    LineCollection(list(seg[:, :, :2]), colors=color, lw=lw, alpha=alpha)
                )
    _, gp = _pos(roadmap.ugv_graph)
    an, ap = _pos(roadmap.uav_graph)
    if len(gp):
        ax.scatter(gp[:, 0], gp[:, 1], s=40, marker="s", color=UGV_COLOR, zorder=3)
    if len(ap):
        has = np.array([a in roadmap.projection for a in an])
        ax.scatter(ap[has, 0], ap[has, 1], s=10, color=UAV_COLOR, zorder=4)
        ax.scatter(
            ap[~has, 0], ap[~has, 1], s=18, facecolors="none", edgecolors=UAV_COLOR, zorder=4
        )
    rnd = [
        (roadmap.uav_graph.nodes[a]["pos"], roadmap.ugv_graph.nodes[g]["pos"])
        for a, g in roadmap.projection.items()
    ]
    if rnd:
        seg = np.array([[p[:2], q[:2]] for p, q in rnd])
        ax.add_collection(
            LineCollection(list(seg), colors=RND_COLOR, lw=0.8, linestyles="--", zorder=5)
        )


def _draw_frontiers_and_regions(
    ax: Axes, frontiers: Sequence[Any], regions: Mapping[str, Box] | None
) -> None:
    """Frontier circles and labelled region outlines of the top view."""
    for f in frontiers:
        c = np.asarray(f.center, dtype=float)
        ax.add_patch(
            Circle(
                (c[0], c[1]), float(f.radius_m), fill=False, ec=FRONTIER_COLOR, lw=0.8, alpha=0.7
            )
        )
    for name, (lo, hi) in (regions or {}).items():
        ax.add_patch(
            Rectangle(
                (lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False, ec=REGION_COLOR, lw=1.4
            )
        )
        ax.annotate(name, (lo[0], hi[1]), color=REGION_COLOR, fontsize=8, va="bottom")


def _top_legend(z: float, with_frontiers: bool) -> list[Artist]:
    """Legend entries of the top view: node kinds, rendezvous edges, frontiers, slice classes."""
    handles: list[Artist] = [
        Line2D([], [], marker="o", ls="", color=UAV_COLOR, label="air node (with rendezvous)"),
        Line2D(
            [], [], marker="o", ls="", mfc="none", color=UAV_COLOR, label="air node (no landing)"
        ),
        Line2D([], [], marker="s", ls="", color=UGV_COLOR, label="ground node"),
        Line2D([], [], ls="--", color=RND_COLOR, label="rendezvous edge"),
    ]
    if with_frontiers:
        handles.append(
            Line2D([], [], marker="o", ls="", mfc="none", color=FRONTIER_COLOR, label="frontier")
        )
    handles += [
        Patch(fc=c, ec="#888888", label=f"slice z={z:g} m: {t}")
        for c, t in zip(_SLICE_COLORS, _SLICE_LABELS, strict=True)
    ]
    return handles


def plot_roadmap_3d(
    roadmap: RoadmapLike,
    occ: Any | None = None,
    *,
    regions: Mapping[str, Box] | None = None,
    bounds: Box | None = None,
    ax: Axes3D | None = None,
    title: str | None = None,
    max_voxels: int = 20000,
    crop_border_m: float = 0.25,
    elev: float = 28.0,
    azim: float = -60.0,
    seed: int = 0,
) -> Axes3D:
    """3-D view: occupied voxels (subsampled, grey), both layers and rendezvous edges.

    ``bounds`` restricts the view to a box (a close-up); ``crop_border_m`` hides occupied
    voxels that close to the map's side borders (the bounding walls) so the inside shows.
    """
    if ax is None:
        fig = plt.figure(figsize=(8, 6.5))
        new_ax = fig.add_subplot(projection="3d")
        assert isinstance(new_ax, Axes3D)
        ax = new_ax
    if bounds is not None:
        view_lo, view_hi = (np.asarray(v, dtype=float) for v in bounds)
    elif occ is not None:
        view_lo = np.asarray(occ.bounds_min, dtype=float).copy()
        view_hi = np.asarray(occ.bounds_max, dtype=float)
        view_lo[2] = 0.0
    else:
        view_lo, view_hi = np.full(3, -np.inf), np.full(3, np.inf)

    def inside(p: np.ndarray) -> np.ndarray:
        return np.all((p >= view_lo - 1e-9) & (p <= view_hi + 1e-9), axis=-1)

    if occ is not None:
        idx = _surface_voxels(_grid(occ))
        pts = occ.origin + (idx + 0.5) * occ.resolution
        lo_b = np.asarray(occ.bounds_min, dtype=float)[:2] + crop_border_m
        hi_b = np.asarray(occ.bounds_max, dtype=float)[:2] - crop_border_m
        keep = inside(pts) & np.all((pts[:, :2] >= lo_b) & (pts[:, :2] <= hi_b), axis=1)
        pts = pts[keep]
        if len(pts) > max_voxels:
            pts = pts[np.random.default_rng(seed).choice(len(pts), max_voxels, replace=False)]
        ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=1, c="#5d6d7e", alpha=0.25, depthshade=False)
    _draw_layers_3d(ax, roadmap, inside)
    for name, (lo, hi) in (regions or {}).items():
        lo_r, hi_r = np.maximum(lo, view_lo), np.minimum(hi, view_hi)
        if np.all(hi_r > lo_r):
            _box_wire(ax, lo_r, hi_r)
            ax.text(lo_r[0], lo_r[1], hi_r[2], name, color=REGION_COLOR, fontsize=8)
    if np.all(np.isfinite(view_lo)) and np.all(np.isfinite(view_hi)):
        ax.set_xlim(view_lo[0], view_hi[0])
        ax.set_ylim(view_lo[1], view_hi[1])
        ax.set_zlim(view_lo[2], view_hi[2])
        ext = view_hi - view_lo
        ax.set_box_aspect((ext[0], ext[1], max(ext[2], 0.25 * max(ext[0], ext[1]))))
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    handles = [
        Line2D([], [], marker="o", ls="", color=UAV_COLOR, label="air nodes / edges"),
        Line2D([], [], marker="s", ls="", color=UGV_COLOR, label="ground nodes / edges"),
        Line2D([], [], ls="--", color=RND_COLOR, label="rendezvous edges"),
    ]
    ax.legend(handles=handles, loc="upper left", fontsize=7)
    if title:
        ax.set_title(title)
    return ax


def _draw_layers_3d(
    ax: Axes3D, roadmap: RoadmapLike, inside: Callable[[np.ndarray], np.ndarray]
) -> None:
    """Edges, nodes and rendezvous edges of both layers that lie ``inside`` the view."""
    for graph, color, lw in (
        (roadmap.ugv_graph, UGV_COLOR, 0.8),
        (roadmap.uav_graph, UAV_COLOR, 0.5),
    ):
        seg = _segments(graph)
        seg = seg[inside(seg[:, 0]) & inside(seg[:, 1])] if len(seg) else seg
        if len(seg):
            ax.add_collection3d(Line3DCollection(list(seg), colors=color, lw=lw, alpha=0.5))
    _, gp = _pos(roadmap.ugv_graph)
    _, ap = _pos(roadmap.uav_graph)
    gp, ap = gp[inside(gp)], ap[inside(ap)]
    if len(gp):
        ax.scatter(gp[:, 0], gp[:, 1], gp[:, 2], s=10, marker="s", c=UGV_COLOR, depthshade=False)
    if len(ap):
        ax.scatter(ap[:, 0], ap[:, 1], ap[:, 2], s=10, c=UAV_COLOR, depthshade=False)
    rnd = np.array(
        [
            (roadmap.uav_graph.nodes[a]["pos"], roadmap.ugv_graph.nodes[g]["pos"])
            for a, g in roadmap.projection.items()
        ]
    ).reshape(-1, 2, 3)
    rnd = rnd[inside(rnd[:, 0])] if len(rnd) else rnd
    if len(rnd):
        ax.add_collection3d(
            Line3DCollection(list(rnd), colors=RND_COLOR, lw=0.6, linestyles="--", alpha=0.7)
        )


def _surface_voxels(grid: np.ndarray) -> np.ndarray:
    """Indices of occupied voxels above the floor layer with a non-occupied 6-neighbour."""
    occ = grid == 2
    pad = np.pad(occ, 1, constant_values=False)
    inner = np.ones_like(occ)
    for axis in range(3):
        for shift in (-1, 1):
            inner &= np.roll(pad, shift, axis=axis)[1:-1, 1:-1, 1:-1]
    surface = occ & ~inner
    surface[:, :, 0] = False
    return np.argwhere(surface)


def _box_wire(ax: Axes3D, lo: np.ndarray, hi: np.ndarray) -> None:
    """Draw the twelve edges of an axis-aligned box."""
    c = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    for i in range(8):
        for j in range(i + 1, 8):
            if np.count_nonzero(c[i] != c[j]) == 1:
                ax.plot(*zip(c[i], c[j], strict=True), color=REGION_COLOR, lw=1.0)
