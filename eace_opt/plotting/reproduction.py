"""Figures of the reproduction report: the tours of one mission over the ground-truth boxes.

:func:`write_tours_figure` draws a top view (x-y) and a side view (x-z) of a world's boxes
with every executed tour from the mission's trajectory logs: the UGV's driven path and the
UAV's airborne path, one colour per robot, like the paper's figure of Env 1 (the UGV in the
tunnel, the UAV over the scaffolding). Boxes are shaded by their ``kind``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.patches import Rectangle

from eace_opt.boxes import Box
from eace_opt.exploration.trajectory import TourLog

__all__ = ["plot_tours", "write_tours_figure"]

_SHADE = {"floor": None, "wall": "0.35", "tunnel": "tab:brown", "scaffold": "tab:olive"}


def _boxes(ax: Axes, boxes: Sequence[Box], axes: tuple[int, int]) -> None:
    """Boxes projected on ``axes``; in a side view the walls (which would hide everything)
    are left out."""
    i, j = axes
    for b in boxes:
        colour = _SHADE.get(b.kind, "0.7")
        if colour is None or (2 in axes and b.kind == "wall"):
            continue
        ax.add_patch(
            Rectangle(
                (b.lo[i], b.lo[j]),
                b.hi[i] - b.lo[i],
                b.hi[j] - b.lo[j],
                facecolor=colour,
                edgecolor="none",
                alpha=0.45,
            )
        )


def plot_tours(
    ax: Axes, boxes: Sequence[Box], logs: Sequence[TourLog], axes: tuple[int, int]
) -> None:
    """Boxes and the robots' logged paths projected on coordinates ``axes`` (0 x, 1 y, 2 z)."""
    i, j = axes
    _boxes(ax, boxes, axes)
    for n, log in enumerate(logs):
        if log.ugv is not None and len(log.ugv):
            ax.plot(
                log.ugv.xyz[:, i],
                log.ugv.xyz[:, j],
                color="tab:blue",
                lw=1.2,
                label="UGV" if n == 0 else None,
            )
        air = [k for k, m in enumerate(log.uav.mode) if m != "docked"]
        if air:
            ax.plot(
                log.uav.xyz[air, i],
                log.uav.xyz[air, j],
                color="tab:red",
                lw=0.9,
                alpha=0.8,
                label="UAV (airborne)" if n == 0 else None,
            )
    ax.set_aspect("equal")
    ax.autoscale_view()


def write_tours_figure(
    boxes: Sequence[Box], logs: Sequence[TourLog], path: str | Path, title: str = ""
) -> Path:
    """Save a top view (x-y) above a side view (x-z) of ``logs`` over ``boxes`` (PNG)."""
    fig, (top, side) = plt.subplots(2, 1, figsize=(7, 9), height_ratios=(3, 1.2))
    plot_tours(top, boxes, logs, (0, 1))
    plot_tours(side, boxes, logs, (0, 2))
    top.set(xlabel="x (m)", ylabel="y (m)", title=title or "tours, top view")
    side.set(xlabel="x (m)", ylabel="z (m)", title="side view")
    top.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
