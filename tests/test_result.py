"""Result and Status: recounted objectives, gaps, the infeasible answer, serialisation."""

from __future__ import annotations

import json
import math

import pytest

from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status, relative_gap


def test_from_route_recounts(square_tour: OPInstance) -> None:
    res = Result.from_route(
        square_tour, [0, 1, 2, 0], status=Status.FEASIBLE, solver="x", runtime_s=0.5
    )
    assert res.objective == 3 and res.length == pytest.approx(2 + math.sqrt(2))
    assert res.walk is None and res.gap is None and res.is_feasible


def test_bound_and_gap(square_tour: OPInstance) -> None:
    res = Result.from_route(
        square_tour, [0, 1, 2, 0], status="time_limit", solver="x", runtime_s=1, bound=4
    )
    assert res.status is Status.TIME_LIMIT and res.gap == pytest.approx(0.25)
    low = Result.from_route(
        square_tour, [0, 1, 2, 0], status="optimal", solver="x", runtime_s=1, bound=2
    )
    assert low.bound == 3 and low.gap == 0


def test_relative_gap_edge_cases() -> None:
    assert relative_gap(0, 0) == 0
    assert relative_gap(1, 0) is None
    assert relative_gap(None, 3) is None and relative_gap(3, None) is None
    assert relative_gap(3, math.inf) is None
    assert relative_gap(5, 4) == 0


def test_roadmap_result_carries_the_walk(roadmap_instance: OPInstance) -> None:
    x = roadmap_instance.node_ids.index("x")
    res = Result.from_route(roadmap_instance, [0, x, 1], status="feasible", solver="x", runtime_s=0)
    assert res.walk is not None and res.walk[0] == "a" and res.walk[-1] == "f"
    assert res.objective == roadmap_instance.walk_objective(res.walk)


def test_infeasible_result(line_path: OPInstance) -> None:
    inst = line_path.replace(budget=1.0)
    res = Result.infeasible(inst, solver="x")
    assert res.status is Status.INFEASIBLE and res.route == () and not res.is_feasible
    assert res.gap is None and "exceeds the budget" in res.stats["message"]
    assert "message" in res.summary()


def test_summary_and_dict(square_tour: OPInstance) -> None:
    res = Result.from_route(
        square_tour,
        [0, 4, 0],
        status="optimal",
        solver="milp",
        runtime_s=0.25,
        bound=4,
        stats={"nodes": 3},
    )
    text = res.summary()
    for part in ("milp", "optimal", "objective 4", "0 4 0"):
        assert part in text
    d = json.loads(json.dumps(res.to_dict()))
    assert d["status"] == "optimal" and d["route"] == [0, 4, 0] and d["stats"]["nodes"] == 3
    assert str(Status.OPTIMAL) == "optimal"


def test_status_values() -> None:
    assert {s.value for s in Status} == {"optimal", "feasible", "time_limit", "infeasible", "error"}
    with pytest.raises(ValueError):
        Status("done")
