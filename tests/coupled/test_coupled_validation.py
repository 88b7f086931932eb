"""The coupled validator catches every rule it states (each test breaks one)."""

from __future__ import annotations

import dataclasses

import pytest
from coupled_cases import line_instance

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.validation import validate_coupled
from eace_opt.result import Status

AIR = {0: 0, 4: 10, 10: 7, 18: 50}
GROUND = {0: 0, 4: 3, 10: 9, 18: 0, 25: 0}


@pytest.fixture
def case() -> tuple:
    inst = line_instance(AIR, GROUND)
    return inst, solve_coupled(inst, solver="greedy")


def _rebuild(inst, res: CoupledResult, **walks) -> CoupledResult:
    """A result with changed walks but honestly recounted figures (only the rule breaks)."""
    return CoupledResult.from_walks(
        inst,
        walks.get("uav_walk", res.uav_walk),
        walks.get("ugv_walk", res.ugv_walk),
        collect=walks.get("collect", res.collect),
        status=res.status,
        coupling=res.coupling,
        solver=res.solver,
        runtime_s=res.runtime_s,
    )


def _violations(inst, res) -> str:
    rep = validate_coupled(inst, res)
    assert not rep.ok
    return "\n".join(rep.violations)


def test_solver_output_is_valid(case) -> None:
    inst, res = case
    rep = validate_coupled(inst, res)
    assert rep.ok and rep.objective == res.objective and "feasible" in str(rep)


def test_uav_walk_must_use_uav_edges(case) -> None:
    inst, res = case
    bad = dataclasses.replace(res, uav_walk=("a0", "a10", "a18"))
    assert "not a UAV-layer edge" in _violations(inst, bad)


def test_ugv_walk_must_use_ugv_nodes(case) -> None:
    inst, res = case
    bad = dataclasses.replace(res, ugv_walk=("g0", "a4"))
    assert "not in the UGV layer" in _violations(inst, bad)


def test_ugv_must_end_under_the_uav(case) -> None:
    inst, res = case
    bad = _rebuild(inst, res, ugv_walk=("g0", "g4", "g10"))
    text = _violations(inst, bad)
    assert "not at π" in text and "collect ground node" in text


def test_flight_time_over_the_limit(case) -> None:
    inst, res = case
    long_walk = ("a0", "a4", "a10", "a18", "a10", "a18")  # 18 + 16 = 34 m > 30 m
    assert "exceeds τ̄" in _violations(inst, _rebuild(inst, res, uav_walk=long_walk))


def test_drive_time_over_the_limit(case) -> None:
    inst, res = case
    walk = ("g0", "g4", "g10", "g4", "g10", "g18")  # 30 m > 20.4 m
    assert "UGV drive time" in _violations(inst, _rebuild(inst, res, ugv_walk=walk))


def test_collect_pair_needs_a_rendezvous_edge(case) -> None:
    inst, res = case
    bad = dataclasses.replace(res, collect=("g10", "a18"))
    assert "no rendezvous edge" in _violations(inst, bad)


def test_rewards_are_recounted(case) -> None:
    inst, res = case
    assert "uav_reward" in _violations(
        inst, dataclasses.replace(res, uav_reward=res.uav_reward + 1)
    )
    assert "objective" in _violations(inst, dataclasses.replace(res, objective=res.objective + 1))
    assert "uav_time_s" in _violations(inst, dataclasses.replace(res, uav_time_s=1.0))
    assert "bound" in _violations(inst, dataclasses.replace(res, bound=res.objective - 5))


def test_false_fallback_is_rejected(case) -> None:
    inst, _ = case
    res = CoupledResult.from_walks(
        inst, (), ("g0",), collect=None, status=Status.FEASIBLE, coupling="utility",
        solver="x", runtime_s=0.0,
    )  # fmt: skip
    text = _violations(inst, res)
    assert "reachable by both robots" in text


def test_fallback_must_keep_the_uav_on_the_ugv_and_follow_the_rule() -> None:
    inst = line_instance({0: 0, 25: 400}, {0: 0, 4: 0, 25: 0, 30: 200})
    res = solve_coupled(inst, solver="greedy")
    assert validate_coupled(inst, res).ok
    flying = dataclasses.replace(res, uav_walk=("a0",))
    assert "stay on the UGV" in _violations(inst, flying)
    wrong = _rebuild(inst, res, ugv_walk=("g0", "g4"))
    assert "fallback UGV walk ends" in _violations(inst, wrong)


def test_error_status_is_invalid(case) -> None:
    inst, res = case
    assert "error" in _violations(inst, dataclasses.replace(res, status=Status.ERROR))
