"""Coupled instances and results survive pickling (worker processes receive them)."""

from __future__ import annotations

import pickle

import networkx as nx
import numpy as np
from coupled_cases import line_instance

from eace_opt.coupled import CoupledInstance, generate_coupled, solve_coupled
from eace_opt.pair import Pair


def _same_graph(g: nx.Graph, h: nx.Graph) -> None:
    assert list(g.nodes) == list(h.nodes)
    for u in g.nodes:
        assert g.nodes[u]["reward"] == h.nodes[u]["reward"]
        assert np.array_equal(g.nodes[u]["pos"], h.nodes[u]["pos"])
    assert sorted(g.edges(data="length")) == sorted(h.edges(data="length"))


def _same(a: CoupledInstance, b: CoupledInstance) -> None:
    _same_graph(a.uav_graph, b.uav_graph)
    _same_graph(a.ugv_graph, b.ugv_graph)
    assert dict(a.projection) == dict(b.projection)
    assert isinstance(b.release, Pair) and b.release == a.release
    assert b.candidates == a.candidates
    assert (b.uav_budget_m, b.ugv_budget_m, b.lambda_) == (
        a.uav_budget_m,
        a.ugv_budget_m,
        a.lambda_,
    )
    assert b.name == a.name and b.metadata == a.metadata


def test_generated_and_hand_built_instances_pickle() -> None:
    for inst in (generate_coupled(20, seed=3), line_instance({0: 0, 4: 10}, {0: 0, 4: 3})):
        again = pickle.loads(pickle.dumps(inst))
        _same(inst, again)
        a = solve_coupled(inst, solver="greedy")
        b = solve_coupled(again, solver="greedy")
        assert (a.uav_walk, a.ugv_walk, a.objective) == (b.uav_walk, b.ugv_walk, b.objective)


def test_results_pickle() -> None:
    inst = line_instance({0: 0, 4: 10, 18: 50}, {0: 0, 4: 3, 18: 0})
    res = solve_coupled(inst, solver="greedy")
    again = pickle.loads(pickle.dumps(res))
    assert again == res and isinstance(again.collect, Pair)
