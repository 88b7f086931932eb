"""OPInstance: validation on construction, immutability, constructors, roadmap closure."""

from __future__ import annotations

import dataclasses
import math
import pickle

import networkx as nx
import numpy as np
import pytest

from eace_opt.errors import InfeasibleInstanceError, InvalidInstanceError
from eace_opt.instance import OPInstance, euclidean_matrix


def test_from_coords_builds_real_euclidean_distances() -> None:
    inst = OPInstance.from_coords([[0, 0], [3, 4], [1, 1]], [0, 2, 3], start=0, end=1, budget=9)
    assert inst.dist[0, 1] == 5 and inst.dist[0, 2] == pytest.approx(math.sqrt(2))
    assert np.array_equal(inst.dist, inst.dist.T)
    assert inst.num_nodes == 3 and not inst.is_tour
    assert np.array_equal(euclidean_matrix(inst.coords), inst.dist)


def test_default_end_is_the_start(square_tour: OPInstance) -> None:
    assert square_tour.is_tour and square_tour.end == square_tour.start == 0


def test_frozen_and_read_only(square_tour: OPInstance) -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        square_tour.budget = 5  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        square_tour.rewards[0] = 3
    with pytest.raises(ValueError, match="read-only"):
        square_tour.dist[0, 1] = 3


def test_input_arrays_are_copied() -> None:
    r = np.array([0.0, 1.0])
    inst = OPInstance.from_matrix([[0, 1], [1, 0]], r, budget=2)
    r[1] = 99
    assert inst.rewards[1] == 1


def test_a_writable_matrix_is_copied_and_a_read_only_owned_one_is_taken() -> None:
    d = np.array([[0.0, 1.0], [1.0, 0.0]])
    inst = OPInstance.from_matrix(d, [0.0, 1.0], budget=2)
    assert inst.dist is not d
    d[0, 1] = 7
    assert inst.dist[0, 1] == 1
    frozen = np.array([[0.0, 1.0], [1.0, 0.0]])
    frozen.setflags(write=False)
    assert OPInstance.from_matrix(frozen, [0.0, 1.0], budget=2).dist is frozen
    view = np.array([[0.0, 1.0, 5.0], [1.0, 0.0, 5.0]])[:, :2]
    view.setflags(write=False)
    assert OPInstance.from_matrix(view, [0.0, 1.0], budget=2).dist is not view


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, -1.0])
def test_a_matrix_entry_that_is_not_a_distance_is_named(bad: float) -> None:
    d = np.zeros((3, 3))
    d[2, 1] = bad
    with pytest.raises(InvalidInstanceError, match=r"d\(2, 1\)"):
        OPInstance.from_matrix(d, [0.0, 1.0, 1.0], budget=2)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"rewards": [[1, 2]]}, "rewards"),
        ({"rewards": []}, "rewards"),
        ({"rewards": [0, -1, 2]}, "rewards"),
        ({"rewards": [0, np.nan, 2]}, "rewards"),
        ({"rewards": [0, np.inf, 2]}, "rewards"),
        ({"rewards": ["a", "b", "c"]}, "rewards"),
        ({"dist": np.zeros((2, 2))}, "dist"),
        ({"dist": -np.ones((3, 3))}, "dist"),
        ({"dist": np.full((3, 3), np.nan)}, "dist"),
        ({"start": 3}, "start"),
        ({"start": -1}, "start"),
        ({"end": 7}, "end"),
        ({"start": 1.0}, "start"),
        ({"start": True}, "start"),
        ({"budget": -1}, "budget"),
        ({"budget": np.nan}, "budget"),
        ({"coords": np.zeros((2, 2))}, "coords"),
        ({"node_ids": (1, 2)}, "node_ids"),
        ({"node_ids": (1, 2, 2)}, "node_ids"),
    ],
)
def test_bad_fields_are_named(kwargs: dict, field: str) -> None:
    base = {
        "rewards": [0, 1, 2],
        "dist": np.ones((3, 3)) - np.eye(3),
        "start": 0,
        "end": 0,
        "budget": 3.0,
    }
    with pytest.raises(InvalidInstanceError) as err:
        OPInstance(**{**base, **kwargs})
    assert err.value.field == field
    assert str(err.value).startswith(f"{field}:")


def test_replace_validates_again(square_tour: OPInstance) -> None:
    assert square_tour.replace(budget=7).budget == 7
    with pytest.raises(InvalidInstanceError, match="budget"):
        square_tour.replace(budget=-2)


def test_fits_tolerance() -> None:
    small = OPInstance.from_matrix([[0, 1], [1, 0]], [0, 1], budget=10)
    assert small.fits(10 + 0.9e-7) and not small.fits(10 + 2e-7)
    big = OPInstance.from_matrix([[0, 1], [1, 0]], [0, 1], budget=1e9)
    assert big.fits(1e9 + 0.9) and not big.fits(1e9 + 1.1)


def test_route_length_and_objective_count_nodes_once(square_tour: OPInstance) -> None:
    assert square_tour.route_length([0, 1, 2, 0]) == pytest.approx(2 + math.sqrt(2))
    assert square_tour.route_objective([0, 1, 2, 0]) == 3
    assert square_tour.route_objective([0, 1, 1, 0]) == 1
    assert square_tour.route_length([0]) == 0 and square_tour.route_objective([]) == 0


def test_trivially_infeasible() -> None:
    inst = OPInstance.from_coords([[0, 0], [5, 0]], [0, 0], start=0, end=1, budget=4.99)
    assert inst.is_trivially_infeasible
    assert not inst.replace(budget=5).is_trivially_infeasible


