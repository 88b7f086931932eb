"""An interactive 3-D viewer of one exploration run, as one self-contained HTML file.

The page (plotly, with plotly.js embedded: it opens offline) shows the final occupancy map
as a point cloud of occupied voxels coloured by height, the two roadmap layers and their
rendezvous edges, each tour's UAV and UGV paths with the release and collect pairs, and the
explored share over mission time below. A slider picks one tour (or all); clicking a legend
entry toggles that layer.

Large maps stay responsive: the point cloud holds at most :data:`MAX_MAP_POINTS` (60,000)
points. When a map has more occupied voxels, they are merged on a coarser grid (2×, 3×, ...
the voxel size) until the count fits, and the markers grow accordingly. The floor layer
(bottom voxel layer) is left out, as in the top view.
"""

from __future__ import annotations

import html
from collections.abc import Hashable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from eace_opt.atomic import atomic_write_text
from eace_opt.errors import InvalidParameterError, OutputExistsError
from eace_opt.mapping.occupancy import OCCUPIED
from eace_opt.plotting.run_files import ROADMAP_FILE, Roadmap, RunFiles, read_run

if TYPE_CHECKING:
    import plotly.graph_objects as go

__all__ = [
    "DIV_ID",
    "MAX_MAP_POINTS",
    "VIEWER_FILE",
    "build_viewer",
    "decimate_voxels",
    "viewer_html",
    "write_viewer",
]

MAX_MAP_POINTS = 60_000
"""Upper bound on the occupied-voxel points drawn (keeps large maps responsive)."""

VIEWER_FILE = "viewer.html"
"""Default file name, written inside the run folder."""

DIV_ID = "eace-viewer"
"""Id of the plot's ``<div>`` in the page."""

UAV_COLOR = "#8e44ad"
UGV_COLOR = "#1e8449"
AIR_PRM_COLOR = "#b39ddb"
GROUND_PRM_COLOR = "#a5d6a7"
RENDEZVOUS_COLOR = "#90a4ae"
RELEASE_COLOR = "#1565c0"
COLLECT_COLOR = "#c62828"


