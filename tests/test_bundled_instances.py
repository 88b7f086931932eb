"""The bundled instances in ``instances/op``: readable, re-creatable, optima attained."""

from __future__ import annotations

import csv
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from eace_opt.io import read_instance
from eace_opt.result import Status
from eace_opt.solvers.registry import solve
from eace_opt.validation import validate

FOLDER = Path(__file__).parents[1] / "instances" / "op"
ROWS = list(csv.DictReader((FOLDER / "optima.csv").open(encoding="utf-8")))


def _specs() -> dict[str, tuple]:
    spec = importlib.util.spec_from_file_location("make_instances", FOLDER / "make_instances.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return {name + suffix: (module.build, name, kwargs) for name, kwargs, suffix in module.SPECS}


def test_every_instance_has_a_recorded_optimum() -> None:
    files = {p.name for p in FOLDER.iterdir() if p.suffix in (".oplib", ".txt", ".json")}
    assert files == {row["file"] for row in ROWS} == set(_specs())


@pytest.mark.parametrize("row", ROWS, ids=[r["file"] for r in ROWS])
def test_recorded_route_attains_the_optimum(row: dict[str, str]) -> None:
    inst = read_instance(FOLDER / row["file"])
    assert inst.num_nodes == int(row["n_nodes"]) and inst.budget == float(row["budget"])
    route = [int(i) for i in row["route"].split("-")]
    report = validate(inst, route)
    assert report.ok, report.violations
    assert report.objective == float(row["optimum"])
    greedy = solve(inst, "greedy")
    assert validate(inst, greedy).ok and greedy.objective <= float(row["optimum"])


@pytest.mark.parametrize("row", ROWS, ids=[r["file"] for r in ROWS])
def test_the_generator_recreates_the_file(row: dict[str, str]) -> None:
    build, name, kwargs = _specs()[row["file"]]
    made = build(name, kwargs)
    inst = read_instance(FOLDER / row["file"])
    assert np.allclose(made.dist, inst.dist, rtol=0, atol=1e-9)
    assert np.array_equal(made.rewards, inst.rewards) and made.budget == inst.budget


def test_milp_mtz_proves_the_smallest_optimum() -> None:
    row = min(ROWS, key=lambda r: int(r["n_nodes"]))
    inst = read_instance(FOLDER / row["file"])
    res = solve(inst, "milp-mtz", time_limit=120)
    assert res.status is Status.OPTIMAL and res.objective == float(row["optimum"])