def test_roadmap_closure(roadmap_instance: OPInstance, roadmap_graph: nx.Graph) -> None:
    inst = roadmap_instance
    assert inst.node_ids[:2] == ("a", "f")
    assert set(inst.node_ids) == {"a", "f", "c", "d", "x"}  # start, end, rewarded nodes
    assert (inst.start, inst.end) == (0, 1)
    ids = inst.node_ids
    assert inst.dist[ids.index("a"), ids.index("x")] == pytest.approx(2.5)
    assert inst.dist[0, 1] == nx.shortest_path_length(roadmap_graph, "a", "f", weight="weight")
    assert inst.rewards[ids.index("x")] == 5
    walk = inst.expand([0, ids.index("x"), 1])
    assert walk[0] == "a" and walk[-1] == "f" and "x" in walk
    assert inst.walk_length(walk) == pytest.approx(inst.route_length([0, ids.index("x"), 1]))
    # the walk a-b-c-x-c-f passes c twice; c's reward counts once
    assert inst.walk_objective(walk) == 4 + 5 + 3


def test_roadmap_excludes_unreachable_rewards(roadmap_graph: nx.Graph) -> None:
    g = roadmap_graph.copy()
    g.add_node("island", reward=50)
    inst = OPInstance.from_roadmap(g, start="a", end="f", budget=5)
    assert "island" not in inst.node_ids


def test_roadmap_rewards_from_a_mapping(roadmap_graph: nx.Graph) -> None:
    inst = OPInstance.from_roadmap(roadmap_graph, {"e": 7.0}, start="a", budget=5)
    assert inst.is_tour and set(inst.node_ids) == {"a", "e"}


def test_roadmap_with_unreachable_end_is_infeasible(roadmap_graph: nx.Graph) -> None:
    g = roadmap_graph.copy()
    g.add_node("island", reward=1)
    with pytest.raises(InfeasibleInstanceError, match="not connected"):
        OPInstance.from_roadmap(g, start="a", end="island", budget=5)


@pytest.mark.parametrize(
    ("change", "field"), [("start", "start"), ("end", "end"), ("weight", "weight")]
)
def test_roadmap_errors(roadmap_graph: nx.Graph, change: str, field: str) -> None:
    g = roadmap_graph.copy()
    start, end = "a", "f"
    if change == "start":
        start = "nowhere"
    elif change == "end":
        end = "nowhere"
    else:
        g.edges["a", "b"]["weight"] = -1.0
    with pytest.raises(InvalidInstanceError) as err:
        OPInstance.from_roadmap(g, start=start, end=end, budget=5)
    assert err.value.field == field


@pytest.mark.parametrize("kind", ["coords", "matrix", "roadmap"])
def test_instances_pickle(
    kind: str, line_path: OPInstance, matrix_path: OPInstance, roadmap_instance: OPInstance
) -> None:
    inst = {"coords": line_path, "matrix": matrix_path, "roadmap": roadmap_instance}[kind]
    back = pickle.loads(pickle.dumps(inst))
    assert (back.name, back.start, back.end, back.budget) == (
        inst.name, inst.start, inst.end, inst.budget
    )  # fmt: skip
    np.testing.assert_array_equal(back.rewards, inst.rewards)
    np.testing.assert_array_equal(back.dist, inst.dist)
    assert (back.coords is None) == (inst.coords is None)
    if inst.coords is not None:
        np.testing.assert_array_equal(back.coords, inst.coords)
    assert back.node_ids == inst.node_ids and dict(back.metadata) == dict(inst.metadata)
    assert not back.dist.flags.writeable
    route = [inst.start, inst.end]
    assert back.expand(route) == inst.expand(route)
    if inst.roadmap is not None:
        assert back.roadmap is not None
        assert set(back.roadmap.graph.edges) == set(inst.roadmap.graph.edges)
        assert back.walk_objective(back.expand(route)) == inst.walk_objective(inst.expand(route))


def test_rewards_whose_sum_overflows_are_rejected() -> None:
    with pytest.raises(InvalidInstanceError, match="sum of rewards overflows") as err:
        OPInstance.from_matrix([[0, 1], [1, 0]], [1e308, 1e308], budget=1)
    assert err.value.field == "rewards"


def test_shortest_paths_on_a_nonmetric_matrix() -> None:
    inst = OPInstance.from_matrix([[0, 3, 1], [3, 0, 1], [1, 1, 0]], [0, 0, 4], end=1, budget=2)
    assert not inst.is_metric
    assert inst.shortest_start_end == 2.0 and inst.dist[0, 1] == 3.0
    assert not inst.is_trivially_infeasible
    assert inst.shortest_path(0, 1) == (0, 2, 1)
    assert inst.base_route() == (0, 2, 1)
    assert inst.shortest.tolist() == [[0, 2, 1], [2, 0, 1], [1, 1, 0]]
    assert inst.to_end.tolist() == [2, 0, 1]
    assert inst.replace(budget=1.5).is_trivially_infeasible


def test_shortest_paths_equal_dist_on_metric_instances() -> None:
    inst = OPInstance.from_coords([[0, 0], [3, 0], [3, 4]], [0, 1, 1], end=2, budget=9)
    assert inst.is_metric
    np.testing.assert_allclose(inst.shortest, inst.dist)
    assert inst.base_route() == (0, 2)


def test_pickle_leaves_out_the_cached_shortest_paths() -> None:
    inst = OPInstance.from_matrix([[0, 3, 1], [3, 0, 1], [1, 1, 0]], [0, 0, 4], end=1, budget=2)
    assert not inst.is_metric
    back = pickle.loads(pickle.dumps(inst))
    assert "_closure" not in back.__dict__
    assert not back.is_metric and not back.shortest.flags.writeable
