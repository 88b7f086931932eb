"""GSEC separation: components on integer points, max-flow on fractional ones."""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eace_opt.formulations.separation import (
    GSEC,
    component_gsecs,
    cut_value,
    gsec_row,
    mincut_gsecs,
    prepare_separation,
    separate_gsecs,
    support_components,
)


def _complete(n: int) -> tuple[np.ndarray, np.ndarray]:
    pairs = np.array(list(itertools.combinations(range(n), 2)))
    return pairs[:, 0], pairs[:, 1]


def _values(n: int, tails, heads, cycles: list[list[int]]) -> tuple[np.ndarray, np.ndarray]:
    x = np.zeros(tails.size)
    y = np.zeros(n)
    index = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(tails, heads, strict=True))}
    for cyc in cycles:
        for a, b in itertools.pairwise([*cyc, cyc[0]]):
            x[index[(min(a, b), max(a, b))]] = 1.0
        y[cyc] = 1.0
    return x, y


def test_components_find_each_subtour() -> None:
    n = 9
    tails, heads = _complete(n)
    x, y = _values(n, tails, heads, [[0, 1, 2], [3, 4, 5], [6, 7, 8]])
    cuts = component_gsecs(n, tails, heads, x, y, root=0)
    assert sorted(c.nodes for c in cuts) == [(3, 4, 5), (6, 7, 8)]
    for c in cuts:
        assert c.violation == pytest.approx(2.0)
        assert c.k in c.nodes


def test_connected_integer_point_has_no_cut() -> None:
    n = 6
    tails, heads = _complete(n)
    x, y = _values(n, tails, heads, [[0, 2, 4, 1]])
    assert separate_gsecs(n, tails, heads, x, y, root=0) == []
    labels = support_components(n, tails, heads, x)
    assert len({labels[0], labels[2], labels[4], labels[1]}) == 1


def test_mincut_finds_fractional_violation_components_miss() -> None:
    # Degree-feasible point: triangles 0-1-2 and 3-4-5 joined by two edges of 0.25.
    n = 6
    tails, heads = _complete(n)
    x = np.zeros(tails.size)
    index = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(tails, heads, strict=True))}
    for a, b, v in [
        (0, 1, 1),
        (1, 2, 1),
        (0, 2, 0.75),
        (3, 4, 1),
        (4, 5, 1),
        (3, 5, 0.75),
        (2, 3, 0.25),
        (0, 5, 0.25),
    ]:
        x[index[(a, b)]] = v
    y = np.ones(n)
    assert component_gsecs(n, tails, heads, x, y, root=0) == []
    cuts = mincut_gsecs(n, tails, heads, x, y, root=0)
    assert cuts and set(cuts[0].nodes) == {3, 4, 5}
    assert cuts[0].violation == pytest.approx(1.5)


