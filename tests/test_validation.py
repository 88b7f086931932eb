"""The validation harness: every violation kind, tours, roadmap walks, infeasible claims."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import assume, given, settings
from oracles import op_instances

from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.validation import validate


def _claim(inst: OPInstance, route: list[int], **changes: object) -> Result:
    res = Result.from_route(inst, route, status=Status.FEASIBLE, solver="t", runtime_s=0)
    return dataclasses.replace(res, **changes)


def test_feasible_route_and_result(line_path: OPInstance) -> None:
    assert validate(line_path, [0, 2, 3, 1]).ok
    report = validate(line_path, _claim(line_path, [0, 2, 3, 1]))
    assert report.ok and report.objective == 12 and "feasible" in str(report)


@pytest.mark.parametrize(
    ("route", "fragment"),
    [
        ([], "route is empty"),
        ([0, 9, 1], "out of range"),
        ([0, -1, 1], "out of range"),
        ([2, 3, 1], "starts at 2"),
        ([0, 2, 3], "ends at 3"),
        ([0, 2, 2, 1], "more than once"),
        ([0, 4, 1], "exceeds the budget"),
    ],
)
def test_route_violations(line_path: OPInstance, route: list[int], fragment: str) -> None:
    report = validate(line_path, route)
    assert not report.ok and any(fragment in v for v in report.violations), report.violations
    assert "infeasible" in str(report)


def test_every_violation_is_reported_at_once(line_path: OPInstance) -> None:
    report = validate(line_path, [2, 4, 2, 3])
    assert len(report.violations) == 4  # start, end, repeated, budget


def test_tours_may_repeat_only_the_depot(square_tour: OPInstance) -> None:
    assert validate(square_tour, [0, 1, 4, 0]).ok
    assert validate(square_tour, [0]).ok and validate(square_tour, [0, 0]).ok
    for route in ([0, 1, 0, 4, 0], [0, 1, 1, 0]):
        report = validate(square_tour, route)
        assert any("more than once" in v for v in report.violations), route


def test_budget_tolerance() -> None:
    inst = OPInstance.from_matrix([[0, 1], [1, 0]], [0, 1], start=0, end=1, budget=1 - 0.5e-7)
    assert validate(inst, [0, 1]).ok
    assert not validate(inst.replace(budget=1 - 2e-7), [0, 1]).ok


def test_false_claims(line_path: OPInstance) -> None:
    route = [0, 2, 3, 1]
    for changes, fragment in (
        ({"objective": 13.0}, "reported objective"),
        ({"length": 1.0}, "reported length"),
        ({"bound": 5.0}, "bound 5 is below"),
    ):
        report = validate(line_path, _claim(line_path, route, **changes))
        assert [v for v in report.violations if fragment in v], (changes, report.violations)


def test_infeasible_claims(line_path: OPInstance) -> None:
    tight = line_path.replace(budget=3.0)
    assert validate(tight, Result.infeasible(tight, solver="t")).ok
    wrong = validate(line_path, Result.infeasible(line_path, solver="t"))
    assert any("fits the budget" in v for v in wrong.violations)
    with_route = dataclasses.replace(Result.infeasible(tight, solver="t"), route=(0, 1))
    assert any("a route is given" in v for v in validate(tight, with_route).violations)


def test_infeasible_claim_uses_the_shortest_path() -> None:
    inst = OPInstance.from_matrix([[0, 3, 1], [3, 0, 1], [1, 1, 0]], [0, 0, 4], end=1, budget=2)
    report = validate(inst, Result.infeasible(inst, solver="t"))
    assert any("shortest start->end path (2) fits" in v for v in report.violations)
    assert validate(inst.replace(budget=1.5), Result.infeasible(inst, solver="t")).ok


@pytest.mark.parametrize("key", ["objective", "bound", "length"])
@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_non_finite_claims_are_rejected(line_path: OPInstance, key: str, value: float) -> None:
    report = validate(line_path, _claim(line_path, [0, 2, 3, 1], **{key: value}))
    assert any(f"reported {key} {value} is not a finite number" in v for v in report.violations)


def test_error_status_is_a_violation(line_path: OPInstance) -> None:
    res = Result((), 0.0, Status.ERROR, "t", 0.0, stats={"message": "boom"})
    assert not validate(line_path, res).ok


def test_roadmap_walks(roadmap_instance: OPInstance) -> None:
    inst = roadmap_instance
    x, c = inst.node_ids.index("x"), inst.node_ids.index("c")
    res = Result.from_route(inst, [0, x, 1], status="feasible", solver="t", runtime_s=0)
    report = validate(inst, res)
    # the expanded walk passes c twice (a-b-c-x-c-f): allowed, c's reward counted once
    assert report.ok and list(res.walk).count("c") == 2
    assert report.objective == 12
    assert validate(inst, [0, c, x, 1]).ok


@pytest.mark.parametrize(
    ("walk", "fragment"),
    [
        (("a", "c", "x", "c", "f"), "not a roadmap edge"),
        (("a", "b", "zz", "f"), "not in the roadmap"),
        (("b", "c", "x", "c", "f"), "walk starts at 'b'"),
        (("a", "b", "c", "x"), "walk ends at 'x'"),
        (("a", "b", "c", "f"), "does not pass route nodes"),
        ((), "walk is empty"),
    ],
)
def test_bad_roadmap_walks(roadmap_instance: OPInstance, walk: tuple, fragment: str) -> None:
    inst = roadmap_instance
    x = inst.node_ids.index("x")
    res = Result.from_route(inst, [0, x, 1], status="feasible", solver="t", runtime_s=0)
    report = validate(inst, dataclasses.replace(res, walk=walk))
    assert any(fragment in v for v in report.violations), report.violations


def test_roadmap_walk_over_budget(roadmap_instance: OPInstance) -> None:
    inst = roadmap_instance.replace(budget=3.0)
    x = inst.node_ids.index("x")
    report = validate(inst, [0, x, 1])
    assert any("exceeds the budget" in v for v in report.violations)


def _corrupt(inst: OPInstance, res: Result, rule: str) -> Result:
    """``res`` with one claim made false; ``rule`` names the validation rule it breaks."""
    s, t, k = (
        inst.start,
        inst.end,
        next(v for v in range(inst.num_nodes) if v not in (inst.start, inst.end)),
    )
    routes = {
        "start": (k, t),
        "end": (s, k),
        "repeat": (s, k, k, t),
        "range": (s, inst.num_nodes, t),
    }
    if rule in routes:
        return dataclasses.replace(res, route=routes[rule])
    changes = {
        "objective": {"objective": res.objective + 1.0},
        "length": {"length": res.length + 1e-3},
        "bound": {"bound": res.objective - 1.0},
        "infeasible": {"status": Status.INFEASIBLE},
        "error": {"status": Status.ERROR},
    }[rule]
    return dataclasses.replace(res, **changes)


FRAGMENTS = {
    "start": "route starts at",
    "end": "route ends at",
    "repeat": "more than once",
    "range": "out of range",
    "objective": "reported objective",
    "length": "reported length",
    "bound": "is below the objective",
    "infeasible": "a route is given",
    "error": "solver reported an error",
}


@pytest.mark.parametrize("rule", sorted(FRAGMENTS))
@settings(max_examples=8, deadline=None)
@given(inst=op_instances(max_n=7, min_n=3))
def test_each_corruption_of_a_valid_result_is_rejected(rule: str, inst: OPInstance) -> None:
    res = _claim(inst, [inst.start, inst.end])
    assert validate(inst, res).ok
    report = validate(inst, _corrupt(inst, res, rule))
    assert any(FRAGMENTS[rule] in v for v in report.violations), (rule, report.violations)


@settings(max_examples=8, deadline=None)
@given(inst=op_instances(max_n=7, min_n=3))
def test_a_route_over_the_budget_is_rejected(inst: OPInstance) -> None:
    inner = [k for k in range(inst.num_nodes) if k not in (inst.start, inst.end)]
    route = [inst.start, *inner, inst.end]
    tight = inst.replace(budget=0.5 * inst.route_length(route))
    assume(not tight.fits(tight.route_length(route)))
    report = validate(tight, _claim(tight, route))
    assert any("exceeds the budget" in v for v in report.violations), report.violations
