"""Layer graphs as plain data: for the coupled instance of a tour and for saved roadmaps."""

from __future__ import annotations

import networkx as nx

__all__ = ["edge_rows", "export_graph", "node_rows"]


def export_graph(g: nx.Graph) -> nx.Graph:
    """Copy of a layer graph with int ids, ``pos`` as a float tuple, ``reward``,
    ``best_yaw`` and edge ``length`` as floats (what a coupled instance stores)."""
    out = nx.Graph()
    for u, d in g.nodes(data=True):
        out.add_node(
            int(u),
            pos=tuple(float(x) for x in d["pos"]),
            reward=float(d.get("reward", 0.0)),
            best_yaw=float(d.get("best_yaw", 0.0)),
        )
    for u, v, d in g.edges(data=True):
        out.add_edge(int(u), int(v), length=float(d["length"]))
    return out


def node_rows(g: nx.Graph) -> list[list[float]]:
    """``[id, x, y, z, reward, best_yaw]`` per node, in insertion order."""
    return [
        [int(u), *(float(x) for x in d["pos"]), float(d["reward"]), float(d["best_yaw"])]
        for u, d in g.nodes(data=True)
    ]


def edge_rows(g: nx.Graph) -> list[list[float]]:
    """``[u, v, length]`` per edge."""
    return [[int(u), int(v), float(d["length"])] for u, v, d in g.edges(data=True)]
