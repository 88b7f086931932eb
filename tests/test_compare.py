"""The comparison harness: validated runs, gaps to references and bounds, CSV/JSON outputs."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from eace_opt.compare import Reference, Task, compare, load_reference_csv, reference_for, run_task
from eace_opt.errors import InstanceFormatError
from eace_opt.instance import OPInstance


@pytest.fixture
def instances() -> list[OPInstance]:
    rng = np.random.default_rng(3)
    out = []
    for k, end in enumerate((0, 1)):
        pts = rng.uniform(0, 10, size=(8, 2))
        rewards = rng.integers(1, 9, size=8).astype(float)
        rewards[[0, end]] = 0
        out.append(
            OPInstance.from_coords(pts, rewards, start=0, end=end, budget=20.0, name=f"r{k}")
        )
    return out


def test_compare_exact_and_heuristic(instances: list[OPInstance]) -> None:
    seen = []
    refs = [Reference(1e9, False, "x"), None]
    result = compare(
        instances,
        ["milp-mtz", "grasp", "greedy"],
        time_limit=30,
        seeds=3,
        references=refs,
        options={"grasp": {"iterations": 20}},
        progress=seen.append,
    )
    assert len(seen) == len(result.records) == 2 * (1 + 3 + 3)
    assert all(r.valid for r in result.records)
    for summary in result.instances:
        exact = summary.solvers["milp-mtz"]
        assert exact.runs == 1 and exact.optimal
        assert summary.bound == pytest.approx(exact.median)
        assert summary.bound_source == "milp-mtz"
        assert exact.gap_bound == pytest.approx(0.0)
        grasp = summary.solvers["grasp"]
        assert grasp.runs == 3 and grasp.best <= summary.bound + 1e-9
        assert grasp.gap_bound >= -1e-9
        assert summary.solvers["greedy"].median <= summary.bound + 1e-9
    first, second = result.instances
    assert first.best_known == 1e9 and first.solvers["grasp"].gap_best_known > 99
    assert second.best_known is None and second.solvers["grasp"].gap_best_known is None
    totals = result.solver_totals()
    assert totals["milp-mtz"]["optimal"] == 2 and totals["grasp"]["invalid_runs"] == 0


def test_outputs(instances: list[OPInstance], tmp_path: Path) -> None:
    result = compare(instances, ["greedy", "grasp"], seeds=2, options={"grasp": {"iterations": 5}})
    rows = list(csv.DictReader(result.write_csv(tmp_path / "c.csv").open()))
    assert len(rows) == 4 and {r["solver"] for r in rows} == {"greedy", "grasp"}
    data = json.loads(result.write_json(tmp_path / "c.json").read_text())
    assert data["solvers"] == ["greedy", "grasp"] and len(data["runs"]) == 2 * (2 + 2)
    assert data["instances"][0]["solvers"]["grasp"]["runs"] == 2


def test_run_task_rejects_other_instances() -> None:
    with pytest.raises(Exception, match="OP instances"):
        run_task(Task(0, "not an instance", "grasp", 0, None))  # type: ignore[arg-type]


def test_bad_seeds(instances: list[OPInstance]) -> None:
    with pytest.raises(ValueError, match="seeds"):
        compare(instances, ["greedy"], seeds=0)


def test_reference_csv(tmp_path: Path, instances: list[OPInstance]) -> None:
    ref = tmp_path / "ref.csv"
    ref.write_text("instance,best_known,proven_optimal\nr0,42,true\nother.txt,7,false\n")
    table = load_reference_csv(ref)
    assert table["r0"] == Reference(42.0, True, "ref.csv")
    assert reference_for(None, instances[0], table, None, {}).value == 42
    assert reference_for(Path("x/other.txt"), instances[1], table, None, {}).value == 7
    assert reference_for(Path("x/none.txt"), instances[1], table, None, {}) is None
    bad = tmp_path / "bad.csv"
    bad.write_text("instance,best_known\nr0,lots\n")
    with pytest.raises(InstanceFormatError, match=r"bad\.csv:2"):
        load_reference_csv(bad)
    cols = tmp_path / "cols.csv"
    cols.write_text("name,value\nr0,1\n")
    with pytest.raises(InstanceFormatError, match="columns"):
        load_reference_csv(cols)
    with pytest.raises(InstanceFormatError):
        load_reference_csv(tmp_path / "missing.csv")


def test_lp_bound_without_exact_solver(instances: list[OPInstance]) -> None:
    result = compare(instances[:1], ["grasp"], options={"grasp": {"iterations": 10}})
    summary = result.instances[0]
    assert summary.bound_source == "lp_bound"
    assert summary.bound >= summary.solvers["grasp"].best - 1e-6
    assert summary.solvers["grasp"].gap_bound >= -1e-6
    plain = compare(instances[:1], ["greedy"], lp_bounds=False)
    assert (
        plain.instances[0].bound is None and plain.instances[0].solvers["greedy"].gap_bound is None
    )
