"""The coupled instance generator: seeded, layered, obstacle-aware."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from eace_opt.boxes import Box, segments_hit_boxes
from eace_opt.coupled import solve_coupled
from eace_opt.coupled.generate import LENGTH_DECIMALS, generate_coupled
from eace_opt.errors import InvalidInstanceError
from eace_opt.io.coupled_json import coupled_to_dict, read_coupled_json


def test_same_seed_same_instance_other_seed_differs() -> None:
    a, b, c = (generate_coupled(40, seed=s) for s in (3, 3, 4))
    assert coupled_to_dict(a) == coupled_to_dict(b)
    assert coupled_to_dict(a) != coupled_to_dict(c)


@pytest.mark.parametrize("n", [10, 60])
def test_layers_projection_and_edges(n: int) -> None:
    inst = generate_coupled(n, seed=1, n_ground=n + 5)
    assert inst.uav_graph.number_of_nodes() == n
    assert inst.ugv_graph.number_of_nodes() == n + 5
    boxes = [Box(tuple(b["lo"]), tuple(b["hi"])) for b in inst.metadata["obstacles"]]
    for a, g in inst.projection.items():
        pa, pg = inst.uav_graph.nodes[a]["pos"], inst.ugv_graph.nodes[g]["pos"]
        np.testing.assert_allclose(pa[:2], pg[:2])
        assert 1.0 <= pa[2] <= 3.4 and pg[2] == 0.0
    for graph, z in ((inst.uav_graph, None), (inst.ugv_graph, 0.05)):
        for u, v, d in graph.edges(data=True):
            pu, pv = graph.nodes[u]["pos"].copy(), graph.nodes[v]["pos"].copy()
            assert d["length"] == pytest.approx(np.linalg.norm(pu - pv))
            assert d["length"] <= 3.0 + 1e-9
            if z is not None:
                pu[2] = pv[2] = z
            assert not segments_hit_boxes(pu[None], pv[None], boxes)[0]
    assert inst.release == (n, 0)
    assert inst.uav_reward(0) == 0 and inst.ugv_reward(n) == 0


def test_no_reward_means_fallback_that_stays() -> None:
    inst = generate_coupled(20, seed=0, reward_fraction=0.0)
    assert inst.candidates == ()
    res = solve_coupled(inst, solver="greedy")
    assert res.fallback and res.ugv_walk == (inst.release[0],)


def test_segment_box_test() -> None:
    box = [Box((1.0, -1.0, 0.0), (2.0, 1.0, 1.0))]
    a = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.5], [0.0, 2.0, 0.5], [1.5, 0.0, 0.5]])
    b = np.array([[3.0, 0.0, 0.5], [3.0, 0.0, 1.5], [3.0, 2.0, 0.5], [1.5, 0.0, 0.6]])
    assert segments_hit_boxes(a, b, box).tolist() == [True, False, False, True]


def test_bad_parameters_name_the_field() -> None:
    with pytest.raises(InvalidInstanceError, match="n_air"):
        generate_coupled(0)
    with pytest.raises(InvalidInstanceError, match="reward_fraction"):
        generate_coupled(10, reward_fraction=1.5)
    with pytest.raises(InvalidInstanceError, match="spacing_m"):
        generate_coupled(50, area_per_node_m2=0.01, spacing_m=2.0)


def test_segment_box_test_agrees_with_dense_sampling() -> None:
    rng = np.random.default_rng(7)
    box = [Box((0.4, 0.4, 0.4), (0.6, 0.7, 0.8))]
    a, b = rng.random((300, 3)), rng.random((300, 3))
    b[:50, 2] = a[:50, 2]  # some segments parallel to a face
    t = np.linspace(0.0, 1.0, 2001)[None, :, None]
    pts = a[:, None, :] + t * (b - a)[:, None, :]
    sampled = np.all((pts >= 0.4) & (pts <= np.array([0.6, 0.7, 0.8])), axis=2).any(axis=1)
    exact = segments_hit_boxes(a, b, box)
    assert np.all(exact[sampled])
    assert (exact & ~sampled).sum() <= 3  # only grazing segments the sampling misses
    assert 0 < sampled.sum() < 300


INSTANCES = Path(__file__).parents[2] / "instances" / "coupled"


def _optima() -> list[dict[str, str]]:
    path = INSTANCES / "optima.csv"
    if not path.exists():
        pytest.skip("instances/coupled/optima.csv is not present")
    return list(csv.DictReader(path.open()))


def _differences(a: object, b: object, where: str = "") -> list[str]:
    """Where two JSON-like values differ, floats compared to within ``TOLERANCE``."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{where}: keys {sorted(a)} != {sorted(b)}"]
        return [d for k in a for d in _differences(a[k], b[k], f"{where}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: {len(a)} != {len(b)} items"]
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            for d in _differences(x, y, f"{where}[{i}]")
        ]
    if isinstance(a, float) or isinstance(b, float):
        ok = isinstance(a, int | float) and isinstance(b, int | float)
        return [] if ok and abs(a - b) <= TOLERANCE else [f"{where}: {a!r} != {b!r}"]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


TOLERANCE = 10.0 ** -(LENGTH_DECIMALS - 1)
"""Saved and re-made instances agree to 10 nm: the lengths are rounded to 1 nm, and a norm that
differs in its last bit can round the other way."""


def test_saved_instances_are_reproducible() -> None:
    for row in _optima():
        if int(row["n_air"]) > 100:
            continue
        saved = read_coupled_json(INSTANCES / row["instance_file"])
        again = generate_coupled(int(row["n_air"]), seed=int(row["seed"]))
        assert _differences(coupled_to_dict(saved), coupled_to_dict(again)) == [], row["name"]


def test_the_comparison_sees_a_changed_length() -> None:
    inst = coupled_to_dict(generate_coupled(10, seed=0))
    moved = coupled_to_dict(generate_coupled(10, seed=0))
    moved["uav"]["edges"][0][2] += 1e-6
    assert _differences(inst, inst) == []
    assert _differences(inst, moved) != []


def test_small_saved_instances_resolve_to_their_recorded_optimum() -> None:
    for row in _optima():
        if int(row["n_air"]) > 20 or row["status"] != "optimal":
            continue
        inst = read_coupled_json(INSTANCES / row["instance_file"])
        res = solve_coupled(inst, coupling="joint")
        assert res.objective == pytest.approx(float(row["optimum"])), row["name"]
