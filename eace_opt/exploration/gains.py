"""UpdateInfoGain (Algorithm 3, line 4): node gains on the roadmap after a map update.

The mapping part's :class:`~eace_opt.mapping.gain_cache.GainCache` (one per layer)
recomputes only new nodes and nodes within sensor range of voxels that changed since the last
update. The gains are written to the roadmap with :meth:`DualLayerPRM.set_rewards`, where the
coupled instance and the OP instances read them as the rewards S^uav and S^ugv (air nodes
also get their best yaw, at which the UAV looks when it visits them).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from eace_opt.mapping.coverage import CoverageCache
from eace_opt.mapping.gain import GainModel
from eace_opt.mapping.gain_cache import GainCache
from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.roadmap.layers import NodeId
from eace_opt.roadmap.prm import DualLayerPRM

__all__ = ["GainState", "refresh_gains", "refresh_ground_gains"]


@dataclass
class GainState:
    """The two layer caches and how many nodes the last update recomputed."""

    uav: GainCache[NodeId]
    ugv: GainCache[NodeId]
    recomputed: dict[str, int] = field(default_factory=dict)

    @classmethod
    def from_model(cls, model: GainModel, rewards: str = "sum") -> GainState:
        """Empty caches for both layers; with ``rewards="coverage"`` they keep each node's
        coverage set too (same gains)."""
        if rewards == "coverage":
            return cls(CoverageCache(model, "uav"), CoverageCache(model, "ugv"))
        return cls(GainCache(model, "uav"), GainCache(model, "ugv"))


def _nodes(prm: DualLayerPRM, layer: str) -> dict[NodeId, np.ndarray]:
    ids, pos = prm.positions(layer)
    return {int(u): p for u, p in zip(ids, pos, strict=True)}


def refresh_gains(
    state: GainState,
    prm: DualLayerPRM,
    occ: OccupancyMap,
    changed: np.ndarray,
    *,
    ugv: bool,
    track_ugv: bool = True,
) -> None:
    """Bring the air layer's gains (and the ground layer's when ``ugv``) up to date.

    With ``ugv=False`` and ``track_ugv`` the ground cache only records the changed voxels,
    so a later :func:`refresh_ground_gains` (TERRA's fallback) is still exact.
    """
    air = _nodes(prm, "uav")
    up = state.uav.update(occ, air, changed)
    state.recomputed = {"uav": len(up.recomputed)}
    prm.set_rewards(
        uav={u: state.uav.gain(u) for u in air},
        best_yaws={u: state.uav.best_yaw(u) for u in air},
    )
    if ugv:
        refresh_ground_gains(state, prm, occ, changed)
    elif track_ugv:
        state.ugv.mark_changed(changed)


def refresh_ground_gains(
    state: GainState, prm: DualLayerPRM, occ: OccupancyMap, changed: np.ndarray | None = None
) -> None:
    """Bring the ground layer's gains up to date and write them to the roadmap."""
    ground = _nodes(prm, "ugv")
    gup = state.ugv.update(occ, ground, changed)
    state.recomputed["ugv"] = len(gup.recomputed)
    prm.set_rewards(ugv={u: state.ugv.gain(u) for u in ground})
