"""The coupled validator catches every rule it states (each test breaks one)."""

from __future__ import annotations

import dataclasses

import networkx as nx
import numpy as np
import pytest
from coupled_cases import line_instance

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.validation import (
    fallback_target,
    first_feasible_candidate,
    validate_coupled,
)
from eace_opt.pair import Pair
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


# --- the validator's own reachability and fallback rule, on hand-computed answers ---------


def _dists(inst):
    d_uav = dict(nx.single_source_dijkstra_path_length(inst.uav_graph, "a0", weight="length"))
    d_ugv = dict(nx.single_source_dijkstra_path_length(inst.ugv_graph, "g0", weight="length"))
    return d_uav, d_ugv


def test_first_feasible_candidate_follows_the_candidate_order() -> None:
    inst = line_instance(AIR, GROUND)  # a4, a10, a18 all within 30 m / 20.4 m
    assert first_feasible_candidate(inst, *_dists(inst)) == "a4"
    inst = line_instance(AIR, GROUND, candidates=("a18", "a4"))
    assert first_feasible_candidate(inst, *_dists(inst)) == "a18"
    far = line_instance({0: 0, 25: 400}, {0: 0, 25: 0})  # g25 is 25 m > 20.4 m away
    assert first_feasible_candidate(far, *_dists(far)) is None


@pytest.mark.parametrize(
    ("air", "ground", "unprojected", "expected"),
    [
        ({0: 0, 25: 400}, {0: 0, 4: 0, 25: 0, 30: 200}, None, ("g25", "air", "a25")),
        ({0: 0, 25: 100}, {0: 0, 25: 0, 30: 200}, None, ("g30", "ground", "g30")),
        ({0: 0, 25: 200}, {0: 0, 25: 0, 30: 200}, None, ("g30", "ground", "g30")),  # tie
        ({0: 0, 25: 0}, {0: 0, 25: 0}, None, ("g0", "stay", None)),
        # u12 at (12, 0.5): g10 and g14 are equally near horizontally, g10 nearer by path
        ({0: 0, 25: 50}, {0: 0, 10: 0, 14: 0, 25: 0}, {12: 500}, ("g10", "air", "u12")),
    ],
)
def test_fallback_target_by_hand(air, ground, unprojected, expected) -> None:
    inst = line_instance(air, ground, unprojected=unprojected)
    _, d_ugv = _dists(inst)
    assert fallback_target(inst, d_ugv) == expected
    res = solve_coupled(inst, solver="greedy")
    assert res.fallback and res.ugv_walk[-1] == expected[0]
    assert validate_coupled(inst, res).ok


def test_fallback_ignores_ground_nodes_the_ugv_cannot_reach() -> None:
    inst = line_instance({0: 0, 25: 100}, {0: 0, 25: 0, 30: 50})
    ugv = inst.ugv_graph.copy()
    ugv.add_node("g99", pos=np.array([99.0, 0.0, 0.0]), reward=1000.0)  # no edge to it
    inst = inst.replace(ugv_graph=ugv)
    _, d_ugv = _dists(inst)
    assert fallback_target(inst, d_ugv) == ("g25", "air", "a25")


def test_collect_must_be_a_candidate_and_uav_must_start_at_release() -> None:
    inst = line_instance(AIR, GROUND, candidates=("a4",))
    res = solve_coupled(inst, solver="greedy")
    assert validate_coupled(inst, res).ok and res.collect == ("g4", "a4")
    bad = _rebuild(inst, res, uav_walk=("a0", "a4", "a10"), ugv_walk=("g0", "g4", "g10"))
    bad = dataclasses.replace(bad, collect=Pair("g10", "a10"))
    assert "is not a candidate" in _violations(inst, bad)
    moved = _rebuild(inst, res, uav_walk=("a4",), ugv_walk=("g0", "g4"))
    assert "not at the release air node" in _violations(inst, moved)
