"""The eace JSON instance format: the three kinds and exact round trips."""

from __future__ import annotations

import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from eace_opt.errors import OutputExistsError
from eace_opt.instance import OPInstance
from eace_opt.io import (
    instance_from_dict,
    instance_to_dict,
    read_instance,
    read_oplib,
    write_instance,
)
from eace_opt.validation import validate


def test_coordinates_kind(io_data: Path) -> None:
    inst = read_instance(io_data / "tiny_coords.json")
    assert inst.name == "tinyj" and (inst.start, inst.end) == (0, 1)
    assert inst.dist[0, 2] == pytest.approx(np.sqrt(2))
    assert inst.metadata["distance"] == "euclidean"


def test_matrix_kind(io_data: Path) -> None:
    inst = read_instance(io_data / "tiny_matrix.json")
    assert inst.dist.tolist() == [[0, 2, 3], [2, 0, 4], [3, 4, 0]]
    assert inst.end == 2 and inst.coords is None


def test_roadmap_kind_expands_walks(io_data: Path) -> None:
    inst = read_instance(io_data / "tiny_roadmap.json")
    assert inst.roadmap is not None
    assert inst.node_ids[:2] == (0, "b")
    # closure distance 0 -> b: 0-1-b (3.5) vs 0-3-b (3.5); 0 -> 4 is 0-1-4 (2.0)
    assert inst.dist[0, 1] == pytest.approx(3.5)
    k4 = inst.node_ids.index(4)
    assert inst.dist[0, k4] == pytest.approx(2.0)


def test_tsplib_distance_in_json(tmp_path: Path) -> None:
    d = {
        "format": "eace-op",
        "version": 1,
        "kind": "coordinates",
        "distance": "EUC_2D",
        "coords": [[0, 0], [2.5, 0], [0, 1.4]],
        "rewards": [1, 2, 3],
        "start": 0,
        "budget": 6,
    }
    inst = instance_from_dict(d)
    assert inst.is_tour and inst.dist[0, 1] == 3 and inst.dist[0, 2] == 1


@pytest.mark.parametrize("fixture", ["square_tour", "line_path", "matrix_path", "roadmap_instance"])
def test_round_trip(tmp_path: Path, request: pytest.FixtureRequest, fixture: str) -> None:
    inst: OPInstance = request.getfixturevalue(fixture)
    p = write_instance(inst, tmp_path / "x.json")
    back = read_instance(p)
    assert np.allclose(back.dist, inst.dist, rtol=0, atol=1e-12)
    assert np.array_equal(back.rewards, inst.rewards)
    assert (back.start, back.end, back.budget, back.name) == (
        inst.start,
        inst.end,
        inst.budget,
        inst.name,
    )
    assert back.node_ids == inst.node_ids
    assert (back.roadmap is None) == (inst.roadmap is None)


def test_roadmap_round_trip_keeps_the_graph(tmp_path: Path, roadmap_instance: OPInstance) -> None:
    write_instance(roadmap_instance, tmp_path / "r.json")
    back = read_instance(tmp_path / "r.json")
    g0, g1 = roadmap_instance.roadmap.graph, back.roadmap.graph
    assert set(g0.nodes) == set(g1.nodes)
    assert {frozenset(e) for e in g0.edges} == {frozenset(e) for e in g1.edges}
    route = [0, back.node_ids.index("c"), 1]
    assert validate(back, route).ok


def test_oplib_instance_survives_json(tmp_path: Path, io_data: Path) -> None:
    inst = read_oplib(io_data / "tiny_geo.oplib")
    d = instance_to_dict(inst)
    assert d["kind"] == "coordinates" and d["distance"] == "GEO"
    back = instance_from_dict(json.loads(json.dumps(d)))
    assert np.array_equal(back.dist, inst.dist) and back.node_ids == inst.node_ids


def test_writer_refuses_to_overwrite(tmp_path: Path, square_tour: OPInstance) -> None:
    write_instance(square_tour, tmp_path / "s.json")
    with pytest.raises(OutputExistsError):
        write_instance(square_tour, tmp_path / "s.json")
    write_instance(square_tour, tmp_path / "s.json", force=True)


def test_roadmap_with_unsupported_ids_is_refused(tmp_path: Path) -> None:
    g = nx.Graph()
    g.add_edge((0, 0), (0, 1), weight=1.0)
    g.nodes[(0, 1)]["reward"] = 1.0
    inst = OPInstance.from_roadmap(g, start=(0, 0), budget=3)
    with pytest.raises(ValueError, match="neither an int nor a str"):
        write_instance(inst, tmp_path / "g.json")
