"""The ``value`` coupling: collect pair by the value of both heuristic OPs."""

from __future__ import annotations

from pathlib import Path

import pytest
from coupled_cases import line_instance

from eace_opt.coupled import solve_coupled, validate_coupled
from eace_opt.coupled.fallback import Reach
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.layers import LayerGraph, MultiEndClosure
from eace_opt.coupled.value import closure_bounds
from eace_opt.io import read_instance

SAVED = Path(__file__).resolve().parents[2] / "instances" / "coupled"


def _trap() -> CoupledInstance:
    """eq. (1) picks a2 (UAV gain 60); a15 (gain 5) lets the UGV collect g15 (100) as well.

    With a2 the UAV still flies past a2 and back from a15 (15 + 13 = 28 <= 30 m) but the UGV
    cannot reach g15 and return to g2 (15 + 13 > 20.4 m): 65 against 165.
    """
    return line_instance({0: 0, 2: 60, 15: 5}, {0: 0, 2: 0, 15: 100})


def _saved(name: str) -> CoupledInstance:
    inst = read_instance(SAVED / f"{name}.json")
    assert isinstance(inst, CoupledInstance)
    return inst


def test_value_finds_the_pair_that_eq_1_misses() -> None:
    inst = _trap()
    util = solve_coupled(inst, coupling="utility", solver="milp-mtz")
    val = solve_coupled(inst, coupling="value", solver="milp-mtz", top_k=None)
    exh = solve_coupled(inst, coupling="exhaustive")
    assert util.collect == ("g2", "a2") and util.objective == 65
    assert val.collect == ("g15", "a15") and val.objective == 165 == exh.objective
    assert val.coupling == "value" and validate_coupled(inst, val).ok


def test_value_with_only_the_first_candidate_by_eq_1_is_algorithm_2() -> None:
    inst = _saved("coupled-n50-s0")
    util = solve_coupled(inst, coupling="utility", seed=3)
    val = solve_coupled(inst, coupling="value", seed=3, top_k=1, rank="utility")
    assert (val.collect, val.uav_walk, val.ugv_walk) == (util.collect, util.uav_walk, util.ugv_walk)
    assert val.stats["pairs_evaluated"] == 1


@pytest.mark.parametrize("name", ["coupled-n20-s0", "coupled-n50-s2", "coupled-n100-s1"])
@pytest.mark.parametrize("seed", [0, 1])
def test_value_never_below_utility_and_validates(name: str, seed: int) -> None:
    inst = _saved(name)
    util = solve_coupled(inst, coupling="utility", seed=seed)
    for kw in ({"top_k": None}, {}, {"top_k": 1}, {"top_k": 3, "rank": "utility"}):
        val = solve_coupled(inst, coupling="value", seed=seed, **kw)
        assert val.objective >= util.objective, kw
        assert val.stats["utility_objective"] == util.objective
        assert validate_coupled(inst, val).ok, kw


def test_value_is_deterministic_per_seed() -> None:
    inst = _saved("coupled-n100-s2")
    a, b = (solve_coupled(inst, coupling="value", seed=5, top_k=None) for _ in range(2))
    assert (a.collect, a.uav_walk, a.ugv_walk) == (b.collect, b.uav_walk, b.ugv_walk)


def test_value_reaches_the_joint_optimum_that_utility_misses() -> None:
    inst = _saved("coupled-n200-s1")  # optima.csv: 1159; Algorithm 2 + GRASP: 791
    util = solve_coupled(inst, coupling="utility", seed=0)
    val = solve_coupled(inst, coupling="value", seed=0, top_k=None)
    assert util.objective < 1000 and val.objective == pytest.approx(1159)


def test_value_falls_back_like_utility() -> None:
    inst = line_instance({0: 0, 25: 40}, {0: 0, 4: 0, 25: 0, 30: 200})
    val = solve_coupled(inst, coupling="value", solver="greedy")
    util = solve_coupled(inst, coupling="utility", solver="greedy")
    assert val.fallback and val.ugv_walk == util.ugv_walk and val.coupling == "value"
    assert validate_coupled(inst, val).ok


def test_closure_bound_is_the_reward_inside_the_budget_ellipse() -> None:
    inst = _trap()
    reach = Reach.compute(inst)
    ugv: LayerGraph = reach.ugv
    cl = MultiEndClosure.build(
        ugv, ugv.index["g0"], [ugv.index["g2"], ugv.index["g15"]], inst.ugv_budget_m, reach.d_ugv
    )
    # to g2: g15 needs 15 + 13 = 28 > 20.4 m; to g15 it lies on the way
    assert closure_bounds(cl, ["g2", "g15"], inst.ugv_budget_m) == {"g2": 0.0, "g15": 100.0}


def test_shared_closure_ops_equal_the_layer_ops() -> None:
    inst = _saved("coupled-n100-s0")
    reach = Reach.compute(inst)
    lg = reach.uav
    start = lg.index[inst.release[1]]
    ends = [lg.index[a] for a in (inst.candidates or ())[:6]]
    cl = MultiEndClosure.build(lg, start, ends, inst.uav_budget_m, reach.d_uav)
    for e in ends:
        ref = lg.op_instance(start, e, inst.uav_budget_m, d_start=reach.d_uav)
        op = cl.op_instance(e, inst.uav_budget_m)
        assert op.node_ids == ref.node_ids
        assert (op.dist == ref.dist).all() and (op.rewards == ref.rewards).all()
        assert (op.start, op.end) == (ref.start, ref.end)


@pytest.mark.parametrize("kw", [{"top_k": 0}, {"rank": "gain"}, {"screen_iterations": 0}], ids=str)
def test_value_rejects_bad_options(kw: dict) -> None:
    with pytest.raises(ValueError):
        solve_coupled(_trap(), coupling="value", **kw)


def test_joint_starts_from_the_given_tour() -> None:
    inst = _saved("coupled-n500-s2")
    util = solve_coupled(inst, coupling="value", seed=0, top_k=None)  # 1092, above the screen
    plain = solve_coupled(inst, coupling="joint", time_limit=0.05)
    joint = solve_coupled(inst, coupling="joint", time_limit=0.05, initial=util)
    assert plain.stats["start_objective"] < util.objective
    assert joint.stats["start_objective"] == util.objective
    assert joint.objective >= util.objective
    assert validate_coupled(inst, joint).ok and validate_coupled(inst, plain).ok
