"""Tiny hand-built coupled instances on a line (shared by the coupled tests).

Both layers are paths along the x axis; air node ``a<x>`` flies at z = 2 above ground node
``g<x>`` (its projection). Budgets are Table I's: 30 m for the UAV, 20.4 m for the UGV.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping

import networkx as nx
import numpy as np

from eace_opt.coupled.instance import CoupledInstance


def line_instance(
    air: Mapping[int, float],
    ground: Mapping[int, float],
    *,
    unprojected: Mapping[int, float] | None = None,
    candidates: tuple[str, ...] | None = None,
    lambda_: float = 0.001,
) -> CoupledInstance:
    """Air nodes at the x positions of ``air`` (x -> gain), ground nodes likewise.

    Every air node whose x is also a ground x gets that ground node as its projection.
    ``unprojected`` adds air nodes (x -> gain) at z = 3 without a projection. x = 0 must be
    in both layers (the release pair).
    """
    uav, ugv = nx.Graph(), nx.Graph()
    for x, r in sorted(air.items()):
        uav.add_node(f"a{x}", pos=np.array([float(x), 0.0, 2.0]), reward=float(r))
    for x, r in sorted((unprojected or {}).items()):
        uav.add_node(f"u{x}", pos=np.array([float(x), 0.5, 3.0]), reward=float(r))
    for x, r in sorted(ground.items()):
        ugv.add_node(f"g{x}", pos=np.array([float(x), 0.0, 0.0]), reward=float(r))
    for g in (uav, ugv):
        nodes = sorted(g.nodes, key=lambda u: g.nodes[u]["pos"][0])
        for u, v in itertools.pairwise(nodes):
            g.add_edge(u, v, length=float(np.linalg.norm(g.nodes[u]["pos"] - g.nodes[v]["pos"])))
    projection = {f"a{x}": f"g{x}" for x in air if x in ground}
    return CoupledInstance(
        uav, ugv, projection, ("g0", "a0"), candidates=candidates, lambda_=lambda_, name="line"
    )
