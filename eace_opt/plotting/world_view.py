"""A loaded world before any mission: a top-view PNG and an offline 3-D page.

* :func:`write_world_topview`: the ground truth seen from above, each (x, y) column coloured
  by the height of its highest occupied voxel above the floor layer (light grey: floor only,
  white: nothing), with the map bounds and the start of both robots;
* :func:`write_world_viewer`: the occupied voxels above the floor as a 3-D point cloud
  coloured by height (one self-contained HTML page, as ``eace view`` writes for a run).

A world's name comes from the user's file: it is drawn as text (no mathtext) in the PNG and
escaped in the HTML page.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from eace_opt.atomic import atomic_call, atomic_write_text, check_writable
from eace_opt.plotting.roadmap import finish_top_axes
from eace_opt.plotting.viewer import MAX_MAP_POINTS, decimate_voxels, viewer_html

if TYPE_CHECKING:
    import plotly.graph_objects as go

    from eace_opt.exploration.worlds import World

__all__ = [
    "build_world_viewer",
    "height_image",
    "plot_world_topview",
    "write_world_topview",
    "write_world_viewer",
]

START_COLOR = "#c0392b"


def height_image(occupied: np.ndarray, z0: float, resolution: float) -> np.ndarray:
    """Per column: top of its highest occupied voxel above the floor layer (m); ``0`` for a
    column with floor only and NaN for an empty column."""
    occ = np.asarray(occupied, dtype=bool)
    above = occ[:, :, 1:]
    any_above = above.any(axis=2)
    k_top = above.shape[2] - np.argmax(above[:, :, ::-1], axis=2)  # index above the top voxel
    img = np.where(any_above, z0 + (k_top + 1) * resolution, 0.0)
    img[~occ.any(axis=2)] = np.nan
    return img


def _title(world: World) -> str:
    name = str(world.name).replace("$", r"\$")  # a user's name: no mathtext
    n_occ = int(np.count_nonzero(world.occupied))
    grid = " x ".join(str(v) for v in world.shape)
    return f"{name} · {grid} voxels of {world.resolution:g} m · {n_occ:,} occupied"


REACH_COLOR = "#3b8bd0"


def plot_world_topview(world: World, *, ax: Axes | None = None) -> Axes:
    """Top view of ``world``'s ground truth by height, the floor the UGV can reach from the
    start (its traversability map), the bounds and the start."""
    from eace_opt.exploration.traversability import floor_map

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 7))
    r = float(world.resolution)
    lo, hi = np.asarray(world.bounds_min), np.asarray(world.bounds_max)
    img = height_image(world.occupied, float(lo[2]), r)
    extent = (lo[0], lo[0] + img.shape[0] * r, lo[1], lo[1] + img.shape[1] * r)
    floor = np.where(img == 0.0, 1.0, np.nan)
    ax.imshow(floor.T, origin="lower", extent=extent, cmap="Greys", vmin=0, vmax=5,
              interpolation="nearest")  # fmt: skip
    tall = np.where(img > 0.0, img, np.nan)
    top = float(np.nanmax(tall)) if np.isfinite(tall).any() else r
    shown = ax.imshow(tall.T, origin="lower", extent=extent, cmap="viridis", vmin=0.0,
                      vmax=max(top, r), interpolation="nearest")  # fmt: skip
    plt.colorbar(shown, ax=ax, shrink=0.75, label="top of the highest occupied voxel (m)")
    reach = floor_map(world).reachable
    ax.imshow(np.where(reach, 1.0, np.nan).T, origin="lower", extent=extent, cmap="Blues",
              vmin=0.0, vmax=1.4, alpha=0.35, interpolation="nearest")  # fmt: skip
    ax.add_patch(Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False,
                           ec="#555555", lw=1.0, ls="--"))  # fmt: skip
    sx, sy = (float(v) for v in world.start_xy)
    ax.plot(sx, sy, "*", color=START_COLOR, ms=14, mec="white")
    handles = [
        Line2D([], [], marker="*", ls="", color=START_COLOR, ms=10, label="start"),
        Line2D([], [], color="#555555", ls="--", label="map bounds"),
        Line2D([], [], marker="s", ls="", color="#d0d0d0", label="floor only"),
        Line2D(
            [], [], marker="s", ls="", color=REACH_COLOR, alpha=0.5, label="UGV-reachable floor"
        ),
    ]
    ax.legend(handles=handles, loc="upper right", fontsize=8)
    pad = 0.02 * float(max(hi[0] - lo[0], hi[1] - lo[1]))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    return finish_top_axes(ax, _title(world))


def write_world_topview(world: World, path: str | Path, *, force: bool = False) -> Path:
    """Save :func:`plot_world_topview` as a PNG; an existing file is kept unless ``force``."""
    check_writable(path, force=force)
    fig, ax = plt.subplots(figsize=(7.5, 7))
    plot_world_topview(world, ax=ax)
    fig.tight_layout()
    try:
        atomic_call(path, lambda tmp: fig.savefig(tmp, dpi=120, format="png"), force=force)
    finally:
        plt.close(fig)
    return Path(path)


def build_world_viewer(world: World, *, max_points: int = MAX_MAP_POINTS) -> go.Figure:
    """The 3-D figure of ``world``: occupied voxels above the floor layer and the start."""
    import plotly.graph_objects as go

    occ = np.asarray(world.occupied, dtype=bool)
    ijk = np.argwhere(occ[:, :, 1:]) + np.array([0, 0, 1])
    fig = go.Figure()
    r = float(world.resolution)
    if len(ijk):
        centres, factor = decimate_voxels(ijk, max_points)
        xyz = (np.asarray(world.bounds_min) + (centres + 0.5) * r).astype(np.float32)
        merged = f", merged {factor}×" if factor > 1 else ""
        fig.add_trace(
            go.Scatter3d(
                x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2], mode="markers",
                name=f"occupied voxels ({len(xyz):,}{merged})",
                marker={"size": 1.5 * factor, "color": xyz[:, 2], "colorscale": "Viridis",
                        "colorbar": {"title": {"text": "height (m)"}}, "opacity": 0.8},
                hoverinfo="skip",
            )
        )  # fmt: skip
    sx, sy = (float(v) for v in world.start_xy)
    fig.add_trace(
        go.Scatter3d(x=[sx], y=[sy], z=[0.0], mode="markers", name="start",
                     marker={"size": 6, "color": START_COLOR, "symbol": "diamond"})
    )  # fmt: skip
    title = html.escape(_title(world).replace(r"\$", "$"))  # a user's name: shown as text
    fig.update_layout(
        title={"text": title, "x": 0.01},
        height=850,
        margin={"l": 10, "r": 10, "t": 50, "b": 10},
        scene={
            "aspectmode": "data",
            "xaxis": {"title": {"text": "x (m)"}},
            "yaxis": {"title": {"text": "y (m)"}},
            "zaxis": {"title": {"text": "z (m)"}},
        },
    )
    return fig


def write_world_viewer(world: World, path: str | Path, *, force: bool = False) -> Path:
    """Write :func:`build_world_viewer` as one offline HTML page (kept unless ``force``)."""
    check_writable(path, force=force)
    return atomic_write_text(path, viewer_html(build_world_viewer(world)), force=force)
