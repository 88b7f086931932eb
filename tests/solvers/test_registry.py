"""The registry checks every request before solving and raises the package's typed errors."""

from __future__ import annotations

from typing import Any

import pytest

from eace_opt.errors import EaceError, InvalidParameterError, UnknownSolverError
from eace_opt.instance import OPInstance
from eace_opt.solvers.grasp import MaxIterations
from eace_opt.solvers.registry import available_solvers, check_arguments, solve

INST = OPInstance.from_coords([[0, 0], [1, 0], [1, 1], [0, 1]], [0, 3, 4, 5], budget=4)


def test_unknown_solver_is_an_eace_error_and_a_key_error() -> None:
    with pytest.raises(UnknownSolverError, match="unknown solver 'nope'; known: ") as info:
        solve(INST, "nope")
    assert isinstance(info.value, EaceError) and isinstance(info.value, KeyError)
    assert str(info.value).startswith("unknown solver")


@pytest.mark.parametrize("solver", sorted(available_solvers()))
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"time_limit": -1}, "time_limit"),
        ({"time_limit": float("nan")}, "time_limit"),
        ({"time_limit": float("inf")}, "time_limit"),
        ({"time_limit": "1"}, "time_limit"),
        ({"seed": -1}, "seed"),
        ({"seed": "x"}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"iteratons": 5}, "iteratons"),
    ],
)
def test_bad_time_limit_seed_or_option_is_refused(
    solver: str, kwargs: dict[str, Any], field: str
) -> None:
    with pytest.raises(InvalidParameterError) as info:
        solve(INST, solver, **kwargs)
    assert info.value.field == field


@pytest.mark.parametrize(
    ("solver", "options", "match"),
    [
        ("grasp", {"iterations": -5}, "iterations"),
        ("grasp", {"iterations": "abc"}, "iterations"),
        ("grasp", {"alpha": 2}, "alpha"),
        ("grasp", {"stop": "xyz"}, "stop"),
        ("grasp", {"relink": "false"}, "relink"),
        ("grasp", {"construction": "best"}, "construction"),
        ("milp-gsec", {"mip_rel_gap": -1}, "mip_rel_gap"),
        ("milp-gsec", {"max_cuts": 0}, "max_cuts"),
        ("milp-mtz", {"warm_start": "magic"}, "warm_start"),
        ("milp-flow", {"cvxpy_solver": 3}, "cvxpy_solver"),
    ],
)
def test_option_values_are_checked_up_front(
    solver: str, options: dict[str, Any], match: str
) -> None:
    with pytest.raises(InvalidParameterError, match=match):
        check_arguments(solver, options=options)


def test_unknown_backend_is_an_unknown_solver_error() -> None:
    with pytest.raises(UnknownSolverError, match="unknown MILP backend 'nope'"):
        check_arguments("milp-gsec", options={"backend": "nope"})


def test_valid_requests_pass_and_solve_as_before() -> None:
    info = check_arguments(
        "grasp", time_limit=0, seed=3, options={"iterations": 5, "stop": MaxIterations(3)}
    )
    assert info.name == "grasp"
    assert solve(INST, "greedy", time_limit=1, seed=0).objective == 12
    assert solve(INST, "grasp", seed=1, iterations=5).objective == 12
