"""Files one mission leaves in its output folder.

- ``coverage.csv``: the coverage trace (one row per map update, every clock);
- ``tours.json``: the per-tour log (both walks with positions, times, gains, checks) and the
  run summary;
- ``map.npz``: the final occupancy map (:meth:`OccupancyMap.load` reads it);
- ``instances/tour-NNN.json``: each tour's coupled instance (our method), readable by
  ``eace solve`` (written by the mission while it runs).

The top view (``topview.png``) is a figure: :func:`eace_opt.plotting.runs.write_mission_files`
adds it to these files.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from eace_opt.atomic import atomic_open
from eace_opt.exploration.metrics import write_trace_csv
from eace_opt.exploration.records import MissionResult

__all__ = ["write_mission_outputs"]


def write_mission_outputs(
    result: MissionResult, out_dir: str | Path, *, occ: Any = None, world: Any = None
) -> dict[str, Path]:
    """Write the trace CSV, the tour log JSON and (given the final map) the map.

    ``world`` is accepted so every mission writer has one signature; data files need none.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"coverage": out / "coverage.csv", "tours": out / "tours.json"}
    write_trace_csv(result.trace, paths["coverage"])
    with atomic_open(paths["tours"]) as fh:
        json.dump(result.to_dict(), fh, indent=1)
    if occ is not None:
        paths["map"] = Path(occ.save(out / "map.npz"))
    return paths
