"""The fallback of Algorithm 2 (lines 14-20) and the candidate feasibility test (line 6).

When no candidate collect pair is reachable by both robots within τ̄, no aerial tour is
flown: the UAV stays on the UGV (σ_uav = ∅) and the UGV repositions freely (no budget)
towards the node of maximum information gain over V_uav ∪ V_ugv:

- a ground node: the UGV drives to it;
- an air node ``a``: the UGV drives to ``π(a)`` when ``a`` has a projection the UGV can
  reach; otherwise to the reachable ground node nearest to the vertical projection of ``a``,
  i.e. minimising the horizontal (x, y) Euclidean distance to ``pos(a)`` (ties: the node
  closer to the release by path length, then layer order).

Ground nodes the UGV cannot reach from v_rel are skipped (it cannot drive there). Ties on
the gain prefer ground nodes, then layer order. When no node has positive gain the UGV
stays at v_rel. The validator re-derives the same rule on its own
(:func:`eace_opt.coupled.validation.fallback_target`).
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass

import numpy as np

from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.layers import LayerGraph
from eace_opt.tolerance import budget_slack

__all__ = ["Reach", "fallback_target", "feasible_candidates"]


@dataclass(frozen=True)
class Reach:
    """Single-source Dijkstra on both layers from the release pair (Algorithm 2, lines 4-5)."""

    uav: LayerGraph
    ugv: LayerGraph
    d_uav: np.ndarray
    p_uav: np.ndarray
    d_ugv: np.ndarray
    p_ugv: np.ndarray

    @classmethod
    def compute(
        cls,
        instance: CoupledInstance,
        uav: LayerGraph | None = None,
        ugv: LayerGraph | None = None,
    ) -> Reach:
        """Build both layers (unless given) and run one Dijkstra per layer."""
        uav = uav or LayerGraph.from_graph(instance.uav_graph)
        ugv = ugv or LayerGraph.from_graph(instance.ugv_graph)
        v_rel, va_rel = instance.release
        d_a, p_a = uav.dijkstra([uav.index[va_rel]])
        d_g, p_g = ugv.dijkstra([ugv.index[v_rel]])
        return cls(uav, ugv, d_a[0], p_a[0], d_g[0], p_g[0])

    def ugv_walk_to(self, instance: CoupledInstance, target: Hashable) -> tuple[Hashable, ...]:
        """Shortest UGV walk from v_rel to ``target``."""
        s = self.ugv.index[instance.release[0]]
        return self.ugv.path(self.p_ugv, s, self.ugv.index[target])

    def uav_walk_to(self, instance: CoupledInstance, target: Hashable) -> tuple[Hashable, ...]:
        """Shortest UAV walk from v'_rel to ``target``."""
        s = self.uav.index[instance.release[1]]
        return self.uav.path(self.p_uav, s, self.uav.index[target])


def feasible_candidates(
    instance: CoupledInstance, reach: Reach
) -> list[tuple[Hashable, float, float]]:
    """Candidates reachable by both robots within their budgets: ``(air, Δ_uav, Δ_ugv)``.

    Order follows ``instance.candidates`` (the order Algorithm 2 iterates them in).
    """
    b_uav = budget_slack(instance.uav_budget_m)
    b_ugv = budget_slack(instance.ugv_budget_m)
    out = []
    for a in instance.candidates or ():
        da = float(reach.d_uav[reach.uav.index[a]])
        dg = float(reach.d_ugv[reach.ugv.index[instance.projection[a]]])
        if da <= b_uav and dg <= b_ugv:
            out.append((a, da, dg))
    return out


def fallback_target(
    instance: CoupledInstance, reach: Reach
) -> tuple[Hashable, str, Hashable | None]:
    """Ground node the UGV drives to in the fallback, with why: ``(target, reason, node)``.

    ``reason`` is ``"ground"`` (max-gain node is a ground node), ``"air"`` (max-gain node is an
    air node; ``node`` names it) or ``"stay"`` (no positive gain anywhere).
    """
    v_rel = instance.release[0]
    ugv, uav = reach.ugv, reach.uav
    reachable = np.isfinite(reach.d_ugv)
    g_gain = np.where(reachable, ugv.rewards, -np.inf)
    best_g = int(np.argmax(g_gain)) if g_gain.size else -1
    g_val = float(g_gain[best_g]) if best_g >= 0 else -np.inf
    best_a = int(np.argmax(uav.rewards)) if uav.rewards.size else -1
    a_val = float(uav.rewards[best_a]) if best_a >= 0 else -np.inf
    if max(g_val, a_val) <= 0:
        return v_rel, "stay", None
    if g_val >= a_val:
        return ugv.ids[best_g], "ground", ugv.ids[best_g]
    air = uav.ids[best_a]
    proj = instance.projection.get(air)
    if proj is not None and reachable[ugv.index[proj]]:
        return proj, "air", air
    return _nearest_reachable_ground(instance, reach, air), "air", air


def _nearest_reachable_ground(instance: CoupledInstance, reach: Reach, air: Hashable) -> Hashable:
    pos = np.asarray(instance.uav_graph.nodes[air].get("pos", (0.0, 0.0, 0.0)), dtype=float)
    ids = [i for i in np.flatnonzero(np.isfinite(reach.d_ugv))]
    xy = np.array(
        [
            np.asarray(instance.ugv_graph.nodes[reach.ugv.ids[i]].get("pos", (np.inf,) * 3))[:2]
            for i in ids
        ],
        dtype=float,
    )
    horiz = np.hypot(xy[:, 0] - pos[0], xy[:, 1] - pos[1])
    order = np.lexsort((np.arange(len(ids)), reach.d_ugv[ids], horiz))
    return reach.ugv.ids[ids[int(order[0])]]
