"""Shared fixtures: tiny instances of every kind, the test data folder, the benchmark folder."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from eace_opt.instance import OPInstance
from eace_opt.io.benchmarks import benchmark_dir

DATA = Path(__file__).parent / "data"


@pytest.fixture
def data_dir() -> Path:
    """The folder of tiny hand-made files, ``tests/data``."""
    return DATA


@pytest.fixture
def io_data() -> Path:
    """The folder of hand-made instance files, ``tests/data/io``."""
    return DATA / "io"


@pytest.fixture
def square_tour() -> OPInstance:
    """A closed tour on the corners of a unit square plus its centre (rewards 0, 1, 2, 3, 4)."""
    coords = [[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]
    return OPInstance.from_coords(coords, [0, 1, 2, 3, 4], start=0, budget=3.0, name="square")


@pytest.fixture
def line_path() -> OPInstance:
    """An open path 0 -> 1 on a line with two detour nodes."""
    coords = [[0, 0], [4, 0], [1, 1], [3, 1], [2, 5]]
    return OPInstance.from_coords(
        coords, [0, 0, 5, 7, 100], start=0, end=1, budget=6.0, name="line"
    )


@pytest.fixture
def matrix_path() -> OPInstance:
    """A 4-node matrix instance, path 0 -> 3."""
    d = np.array([[0, 2, 3, 4], [2, 0, 2, 3], [3, 2, 0, 2], [4, 3, 2, 0]], dtype=float)
    return OPInstance.from_matrix(d, [0, 5, 6, 0], start=0, end=3, budget=6, name="mat")


@pytest.fixture
def roadmap_graph() -> nx.Graph:
    """A small roadmap: a 2x3 grid with a dead-end branch; edge attribute ``weight``."""
    g = nx.Graph()
    edges = [
        ("a", "b", 1.0),
        ("b", "c", 1.0),
        ("a", "d", 1.0),
        ("b", "e", 1.0),
        ("c", "f", 1.0),
        ("d", "e", 1.0),
        ("e", "f", 1.0),
        ("c", "x", 0.5),
    ]
    for u, v, w in edges:
        g.add_edge(u, v, weight=w)
    rewards = {"a": 0, "b": 0, "c": 4, "d": 2, "e": 0, "f": 3, "x": 5}
    nx.set_node_attributes(g, rewards, "reward")
    return g


@pytest.fixture
def roadmap_instance(roadmap_graph: nx.Graph) -> OPInstance:
    """The closure instance of :func:`roadmap_graph` from ``a`` to ``f``, budget 5."""
    return OPInstance.from_roadmap(roadmap_graph, start="a", end="f", budget=5.0, name="grid")


@pytest.fixture
def bench_root() -> Path:
    """The public benchmark folder; the test is skipped when it is absent."""
    root = benchmark_dir()
    if root is None:
        pytest.skip(
            "benchmark folder not found: set EACE_BENCHMARKS or place it at "
            "../shared/benchmarks/op next to the repository"
        )
    return root
