"""Every team validation rule fails on a solution corrupted to break it; a valid one passes."""

from __future__ import annotations

import dataclasses

import pytest

from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.validation import validate

# start 0 at the origin, end 5 at (4, 0); two vehicles of budget 5
COORDS = [[0, 0], [1, 1], [2, 1], [1, -1], [2, -1], [4, 0], [2, 3]]
REWARDS = [0, 3, 4, 5, 6, 0, 50]
TEAM = OPInstance.from_coords(COORDS, REWARDS, start=0, end=5, budget=5.0, vehicles=2)
GOOD = ((0, 1, 2, 5), (0, 3, 4, 5))


def _result(routes, changes=None) -> Result:
    res = Result.from_routes(TEAM, routes, status=Status.FEASIBLE, solver="t", runtime_s=0.0)
    return dataclasses.replace(res, **changes) if changes else res


def test_a_valid_team_solution_passes() -> None:
    report = validate(TEAM, _result(GOOD))
    assert report.ok, report
    assert report.objective == 18.0


@pytest.mark.parametrize(
    ("routes", "changes", "message"),
    [
        ((GOOD[0],), {}, "1 routes for 2 vehicles"),
        ((*GOOD, (0, 5)), {}, "3 routes for 2 vehicles"),
        (((1, 2, 5), GOOD[1]), {}, "route 1 starts at 1"),
        ((GOOD[0], (0, 3, 4)), {}, "route 2 ends at 4"),
        ((GOOD[0], (0, 3, 6, 4, 5)), {}, "route 2: length"),
        ((GOOD[0], (0, 3, 2, 5)), {}, "node 2 is on routes 1 and 2"),
        ((GOOD[0], (0, 3, 4, 3, 5)), {}, "route 2 visits nodes more than once"),
        (GOOD, {"routes": (GOOD[0], (0, 9, 5))}, "out of range"),
        ((GOOD[0], ()), {}, "route 2 is empty"),
        (GOOD, {"objective": 19.0}, "reported objective 19"),
        (GOOD, {"length": 1.0}, "reported length"),
        (GOOD, {"bound": 10.0}, "bound 10 is below the objective 18"),
        (GOOD, {"objective": float("nan")}, "not a finite number"),
        (GOOD, {"status": Status.INFEASIBLE}, "status is infeasible but a route is given"),
        (GOOD, {"status": Status.ERROR}, "solver reported an error"),
    ],
)
def test_each_rule_catches_its_corruption(routes, changes, message: str) -> None:
    report = validate(TEAM, _result(routes, changes))
    assert not report.ok
    assert any(message in v for v in report.violations), report.violations


def test_bare_route_lists_are_checked_too() -> None:
    assert validate(TEAM, [list(r) for r in GOOD]).ok
    assert not validate(TEAM, [list(GOOD[0]), [0, 1, 5]]).ok


def test_an_infeasible_claim_holds_only_when_no_route_fits() -> None:
    far = TEAM.replace(budget=3.0)
    assert validate(far, Result.infeasible(far, solver="t")).ok
    assert not validate(TEAM, Result.infeasible(TEAM, solver="t")).ok


def test_the_team_oracle_on_a_hand_solved_instance() -> None:
    from oracles import brute_force_optimum, brute_force_team_optimum

    # one vehicle takes the upper pair or the lower pair (7 or 11); two take both (18); node 6
    # (reward 50) is out of every budget-5 route
    assert brute_force_optimum(TEAM.replace(vehicles=1)) == 11.0
    assert brute_force_team_optimum(TEAM) == 18.0
    assert brute_force_team_optimum(TEAM.replace(vehicles=3)) == 18.0
    assert brute_force_team_optimum(TEAM.replace(budget=3.0)) is None
    assert brute_force_team_optimum(TEAM.replace(budget=4.0)) == 0.0
