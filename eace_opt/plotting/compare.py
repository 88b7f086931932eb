"""Figures of a solver comparison: gap and time against instance size, one series per solver."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = ["plot_gap_time"]

_MARKERS = "os^Dv<>ph*"


def plot_gap_time(
    rows: Sequence[Mapping[str, Any]],
    solvers: Sequence[str],
    axes: Sequence[Axes] | None = None,
    *,
    gap_key: str = "gap_best_known",
    title: str | None = None,
) -> Figure:
    """Scatter gap (percent) and seconds against ``n`` per solver.

    ``rows`` are per instance and solver mappings with keys ``solver``, ``n``, ``seconds``
    and ``gap_key`` (rows whose gap is ``None`` are left out of the gap panel). ``axes`` are
    two Axes (gap, time) and the figure returned is theirs (the root one); a new figure is made
    when omitted.
    """
    if axes is None:
        fig, (ax_gap, ax_time) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    else:
        ax_gap, ax_time = axes
        root = ax_gap.get_figure(root=True)
        if root is None:
            raise ValueError("the axes belong to no figure")
        fig = root
    for k, s in enumerate(solvers):
        rs = [r for r in rows if r["solver"] == s]
        marker = _MARKERS[k % len(_MARKERS)]
        pts = [(r["n"], r[gap_key]) for r in rs if r.get(gap_key) is not None]
        if pts:
            ax_gap.scatter(*zip(*pts, strict=True), label=s, marker=marker, alpha=0.75)
        if rs:
            ax_time.scatter(
                [r["n"] for r in rs],
                [max(r["seconds"], 1e-4) for r in rs],
                label=s,
                marker=marker,
                alpha=0.75,
            )
    ax_gap.axhline(0.0, color="0.6", lw=0.8)
    ax_gap.set_xlabel("nodes n")
    ax_gap.set_ylabel("gap to best known (%)" if gap_key == "gap_best_known" else "gap (%)")
    ax_time.set_xlabel("nodes n")
    ax_time.set_ylabel("seconds (median over seeds)")
    ax_time.set_yscale("log")
    for ax in (ax_gap, ax_time):
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize="small")
    if title:
        fig.suptitle(title)
    return fig