@settings(max_examples=40, deadline=None)
@given(st.integers(4, 10), st.integers(0, 10_000))
def test_mincut_is_exact_against_networkx(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    tails, heads = _complete(n)
    x = np.where(rng.random(tails.size) < 0.4, rng.random(tails.size), 0.0)
    y = rng.random(n)
    y[0] = 1.0
    cuts = mincut_gsecs(n, tails, heads, x, y, root=0, tol=1e-6)
    for c in cuts:
        assert 0 not in c.nodes
        assert c.violation == pytest.approx(2 * y[c.k] - cut_value(c.nodes, n, tails, heads, x))
        assert c.violation > 1e-6
    g = nx.Graph()
    g.add_nodes_from(range(n))
    for a, b, v in zip(tails, heads, x, strict=True):
        if v > 1e-6:
            g.add_edge(int(a), int(b), capacity=float(v))
    # Some violated GSEC exists iff some min cut root-k is below 2 y_k.
    violated = any(
        nx.minimum_cut_value(g, 0, k) < 2 * y[k] - 1e-4 for k in range(1, n) if y[k] > 1e-6
    )
    assert bool(cuts) == violated


@pytest.mark.parametrize("form", ["cut", "inside", "auto"])
def test_rows_are_equivalent_under_degree_equations(form: str) -> None:
    n = 7
    tails, heads = _complete(n)
    x, y = _values(n, tails, heads, [[0, 1, 2, 6], [3, 4, 5]])
    cut = component_gsecs(n, tails, heads, x, y, root=0)[0]
    row = gsec_row(cut, n, tails, heads, root=0, form=form)
    val = row.edge_coef @ x[row.edges] + row.node_coef @ y[row.nodes]
    assert val < row.lb or val > row.ub  # the subtour point violates the row
    xc, yc = _values(n, tails, heads, [[0, 1, 2, 3, 4, 5, 6]])
    val = row.edge_coef @ xc[row.edges] + row.node_coef @ yc[row.nodes]
    assert row.lb - 1e-9 <= val <= row.ub + 1e-9  # a Hamiltonian cycle satisfies it


def test_bad_input_is_rejected() -> None:
    tails, heads = _complete(4)
    with pytest.raises(ValueError, match="one shape"):
        support_components(4, tails, heads, np.zeros(2))
    with pytest.raises(ValueError, match="root"):
        gsec_row(GSEC((0, 1), 1, 1.0), 4, tails, heads, root=0)


def test_threshold_heuristic_finds_the_weakly_linked_set() -> None:
    n = 6
    tails, heads = _complete(n)
    x = np.zeros(tails.size)
    index = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(tails, heads, strict=True))}
    for a, b, v in [(0, 1, 1), (1, 2, 1), (0, 2, 0.75), (3, 4, 1), (4, 5, 1), (3, 5, 0.75),
                    (2, 3, 0.25), (0, 5, 0.25)]:  # fmt: skip
        x[index[(a, b)]] = v
    y = np.ones(n)
    cuts = separate_gsecs(n, tails, heads, x, y, root=0, heuristic=(0.5,))
    assert [set(c.nodes) for c in cuts] == [{3, 4, 5}]


@settings(max_examples=40, deadline=None)
@given(st.integers(min_value=0, max_value=10_000))
def test_dense_and_scipy_max_flows_find_the_same_cuts(seed: int) -> None:
    # Both codes return the sink side of the minimal minimum cut, so the cut sets agree.
    rng = np.random.default_rng(seed)
    n = 12
    tails, heads = _complete(n)
    x = np.where(rng.random(tails.size) < 0.3, rng.random(tails.size), 0.0)
    y = rng.random(n)
    found = {
        m: sorted((c.nodes, c.k) for c in mincut_gsecs(n, tails, heads, x, y, 0, method=m))
        for m in ("dense", "scipy")
    }
    assert found["dense"] == found["scipy"]
    for cut in mincut_gsecs(n, tails, heads, x, y, 0, skip_covered=False):
        assert 2 * y[cut.k] - cut_value(cut.nodes, n, tails, heads, x) > 1e-6


def test_unknown_max_flow_method_is_rejected() -> None:
    tails, heads = _complete(3)
    with pytest.raises(ValueError, match="max-flow method"):
        mincut_gsecs(3, tails, heads, np.zeros(3), np.ones(3), 0, method="push")


def test_prepare_separation_loads_the_kernel() -> None:
    from eace_opt.formulations import separation

    assert prepare_separation() >= 0.0
    for kernel in (separation._dense_max_flow, separation._component_labels):
        assert getattr(kernel, "signatures", [None])  # compiled (or plain Python without numba)


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=0, max_value=10_000))
def test_support_components_number_components_like_scipy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 30))
    m = int(rng.integers(0, 3 * n + 1))
    tails, heads = rng.integers(0, n, m), rng.integers(0, n, m)
    x = np.where(rng.random(m) < 0.6, rng.random(m), 0.0)
    on = x > 1e-6
    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    graph.add_edges_from(zip(tails[on].tolist(), heads[on].tolist(), strict=True))
    labels = support_components(n, tails, heads, x)
    expected = np.empty(n, dtype=int)
    for lab, comp in enumerate(sorted(nx.connected_components(graph), key=min)):
        expected[list(comp)] = lab
    assert labels.tolist() == expected.tolist()
