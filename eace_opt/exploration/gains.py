"""UpdateInfoGain (Algorithm 3, line 4): node gains on the roadmap after a map update.

Gains come from the mapping part's :class:`~eace_opt.mapping.gain.GainModel` (UAV: best over
yaw bins, remembering the yaw; UGV: omnidirectional LiDAR). Only nodes that are new, or
within sensor range of a voxel that changed since the last update
(:meth:`DualLayerPRM.nodes_near`), are recomputed; the others keep their cached value,
which a map change out of sensor range cannot alter. The gains are written to the roadmap
with :meth:`DualLayerPRM.set_rewards`, where the coupled instance and the OP instances read
them as the rewards S^uav and S^ugv.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from eace_opt.exploration.mission import Mission

__all__ = ["GainState", "refresh_gains"]


@dataclass
class GainState:
    """Cached gains per node id: ``uav[node] = (gain, best_yaw)``, ``ugv[node] = gain``."""

    uav: dict[Hashable, tuple[float, float]] = field(default_factory=dict)
    ugv: dict[Hashable, float] = field(default_factory=dict)
    recomputed: dict[str, int] = field(default_factory=dict)


def _stale(m: Mission, layer: str, ids: np.ndarray, cache: dict, changed: np.ndarray, reach: float):
    near = set()
    if changed.size and cache:
        near = {int(u) for u in m.prm.nodes_near(layer, m.map, changed, reach)}
    return np.array(
        [i for i, u in enumerate(ids) if int(u) not in cache or int(u) in near], dtype=np.int64
    )


def refresh_gains(m: Mission, changed: np.ndarray, *, ugv: bool) -> None:
    """Bring the air layer's gains (and the ground layer's when ``ugv``) up to date."""
    state: GainState = m.gains
    prm = m.prm
    margin = float(m.map.resolution)
    ids, pos = prm.positions("uav")
    live = {int(u) for u in ids}
    state.uav = {u: v for u, v in state.uav.items() if u in live}
    todo = _stale(m, "uav", ids, state.uav, changed, m.cfg.uav.sensor_range_m + margin)
    if todo.size:
        gains, yaws = m.gain_model.uav_gain(m.map, pos[todo])
        for k, g, y in zip(todo, gains, yaws, strict=True):
            state.uav[int(ids[k])] = (float(g), float(y))
    state.recomputed = {"uav": int(todo.size)}
    ugv_r = None
    if ugv:
        gids, gpos = prm.positions("ugv")
        glive = {int(u) for u in gids}
        state.ugv = {u: v for u, v in state.ugv.items() if u in glive}
        gtodo = _stale(m, "ugv", gids, state.ugv, changed, m.cfg.ugv.sensor_range_m + margin)
        if gtodo.size:
            gg = m.gain_model.ugv_gain(m.map, gpos[gtodo])
            for k, g in zip(gtodo, gg, strict=True):
                state.ugv[int(gids[k])] = float(g)
        state.recomputed["ugv"] = int(gtodo.size)
        ugv_r = {u: state.ugv[u] for u in glive}
    prm.set_rewards(
        uav={u: state.uav[u][0] for u in live},
        ugv=ugv_r,
        best_yaws={u: state.uav[u][1] for u in live},
    )
