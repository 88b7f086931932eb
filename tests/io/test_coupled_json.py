"""Coupled JSON: round trips, no silent overwrite, errors that name the field."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.generate import generate_coupled
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.errors import InstanceFormatError
from eace_opt.io.coupled_json import (
    OutputExistsError,
    coupled_from_dict,
    coupled_to_dict,
    read_coupled_json,
    write_coupled_json,
)

DATA = Path(__file__).parents[1] / "data" / "coupled"


def _same(a: CoupledInstance, b: CoupledInstance) -> None:
    assert coupled_to_dict(a) == coupled_to_dict(b)
    for ga, gb in ((a.uav_graph, b.uav_graph), (a.ugv_graph, b.ugv_graph)):
        assert set(ga.nodes) == set(gb.nodes)
        for u in ga.nodes:
            np.testing.assert_array_equal(ga.nodes[u]["pos"], gb.nodes[u]["pos"])


def test_hand_made_file_reads() -> None:
    inst = read_coupled_json(DATA / "line.json")
    assert inst.release == ("g0", "a0") and inst.candidates == ("a4", "a10", "a18")
    assert inst.uav_budget_m == pytest.approx(30.0)
    assert "u13" not in inst.projection
    assert inst.uav_graph.edges["a0", "a4"]["length"] == 4.0


@pytest.mark.parametrize("seed", [0, 1])
def test_generated_instance_round_trips(tmp_path: Path, seed: int) -> None:
    inst = generate_coupled(30, seed=seed)
    path = write_coupled_json(inst, tmp_path / "c.json")
    back = read_coupled_json(path)
    _same(inst, back)
    a = solve_coupled(inst, solver="greedy")
    b = solve_coupled(back, solver="greedy")
    assert (a.objective, a.collect, a.uav_walk, a.ugv_walk) == (
        b.objective,
        b.collect,
        b.uav_walk,
        b.ugv_walk,
    )


def test_integer_ids_and_extra_attributes_survive(tmp_path: Path) -> None:
    inst = generate_coupled(12, seed=2)
    inst.uav_graph.nodes[0]["best_yaw"] = 1.25
    back = read_coupled_json(write_coupled_json(inst, tmp_path / "c.json"))
    assert all(isinstance(u, int) for u in back.uav_graph.nodes)
    assert back.uav_graph.nodes[0]["best_yaw"] == 1.25


def test_never_overwrites_without_force(tmp_path: Path) -> None:
    inst = read_coupled_json(DATA / "line.json")
    path = tmp_path / "c.json"
    path.write_text("keep")
    with pytest.raises(OutputExistsError):
        write_coupled_json(inst, path)
    assert path.read_text() == "keep"
    write_coupled_json(inst, path, force=True)
    assert json.loads(path.read_text())["format"] == "eace-coupled"


def _broken(change) -> dict:
    d = json.loads((DATA / "line.json").read_text())
    change(d)
    return d


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda d: d.update(version=2), "version"),
        (lambda d: d.update(format="eace-op"), "format"),
        (lambda d: d.pop("release"), "release"),
        (lambda d: d["params"].update(v_uav="fast"), "params.v_uav"),
        (lambda d: d["params"].update(speed=1.0), "params.speed"),
        (lambda d: d["uav"]["nodes"][1].update(reward=-1), "uav.nodes[1].reward"),
        (lambda d: d["uav"]["nodes"][1].update(pos=[1, 2]), "uav.nodes[1].pos"),
        (lambda d: d["ugv"]["edges"].append(["g0", "zz", 1.0]), "ugv.edges[4]"),
        (lambda d: d["ugv"]["edges"][0].__setitem__(2, -3.0), "ugv.edges[0][2]"),
        (lambda d: d["projection"].append(["a4", "g10"]), "projection[4][0]"),
        (lambda d: d["release"].update(air="a4"), "release"),
        (lambda d: d.update(candidates=["u13"]), "candidates"),
    ],
)
def test_errors_name_the_field(change, field: str) -> None:
    with pytest.raises(InstanceFormatError, match=re.escape(field)):
        coupled_from_dict(_broken(change), path="x.json")


def test_bad_json_names_file_and_line(tmp_path: Path) -> None:
    p = tmp_path / "bad.json"
    p.write_text('{\n  "format": "eace-coupled",\n  oops\n}\n')
    with pytest.raises(InstanceFormatError, match=r"bad.json:3"):
        read_coupled_json(p)


def test_read_instance_delegates_for_coupled_files() -> None:
    io = pytest.importorskip("eace_opt.io")
    if not hasattr(io, "read_instance"):
        pytest.skip("eace_opt.io.read_instance is not available")
    inst = io.read_instance(DATA / "line.json")
    assert isinstance(inst, CoupledInstance) and inst.name == "line"
