"""Exploration figures: top view of a final map with the tours, and coverage over time.

Functions take data (a state grid with its origin and resolution, tour paths, curves) and an
optional matplotlib Axes; they never run a mission. :func:`write_topview` and
:func:`write_coverage_figure` save the two figures an exploration run leaves on disk.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from eace_opt.atomic import atomic_call
from eace_opt.exploration.counters import map_grid
from eace_opt.exploration.records import MissionResult
from eace_opt.plotting.roadmap import UAV_COLOR, UGV_COLOR, finish_top_axes

UAV_COLORS = (UAV_COLOR, "#e67e22", "#17a2b8", "#c0392b")
"""One colour per UAV of a team (the first is the one-UAV colour)."""

__all__ = [
    "METHOD_STYLE",
    "plot_coverage",
    "plot_coverage_panels",
    "plot_topview",
    "topview_image",
    "write_coverage_figure",
    "write_topview",
]

METHOD_STYLE: dict[str, dict[str, Any]] = {
    "ours": {"color": "#1b6ac9", "label": "Ours"},
    "terra": {"color": "#d9822b", "label": "TERRA"},
    "uav-only": {"color": "#6b6b6b", "label": "UAV-only"},
}


def topview_image(grid: np.ndarray, *, skip_floor_layers: int = 1) -> np.ndarray:
    """Per (x, y) column: 0 unknown, 1 known free, 2 occupied (any occupied voxel above floor).

    The bottom ``skip_floor_layers`` voxel layers hold the floor and are ignored. A column
    with any known voxel and no occupied one counts as free.
    """
    g = np.asarray(grid)[:, :, skip_floor_layers:]
    occ = (g == 2).any(axis=2)
    known = (g != 0).any(axis=2)
    img = np.zeros(g.shape[:2], dtype=np.int8)
    img[known] = 1
    img[occ] = 2
    return img


def plot_topview(
    grid: np.ndarray,
    origin: Sequence[float],
    resolution: float,
    tours: Sequence[Mapping[str, Any]] = (),
    *,
    ax: Axes | None = None,
    title: str | None = None,
    start_xy: Sequence[float] | None = None,
) -> Axes:
    """Top view of a map (unknown white, free light grey, occupied dark) with tour paths.

    ``tours`` are per-tour dicts with ``uav_path`` and ``ugv_path`` (lists of (x, y, z)).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    img = topview_image(grid)
    nx_, ny_ = img.shape
    x0, y0 = float(origin[0]), float(origin[1])
    extent = (x0, x0 + nx_ * resolution, y0, y0 + ny_ * resolution)
    cmap = ListedColormap(["#ffffff", "#dcdcdc", "#2b2b2b"])
    ax.imshow(
        img.T, origin="lower", extent=extent, cmap=cmap, vmin=0, vmax=2, interpolation="nearest"
    )
    uavs = 1
    for t in tours:
        p = np.asarray(t.get("ugv_path") or [], dtype=float)
        if len(p) >= 2:
            ax.plot(p[:, 0], p[:, 1], color=UGV_COLOR, lw=2.0, alpha=0.85)
        team = (t.get("info") or {}).get("uav_paths") or [t.get("uav_path") or []]
        uavs = max(uavs, len(team))
        for u, path in enumerate(team):
            up = np.asarray(path, dtype=float).reshape(-1, 3)
            color = UAV_COLORS[u % len(UAV_COLORS)]
            if len(up) >= 2:
                ax.plot(up[:, 0], up[:, 1], color=color, lw=1.2, alpha=0.85)
            if len(up):
                ax.plot(up[-1, 0], up[-1, 1], "v", color=color, ms=4)
    handles = [
        Line2D([], [], color=UAV_COLORS[u % len(UAV_COLORS)], lw=1.2,
               label="UAV tours" if uavs == 1 else f"UAV {u + 1} tours")
        for u in range(uavs)
    ]  # fmt: skip
    handles.append(Line2D([], [], color=UGV_COLOR, lw=2.0, label="UGV tours"))
    if start_xy is not None:
        ax.plot(start_xy[0], start_xy[1], "*", color="#c0392b", ms=12)
        handles.append(Line2D([], [], marker="*", ls="", color="#c0392b", ms=10, label="start"))
    ax.legend(handles=handles, loc="upper right", fontsize=8)
    return finish_top_axes(ax, title)


def plot_coverage(
    curves: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    ax: Axes | None = None,
    title: str | None = None,
    target: float | None = 95.0,
) -> Axes:
    """Explored % over mission time: mean line and ±1 sd band per method.

    ``curves[method] = (t_min, mean_pct, sd_pct)``.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3.5))
    for method, (t, mean, sd) in curves.items():
        style = METHOD_STYLE.get(method, {"color": None, "label": method})
        line = ax.plot(t, mean, lw=2, color=style["color"], label=style["label"])[0]
        ax.fill_between(
            t, mean - sd, np.minimum(mean + sd, 100.0), color=line.get_color(), alpha=0.2, lw=0
        )
    if target is not None:
        ax.axhline(target, color="#999999", lw=0.8, ls="--")
    ax.set_xlabel("mission time (min)")
    ax.set_ylabel("explored (%)")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    if title:
        ax.set_title(title)
    return ax


def plot_coverage_panels(
    panels: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]]],
) -> Figure:
    """One coverage panel per environment (``panels[env_label][method] = curve``)."""
    n = max(1, len(panels))
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 3.6), squeeze=False)
    for ax, (label, curves) in zip(axes[0], panels.items(), strict=False):
        plot_coverage(curves, ax=ax, title=label)
    fig.tight_layout()
    return fig


def write_topview(
    result: MissionResult, occ: Any, path: str | Path, *, start_xy: Any = None
) -> Path:
    """Save the final map ``occ`` seen from above with every tour of ``result`` (PNG)."""
    fig, ax = plt.subplots(figsize=(7, 7))
    m = result.metrics()
    world = str(result.world).replace("$", r"\$")  # a user's name: no mathtext
    title = (
        f"{world} · {result.config['method']} · seed {result.config['seed']} · "
        f"{m.final_explored_pct:.1f} % in {m.mission_min:.1f} min, {result.n_tours} tours"
    )
    plot_topview(
        map_grid(occ),
        occ.origin,
        occ.resolution,
        [t.to_dict() for t in result.tours],
        ax=ax,
        title=title,
        start_xy=start_xy,
    )
    fig.tight_layout()
    atomic_call(path, lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    plt.close(fig)
    return Path(path)


def write_coverage_figure(
    panels: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]]],
    path: str | Path,
) -> Path:
    """Save :func:`plot_coverage_panels` of ``panels`` (PNG)."""
    fig = plot_coverage_panels(panels)
    atomic_call(path, lambda tmp: fig.savefig(tmp, dpi=130, format="png"))
    plt.close(fig)
    return Path(path)