def decimate_voxels(
    ijk: NDArray[np.integer[Any]], max_points: int = MAX_MAP_POINTS
) -> tuple[NDArray[np.float64], int]:
    """Merge voxel indices ``(n, 3)`` on the coarsest-needed grid so at most ``max_points`` remain.

    Returns the merged cells' centres in voxel units and the merge factor (1 = unchanged).
    Deterministic and spatially even, unlike random sampling.
    """
    if max_points < 1:
        raise InvalidParameterError("must be >= 1", field="max_points")
    voxels = np.asarray(ijk, dtype=np.int64).reshape(-1, 3)
    cells, factor = voxels, 1
    while len(cells) > max_points:
        factor += 1
        cells = np.unique(voxels // factor, axis=0)
    centres: NDArray[np.float64] = (cells.astype(np.float64) + 0.5) * factor - 0.5
    return centres, factor


def build_viewer(run: RunFiles | str | Path, *, max_points: int = MAX_MAP_POINTS) -> go.Figure:
    """The viewer figure of a run (a :class:`RunFiles` or its folder)."""
    from plotly.subplots import make_subplots

    files = run if isinstance(run, RunFiles) else read_run(run)
    fig = make_subplots(
        rows=2,
        cols=1,
        specs=[[{"type": "scene"}], [{"type": "xy"}]],
        row_heights=[0.76, 0.24],
        vertical_spacing=0.07,
    )
    for trace in _map_traces(files, max_points):
        fig.add_trace(trace, row=1, col=1)
    if files.roadmap is not None:
        for trace in _roadmap_traces(files.roadmap):
            fig.add_trace(trace, row=1, col=1)
    fig.add_trace(_coverage_trace(files), row=2, col=1)
    tours = [t for t in files.log["tours"] if t.get("kind") != "idle"]
    for trace in _legend_proxies():
        fig.add_trace(trace, row=1, col=1)
    per_tour: list[list[int]] = []
    highlights: list[int] = []
    for k, tour in enumerate(tours):
        first = len(fig.data)
        for trace in _tour_traces(tour, k):
            fig.add_trace(trace, row=1, col=1)
        per_tour.append(list(range(first, len(fig.data))))
        highlights.append(len(fig.data))
        fig.add_trace(_tour_coverage_trace(files, tours, k), row=2, col=1)
    _layout(fig, files, tours)
    if per_tour:
        _slider(fig, per_tour, highlights)
    return fig


def viewer_html(fig: go.Figure) -> str:
    """The page of a viewer figure: one HTML document with plotly.js embedded (no network)."""
    return str(
        fig.to_html(
            include_plotlyjs=True,
            full_html=True,
            div_id=DIV_ID,
            config={"displaylogo": False, "responsive": True},
        )
    )


def write_viewer(
    run_dir: str | Path,
    out: str | Path | None = None,
    *,
    force: bool = False,
    max_points: int = MAX_MAP_POINTS,
) -> Path:
    """Write the viewer of ``run_dir`` to ``out`` (default ``RUN_DIR/viewer.html``).

    The file is written to a temporary file beside it and moved into place, so a reader
    never sees half a page; an existing file is kept unless ``force``.
    """
    path = Path(run_dir) / VIEWER_FILE if out is None else Path(out)
    if path.exists() and not force:
        raise OutputExistsError(path)
    html = viewer_html(build_viewer(run_dir, max_points=max_points))
    atomic_write_text(path, html, force=force)
    return path


def _map_traces(files: RunFiles, max_points: int) -> list[Any]:
    """The occupied voxels above the floor layer, decimated, coloured by height."""
    import plotly.graph_objects as go

    occ = files.occupancy
    grid = np.asarray(occ.grid_view)
    ijk = np.argwhere(grid[:, :, 1:] == OCCUPIED) + np.array([0, 0, 1])
    if not len(ijk):
        return []
    centres, factor = decimate_voxels(ijk, max_points)
    xyz = (np.asarray(occ.origin) + (centres + 0.5) * occ.resolution).astype(np.float32)
    return [
        go.Scatter3d(
            x=xyz[:, 0],
            y=xyz[:, 1],
            z=xyz[:, 2],
            mode="markers",
            name=f"occupied voxels ({len(xyz):,}" + (f", merged {factor}×)" if factor > 1 else ")"),
            legendgroup="map",
            marker={
                "size": 1.5 * factor,
                "color": xyz[:, 2],
                "colorscale": "Viridis",
                "colorbar": {"title": {"text": "height (m)"}, "len": 0.6, "y": 0.7, "x": 1.0},
                "opacity": 0.8,
            },
            hoverinfo="skip",
        )
    ]


def _segments(
    pos: Mapping[Hashable, NDArray[np.float64]],
    other: Mapping[Hashable, NDArray[np.float64]],
    pairs: Sequence[tuple[Hashable, Hashable]],
) -> NDArray[np.float64]:
    """Line segments ``pos[u] → other[v]`` as one polyline with NaN gaps, shape ``(3k, 3)``."""
    rows = [(pos[u], other[v]) for u, v in pairs if u in pos and v in other]
    out = np.full((3 * len(rows), 3), np.nan)
    for i, (a, b) in enumerate(rows):
        out[3 * i], out[3 * i + 1] = a, b
    return out


def _line(xyz: NDArray[np.float64], **kw: Any) -> Any:
    import plotly.graph_objects as go

    p = np.asarray(xyz, dtype=float).reshape(-1, 3)
    return go.Scatter3d(x=p[:, 0], y=p[:, 1], z=p[:, 2], **kw)


def _roadmap_traces(rm: Roadmap) -> list[Any]:
    """Both PRM layers (edges and nodes) and the rendezvous edges."""
    label = f" ({rm.source})" if rm.source != ROADMAP_FILE else ""
    out = []
    for name, group, nodes, edges, color in (
        ("UAV roadmap", "uav-prm", rm.air, rm.air_edges, AIR_PRM_COLOR),
        ("UGV roadmap", "ugv-prm", rm.ground, rm.ground_edges, GROUND_PRM_COLOR),
    ):
        out.append(
            _line(
                _segments(nodes, nodes, edges),
                mode="lines",
                name=f"{name}: {len(nodes)} nodes, {len(edges)} edges{label}",
                legendgroup=group,
                line={"color": color, "width": 1},
                opacity=0.7,
                hoverinfo="skip",
            )
        )
        ids = list(nodes)
        out.append(
            _line(
                np.array([nodes[u] for u in ids]),
                mode="markers",
                name=name,
                legendgroup=group,
                showlegend=False,
                marker={"size": 2.5, "color": color},
                text=[f"{name} node {u}" for u in ids],
                hoverinfo="text",
            )
        )
    out.append(
        _line(
            _segments(rm.air, rm.ground, rm.projection),
            mode="lines",
            name=f"rendezvous edges ({len(rm.projection)})",
            legendgroup="rendezvous",
            visible="legendonly",
            line={"color": RENDEZVOUS_COLOR, "width": 1, "dash": "dot"},
            hoverinfo="skip",
        )
    )
    return out


PATH_LAYERS = (
    ("UAV paths", "uav-paths", UAV_COLOR, "lines"),
    ("UGV paths", "ugv-paths", UGV_COLOR, "lines"),
    ("release pairs", "release", RELEASE_COLOR, "lines+markers"),
    ("collect pairs", "collect", COLLECT_COLOR, "lines+markers"),
)
"""Per-tour layers: legend label, legend group, colour, mode."""


def _legend_proxies() -> list[Any]:
    """One always-present legend entry per tour layer (the tour traces hide their own)."""
    return [
        _line(
            np.full((1, 3), np.nan),
            mode=mode,
            name=name,
            legendgroup=group,
            line={"color": color, "width": 4},
            marker={"size": 5, "color": color},
            hoverinfo="skip",
        )
        for name, group, color, mode in PATH_LAYERS
    ]


def _tour_traces(tour: Mapping[str, Any], k: int) -> list[Any]:
    """One tour: UAV path, UGV path, release pair and collect pair (ground and air point)."""
    uav = np.asarray(tour.get("uav_path") or [], dtype=float).reshape(-1, 3)
    ugv = np.asarray(tour.get("ugv_path") or [], dtype=float).reshape(-1, 3)
    label = f"tour {k + 1} ({tour.get('kind', '?')})"
    team = (tour.get("info") or {}).get("uav_paths") or []
    flown = uav
    if len(team) > 1:  # every UAV's path in one trace, broken between UAVs
        parts = [np.asarray(p, dtype=float).reshape(-1, 3) for p in team]
        gap = np.full((1, 3), np.nan)
        flown = np.vstack([row for p in parts if len(p) for row in (p, gap)][:-1] or [uav])
    pairs = {
        "release": (ugv[:1], uav[:1]) if tour.get("release") is not None else None,
        "collect": (ugv[-1:], uav[-1:]) if tour.get("collect") is not None else None,
    }
    paths = {"uav-paths": flown, "ugv-paths": ugv}
    out = []
    for name, group, color, mode in PATH_LAYERS:
        if group in paths:
            xyz = paths[group]
            width = 9 if group == "ugv-paths" else 6
            extra: dict[str, Any] = {"line": {"color": color, "width": width}}
        else:
            pair = pairs[group]
            xyz = np.vstack(pair) if pair is not None else np.empty((0, 3))
            symbol = "diamond" if group == "release" else "x"
            extra = {
                "line": {"color": color, "width": 3, "dash": "dash"},
                "marker": {"size": 6, "color": color, "symbol": symbol},
            }
        out.append(
            _line(
                xyz,
                mode=mode,
                name=f"{name[:-1]} · {label}",
                legendgroup=group,
                showlegend=False,
                hovertemplate=f"{label} · {name[:-1]}<extra></extra>",
                **extra,
            )
        )
    return out


def _coverage_trace(files: RunFiles) -> Any:
    import plotly.graph_objects as go

    return go.Scatter(
        x=files.mission_s / 60.0,
        y=100.0 * files.explored,
        mode="lines",
        name="explored share",
        legendgroup="coverage",
        line={"color": "#1b6ac9", "width": 2},
        hovertemplate="%{x:.2f} min · %{y:.1f} %<extra></extra>",
    )


def _tour_coverage_trace(files: RunFiles, tours: Sequence[Mapping[str, Any]], k: int) -> Any:
    """The part of the coverage curve that tour ``k`` spans (highlighted by the slider)."""
    import plotly.graph_objects as go

    start = float(tours[k - 1]["mission_end_s"]) if k > 0 else 0.0
    end = float(tours[k].get("mission_end_s", start))
    mask = (files.mission_s >= start) & (files.mission_s <= end)
    return go.Scatter(
        x=files.mission_s[mask] / 60.0,
        y=100.0 * files.explored[mask],
        mode="lines",
        name=f"tour {k + 1}",
        legendgroup="coverage",
        showlegend=False,
        visible=False,
        line={"color": "#e67e22", "width": 5},
        hoverinfo="skip",
    )


def _layout(fig: go.Figure, files: RunFiles, tours: Sequence[Mapping[str, Any]]) -> None:
    """Title, size, legend and axes."""
    log = files.log
    cfg = log.get("config", {})
    final = 100.0 * float(files.explored[-1]) if len(files.explored) else 0.0
    world = html.escape(str(log.get("world", "?")))  # a user's file names it: show it as text
    title = (
        f"{world} · {cfg.get('method', '?')} · seed {cfg.get('seed', '?')} · "
        f"{final:.1f} % explored · {len(tours)} tours"
    )
    if files.roadmap is None:
        title += " · no roadmap in the run folder"
    fig.update_layout(
        title={"text": title, "x": 0.01},
        height=900,
        margin={"l": 10, "r": 10, "t": 50, "b": 100},
        legend={"x": 0.0, "y": 0.98, "bgcolor": "rgba(255,255,255,0.7)"},
        scene={
            "aspectmode": "data",
            "xaxis": {"title": {"text": "x (m)"}},
            "yaxis": {"title": {"text": "y (m)"}},
            "zaxis": {"title": {"text": "z (m)"}},
        },
    )
    fig.update_xaxes(title_text="mission time (min)", row=2, col=1)
    fig.update_yaxes(title_text="explored (%)", range=[0, 100], row=2, col=1)


def _slider(fig: go.Figure, per_tour: Sequence[Sequence[int]], highlights: Sequence[int]) -> None:
    """The tour slider: "all" shows every tour's 3-D traces, step k only tour k's (and its
    stretch of the coverage curve). Steps restyle the tour traces only, so the map and roadmap
    keep their legend toggles."""
    indices = [i for ids in per_tour for i in ids] + list(highlights)
    steps = [
        {
            "label": "all",
            "method": "restyle",
            "args": [{"visible": [i not in highlights for i in indices]}, indices],
        }
    ]
    for k, ids in enumerate(per_tour):
        shown = {*ids, highlights[k]}
        steps.append(
            {
                "label": str(k + 1),
                "method": "restyle",
                "args": [{"visible": [i in shown for i in indices]}, indices],
            }
        )
    fig.update_layout(
        sliders=[
            {
                "active": 0,
                "currentvalue": {"prefix": "tour: "},
                "pad": {"t": 10},
                "x": 0.05,
                "len": 0.9,
                "y": -0.03,
                "yanchor": "top",
                "steps": steps,
            }
        ]
    )
