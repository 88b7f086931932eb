"""Top view of a coupled tour: both roadmap layers, rewards, release/collect pair, both walks.

Functions take data (a :class:`~eace_opt.coupled.instance.CoupledInstance` and optionally a
:class:`~eace_opt.coupled.result.CoupledResult`) and an optional Axes; they never solve.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.patches import Rectangle

if TYPE_CHECKING:
    from eace_opt.coupled.instance import CoupledInstance
    from eace_opt.coupled.result import CoupledResult

__all__ = ["UAV_COLOR", "UGV_COLOR", "plot_coupled_tour"]

UAV_COLOR = "#0072B2"
UGV_COLOR = "#D55E00"


def _xy(graph, nodes: Sequence[Hashable]) -> np.ndarray:
    return np.array([np.asarray(graph.nodes[u]["pos"], dtype=float)[:2] for u in nodes]).reshape(
        -1, 2
    )


def _edges(ax: Axes, graph, color: str, alpha: float) -> None:
    segs = [_xy(graph, (u, v)) for u, v in graph.edges]
    if segs:
        ax.add_collection(LineCollection(segs, colors=color, linewidths=0.5, alpha=alpha))


def _rewards(ax: Axes, graph, color: str, marker: str, label: str, scale: float) -> None:
    nodes = list(graph.nodes)
    if not nodes:
        return
    xy = _xy(graph, nodes)
    r = np.array([float(graph.nodes[u].get("reward", 0.0)) for u in nodes])
    ax.scatter(xy[:, 0], xy[:, 1], s=3, c=color, alpha=0.35, linewidths=0)
    on = r > 0
    if on.any():
        ax.scatter(
            xy[on, 0], xy[on, 1], s=8 + scale * r[on] / r.max(), facecolors="none",
            edgecolors=color, marker=marker, linewidths=0.8, label=label,
        )  # fmt: skip


def plot_coupled_tour(
    instance: CoupledInstance,
    result: CoupledResult | None = None,
    ax: Axes | None = None,
    *,
    title: str | None = None,
) -> Axes:
    """Draw both layers from above (x, y), rewards as rings sized by gain, and the tour.

    Obstacles recorded by the generator (``metadata["obstacles"]``) are drawn as grey boxes.
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 6))
    for box in instance.metadata.get("obstacles", []):
        lo, hi = box["lo"], box["hi"]
        ax.add_patch(Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], color="0.8", zorder=0))
    _edges(ax, instance.ugv_graph, UGV_COLOR, 0.25)
    _edges(ax, instance.uav_graph, UAV_COLOR, 0.25)
    _rewards(ax, instance.ugv_graph, UGV_COLOR, "s", "S^ugv > 0", 60.0)
    _rewards(ax, instance.uav_graph, UAV_COLOR, "o", "S^uav > 0", 60.0)
    rel = _xy(instance.ugv_graph, [instance.release[0]])[0]
    ax.scatter(rel[0], rel[1], s=90, marker="*", c="k", zorder=5, label="release")
    if result is not None:
        if len(result.ugv_walk) > 1:
            w = _xy(instance.ugv_graph, result.ugv_walk)
            ax.plot(w[:, 0], w[:, 1], color=UGV_COLOR, lw=2.0, label="σ_ugv", zorder=3)
        if len(result.uav_walk) > 1:
            w = _xy(instance.uav_graph, result.uav_walk)
            ax.plot(w[:, 0], w[:, 1], color=UAV_COLOR, lw=1.6, ls="--", label="σ_uav", zorder=4)
        if result.collect is not None:
            col = _xy(instance.ugv_graph, [result.collect[0]])[0]
            ax.scatter(col[0], col[1], s=90, marker="X", c="k", zorder=5, label="collect")
        summary = (
            f"{result.coupling}: objective {result.objective:g} "
            f"(uav {result.uav_reward:g} + ugv {result.ugv_reward:g})"
            + (" — fallback" if result.fallback else "")
        )
        ax.set_title(title or summary, fontsize=9)
    elif title:
        ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    return ax
