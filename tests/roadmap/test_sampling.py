"""Sampling stages, the change index and the parameter checks."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.roadmap.changes import ChangeIndex
from eace_opt.roadmap.params import PRMParams
from eace_opt.roadmap.projection import ring_offsets
from eace_opt.roadmap.sampling import Layer, NodeSet, frontier_guided, region_sampling

from .helpers import Frontier


def _open_layer(blocked_x: float = np.inf) -> Layer:
    """A 10 m cube where everything with x > blocked_x is in collision."""
    return Layer("uav", np.zeros(3), np.full(3, 10.0), lambda p: p[:, 0] <= blocked_x)


def _pairwise_min(p: np.ndarray) -> float:
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return float(d.min())


def test_region_sampling_respects_spacing_and_box():
    nodes = NodeSet(np.array([[5.0, 5.0, 5.0]]))
    rng = np.random.default_rng(0)
    s = region_sampling(
        _open_layer(8.0), nodes, np.full(3, 2.0), np.full(3, 9.0), rng,
        d_min=1.2, max_failures=50, max_draws=5000, batch_size=64,
    )  # fmt: skip
    new = nodes.added
    assert s.added == len(new) > 10 and s.failures == 50
    assert _pairwise_min(nodes.positions) >= 1.2
    assert (new >= 2.0).all() and (new[:, 0] <= 8.0).all() and (new <= 9.0).all()


def test_frontier_guided_extends_within_spacing_bounds():
    start = np.array([[1.0, 5.0, 5.0]])
    nodes = NodeSet(start)
    fr = [Frontier(np.array([9.0, 5.0, 5.0]), 1.0, 1.0)]
    s = frontier_guided(
        _open_layer(), nodes, fr, np.random.default_rng(1),
        d_min=1.2, d_max=3.0, k=15, max_failures=30, max_picks=500,
    )  # fmt: skip
    pos = nodes.positions
    assert s.added >= 3 and s.failures == 30
    assert _pairwise_min(pos) >= 1.2
    # Every node was within d_max of an earlier one when added: growth is a chain.
    for i in range(1, len(pos)):
        assert np.linalg.norm(pos[:i] - pos[i], axis=1).min() <= 3.0 + 1e-9
    assert pos[:, 0].max() > 5.0  # it grew towards the frontier


def test_frontier_guided_stops_on_empty_roadmap_and_on_pick_bound():
    fr = [Frontier(np.array([9.0, 5.0, 5.0]), 1.0, 1.0)]
    kw = dict(d_min=1.2, d_max=3.0, k=15, max_failures=10, max_picks=7)
    empty = frontier_guided(
        _open_layer(), NodeSet(np.zeros((0, 3))), fr, np.random.default_rng(0), **kw
    )
    assert empty.attempts == 0
    walled = frontier_guided(
        _open_layer(1.1), NodeSet(np.array([[1.0, 5.0, 5.0]])), fr, np.random.default_rng(0), **kw
    )
    assert walled.added == 0 and walled.attempts == 7


def test_planar_layer_keeps_height():
    layer = Layer(
        "ugv",
        np.array([0.0, 0.0, 0.4]),
        np.array([10.0, 10.0, 0.4]),
        lambda p: np.ones(len(p), bool),
    )
    nodes = NodeSet(np.array([[5.0, 5.0, 0.4]]))
    fr = [Frontier(np.array([9.0, 9.0, 2.0]), 1.0, 1.0)]
    frontier_guided(
        layer,
        nodes,
        fr,
        np.random.default_rng(0),
        d_min=1.2,
        d_max=3.0,
        k=5,
        max_failures=10,
        max_picks=50,
    )
    region_sampling(
        layer,
        nodes,
        layer.lo,
        layer.hi,
        np.random.default_rng(0),
        d_min=1.2,
        max_failures=10,
        max_draws=500,
        batch_size=32,
    )
    assert len(nodes) > 3 and np.allclose(nodes.positions[:, 2], 0.4)


def test_change_index_is_conservative():
    rng = np.random.default_rng(4)
    mask = np.zeros((40, 30, 20), bool)
    mask[tuple(rng.integers(0, 20, size=(3, 6)))] = True
    idx = ChangeIndex(mask, np.array([-1.0, -1.0, 0.0]), 0.1)
    pts = rng.uniform([-1, -1, 0], [3, 2, 2], size=(300, 3))
    centres = np.argwhere(mask) * 0.1 + np.array([-1.0, -1.0, 0.0]) + 0.05
    exact = (np.abs(pts[:, None] - centres[None]) <= 0.3).all(axis=2).any(axis=1)
    near = idx.near(pts, 0.3)
    assert exact.any() and (near | ~exact).all()  # never misses a changed voxel
    assert not ChangeIndex(np.zeros((5, 5, 5), bool), np.zeros(3), 0.1).near(pts, 1.0).any()


def test_ring_offsets_are_ordered():
    rings = ring_offsets(0.6, 0.2)
    radii = [np.linalg.norm(r, axis=1) for r in rings]
    assert radii[0].tolist() == [0.0] and len(rings) == 4
    assert all(np.allclose(r, 0.2 * i) for i, r in enumerate(radii))


@pytest.mark.parametrize(
    "kw", [{"k_connect": 0}, {"batch_size": 0}, {"local_half_xy_m": 0.0}, {"merge_radius_m": -1.0},
           {"max_failures_local": 0}]
)  # fmt: skip
def test_params_reject_bad_values(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        PRMParams(**kw)
