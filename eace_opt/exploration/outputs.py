"""Files one mission leaves in its output folder.

- ``coverage.csv``: the coverage trace (one row per map update, every clock);
- ``tours.json``: the per-tour log (both walks with positions, times, gains, checks) and the
  run summary;
- ``topview.png``: the final map seen from above with every tour;
- ``map.npz``: the final occupancy map (:meth:`OccupancyMap.load` reads it);
- ``instances/tour-NNN.json``: each tour's coupled instance (our method), readable by
  ``eace solve`` (written by the mission while it runs).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from eace_opt.exploration.metrics import write_trace_csv
from eace_opt.exploration.records import MissionResult

__all__ = ["write_mission_outputs"]


def write_mission_outputs(
    result: MissionResult, out_dir: str | Path, *, occ: Any = None, world: Any = None
) -> dict[str, Path]:
    """Write the trace CSV, the tour log JSON and (given the final map) the top view and map."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"coverage": out / "coverage.csv", "tours": out / "tours.json"}
    write_trace_csv(result.trace, paths["coverage"])
    with open(paths["tours"], "w") as fh:
        json.dump(result.to_dict(), fh, indent=1)
    if occ is not None:
        import matplotlib.pyplot as plt

        from eace_opt.exploration.mission import map_grid
        from eace_opt.plotting.exploration import plot_topview

        fig, ax = plt.subplots(figsize=(7, 7))
        m = result.metrics()
        title = (
            f"{result.world} · {result.config['method']} · seed {result.config['seed']} · "
            f"{m.final_explored_pct:.1f} % in {m.mission_min:.1f} min, {result.n_tours} tours"
        )
        plot_topview(
            map_grid(occ),
            occ.origin,
            occ.resolution,
            [t.to_dict() for t in result.tours],
            ax=ax,
            title=title,
            start_xy=None if world is None else world.start_xy,
        )
        fig.tight_layout()
        paths["topview"] = out / "topview.png"
        fig.savefig(paths["topview"], dpi=120)
        plt.close(fig)
        paths["map"] = Path(occ.save(out / "map.npz"))
    return paths
