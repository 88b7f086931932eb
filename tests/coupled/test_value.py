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


def _lure() -> CoupledInstance:
    """eq. (1) and the plain value coupling collect at a12 (gain 60); a-12 (gain 5) lies
    18 m from u-30 (gain 1000), which no walk of this tour reaches but the next tour's can."""
    return line_instance({0: 0, 12: 60, -12: 5}, {0: 0, 12: 0, -12: 0}, unprojected={-30: 1000})


def test_lookahead_trades_this_tours_reward_for_the_next_tours() -> None:
    inst = _lure()
    plain = solve_coupled(inst, coupling="value", solver="milp-mtz")
    short = solve_coupled(inst, coupling="value", solver="milp-mtz", lookahead=1.0, lookahead_m=4)
    ahead = solve_coupled(inst, coupling="value", solver="milp-mtz", lookahead=1.0, lookahead_m=20)
    assert plain.collect == short.collect == ("g12", "a12") and plain.objective == 60
    # a-12 scores 5 + 1000 e^(-18.03/20) + 60 e^(-24/20) against 60 + 1000 e^(-42.03/20) + ...
    assert ahead.collect == ("g-12", "a-12") and ahead.objective == 5
    assert validate_coupled(inst, ahead).ok


def test_lookahead_zero_is_the_plain_value_coupling() -> None:
    inst = _saved("coupled-n100-s1")
    plain = solve_coupled(inst, coupling="value", seed=2)
    zero = solve_coupled(inst, coupling="value", seed=2, lookahead=0.0)
    assert (plain.collect, plain.uav_walk, plain.ugv_walk) == (
        zero.collect,
        zero.uav_walk,
        zero.ugv_walk,
    )


def test_potential_is_the_discounted_reward_the_walks_leave() -> None:
    import math

    import networkx as nx

    from eace_opt.coupled.value import _Potential

    inst = _saved("coupled-n50-s2")
    reach = Reach.compute(inst)
    air = list(inst.candidates or ())[:5]
    pot = _Potential.build(inst, reach, air, 0.5, 3.0)
    res = solve_coupled(inst, coupling="value", seed=0)
    for layer, graph, ends, walk in (
        ("uav", inst.uav_graph, air, res.uav_walk),
        ("ugv", inst.ugv_graph, [inst.projection[a] for a in air], res.ugv_walk),
    ):
        for end in ends:
            d = nx.single_source_dijkstra_path_length(graph, end, weight="length")
            rewards = {u: max(graph.nodes[u].get("reward", 0.0), 0.0) for u in graph}
            most = 0.5 * sum(r * math.exp(-d[u] / 3.0) for u, r in rewards.items() if u in d)
            left = most - 0.5 * sum(rewards[u] * math.exp(-d[u] / 3.0) for u in set(walk) if u in d)
            assert pot.most(layer, end) == pytest.approx(most)
            assert pot.left(layer, end, tuple(walk)) == pytest.approx(left)
            assert pot.left(layer, end, tuple(walk)) <= pot.most(layer, end) + 1e-9


@pytest.mark.parametrize("kw", [{"lookahead": -1.0}, {"lookahead": 1.0, "lookahead_m": 0.0}])
def test_lookahead_rejects_bad_options(kw: dict) -> None:
    with pytest.raises(ValueError, match="lookahead"):
        solve_coupled(_trap(), coupling="value", **kw)
