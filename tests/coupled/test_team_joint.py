"""The joint exact MILP with two UAVs (vehicle-indexed air routes): the brute-force optimum
on tiny instances, never below the heuristic couplings, valid tours, k = 1 unchanged."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from oracles import MAX_TEAM_ORACLE_NODES, brute_force_team_optimum

from eace_opt.coupled import generate_coupled, solve_coupled, validate_coupled
from eace_opt.coupled.fallback import Reach, feasible_candidates
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.instance import OPInstance
from eace_opt.io.coupled_json import read_coupled_json

ROOT = Path(__file__).resolve().parents[2]


def _layer_op(inst: CoupledInstance, reach: Reach, layer: str, end: object, m: int) -> OPInstance:
    lg = reach.uav if layer == "uav" else reach.ugv
    start = inst.release[1] if layer == "uav" else inst.release[0]
    budget = inst.uav_budget_m if layer == "uav" else inst.ugv_budget_m
    op = lg.op_instance(lg.index[start], lg.index[end], budget)
    return OPInstance(
        rewards=op.rewards, dist=op.dist, start=op.start, end=op.end, budget=op.budget, vehicles=m
    )


def brute_force_coupled(inst: CoupledInstance) -> float | None:
    """max over feasible candidates of the air TOP optimum plus the UGV-OP optimum (None when
    a closure is too large for the oracle or nothing is feasible)."""
    reach = Reach.compute(inst)
    best = None
    for a, _, _ in feasible_candidates(inst, reach):
        air = _layer_op(inst, reach, "uav", a, inst.uavs)
        ground = _layer_op(inst, reach, "ugv", inst.projection[a], 1)
        if max(air.num_nodes, ground.num_nodes) > MAX_TEAM_ORACLE_NODES:
            return None
        x, y = brute_force_team_optimum(air), brute_force_team_optimum(ground)
        assert x is not None and y is not None
        best = x + y if best is None else max(best, x + y)
    return best


@pytest.mark.parametrize("seed", range(6))
def test_joint_two_uavs_matches_the_brute_force_optimum(seed: int) -> None:
    inst = generate_coupled(10, seed=seed).replace(uavs=2)
    want = brute_force_coupled(inst)
    if want is None:
        pytest.skip("a closure is too large for the oracle, or no candidate is feasible")
    res = solve_coupled(inst, coupling="joint", time_limit=60)
    assert validate_coupled(inst, res).ok
    assert res.bound is not None and res.bound >= want - 1e-6
    if res.stats.get("grounded", 0) == 0:
        assert res.status.value == "optimal"
        assert res.objective == pytest.approx(want)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 40))
def test_joint_is_never_below_the_heuristics(seed: int) -> None:
    inst = generate_coupled(20, seed=seed).replace(uavs=2)
    joint = solve_coupled(inst, coupling="joint", time_limit=60)
    assert validate_coupled(inst, joint).ok
    for coupling in ("utility", "value"):
        heur = solve_coupled(inst, coupling=coupling, seed=seed)
        assert validate_coupled(inst, heur).ok
        if joint.fallback:
            assert heur.fallback
            continue
        assert joint.bound is not None and joint.bound >= heur.objective - 1e-6
        if joint.stats.get("grounded", 0) == 0:
            assert joint.objective >= heur.objective - 1e-6


def test_joint_two_uavs_proves_a_saved_instance() -> None:
    inst = read_coupled_json(ROOT / "instances" / "coupled" / "coupled-n50-s1.json")
    one = solve_coupled(inst, coupling="joint", time_limit=60)
    two = solve_coupled(inst.replace(uavs=2), coupling="joint", time_limit=60)
    assert validate_coupled(inst.replace(uavs=2), two).ok
    assert one.status.value == two.status.value == "optimal"
    assert two.objective >= one.objective
    assert not one.is_team and two.is_team


@pytest.mark.parametrize("seed", range(3))
def test_exhaustive_two_uavs_equals_joint(seed: int) -> None:
    inst = generate_coupled(20, seed=seed).replace(uavs=2)
    ex = solve_coupled(inst, coupling="exhaustive", time_limit=60)
    joint = solve_coupled(inst, coupling="joint", time_limit=60)
    assert validate_coupled(inst, ex).ok and validate_coupled(inst, joint).ok
    assert ex.is_team
    if ex.stats.get("grounded", 0) == 0 and joint.stats.get("grounded", 0) == 0:
        assert ex.objective == pytest.approx(joint.objective)
