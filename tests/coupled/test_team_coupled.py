"""Coupled tours with several UAVs: k = 1 is today's problem, files and answers; k > 1 gives
valid team tours whose air layer is a TOP; the charging model and the files round-trip."""

from __future__ import annotations

import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from oracles import brute_force_team_optimum

from eace_opt.coupled import generate_coupled, solve_coupled, validate_coupled
from eace_opt.coupled.fallback import Reach
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.result import CoupledResult, credited_rewards
from eace_opt.coupled.team import solve_air_team, team_solver
from eace_opt.coupled.utility import select
from eace_opt.errors import InvalidInstanceError
from eace_opt.instance import OPInstance
from eace_opt.io.coupled_json import (
    coupled_from_dict,
    coupled_to_dict,
    dumps_coupled,
    read_coupled_json,
)

ROOT = Path(__file__).resolve().parents[2]
N50 = ROOT / "instances" / "coupled" / "coupled-n50-s0.json"

SETTINGS = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _inst(n: int, seed: int, **team: object) -> CoupledInstance:
    return generate_coupled(n, seed=seed).replace(**team)


def test_one_uav_file_is_unchanged_and_several_add_uavs() -> None:
    inst = read_coupled_json(N50)
    d = coupled_to_dict(inst)
    assert "uavs" not in d and "team" not in d
    assert dumps_coupled(d) == dumps_coupled(coupled_to_dict(inst.replace(uavs=1)))
    team = inst.replace(uavs=3, charging="parallel", separation_m=0.8, takeoff_interval_s=4.0)
    d3 = json.loads(dumps_coupled(coupled_to_dict(team)))
    assert d3["uavs"] == 3 and d3["team"]["charging"] == "parallel"
    back = coupled_from_dict(d3)
    assert (back.uavs, back.charging, back.separation_m, back.takeoff_interval_s) == (
        3,
        "parallel",
        0.8,
        4.0,
    )


@pytest.mark.parametrize(
    "bad", [{"uavs": 0}, {"uavs": 1.5}, {"charging": "solar"}, {"separation_m": -1.0}]
)
def test_bad_team_fields_are_refused(bad: dict) -> None:
    with pytest.raises(InvalidInstanceError):
        read_coupled_json(N50).replace(**bad)


def test_charging_model_and_budgets() -> None:
    inst = read_coupled_json(N50)
    assert inst.charge_cycle_s == inst.charge_time_s
    seq = inst.replace(uavs=3, charging="sequential")
    par = inst.replace(uavs=3, charging="parallel")
    assert seq.charge_cycle_s == pytest.approx(3 * inst.charge_time_s)
    assert par.charge_cycle_s == pytest.approx(inst.charge_time_s)
    assert seq.uav_budget_m == inst.uav_budget_m
    window = inst.max_flight_time_s - 2 * seq.takeoff_interval_s
    assert seq.ugv_budget_m == pytest.approx(window * inst.v_ugv)
    assert inst.ugv_budget_m == pytest.approx(inst.max_flight_time_s * inst.v_ugv)


@SETTINGS
@given(seed=st.integers(0, 50), coupling=st.sampled_from(["utility", "value"]))
def test_team_fields_change_nothing_with_one_uav(seed: int, coupling: str) -> None:
    inst = _inst(20, seed)
    other = inst.replace(charging="parallel", separation_m=5.0, takeoff_interval_s=9.0)
    a = solve_coupled(inst, coupling=coupling, seed=seed)
    b = solve_coupled(other, coupling=coupling, seed=seed)
    da, db = a.to_dict(), b.to_dict()
    for d in (da, db):
        d.pop("runtime_s")
        d.pop("stats")
    assert da == db
    assert "uavs" not in da and not a.is_team


@SETTINGS
@given(
    seed=st.integers(0, 50),
    k=st.integers(2, 3),
    coupling=st.sampled_from(["utility", "value"]),
    charging=st.sampled_from(["sequential", "parallel"]),
)
def test_team_tours_are_valid(seed: int, k: int, coupling: str, charging: str) -> None:
    inst = _inst(30, seed, uavs=k, charging=charging)
    res = solve_coupled(inst, coupling=coupling, seed=seed)
    report = validate_coupled(inst, res)
    assert report.ok, report
    assert res.is_team and len(res.uav_walks) == k
    assert sum(res.uav_route_rewards) == pytest.approx(res.uav_reward)
    back = CoupledResult.from_dict(json.loads(json.dumps(res.to_dict())))
    assert validate_coupled(inst, back).ok


def test_two_uavs_collect_more_than_one_on_a_saved_instance() -> None:
    one = read_coupled_json(N50)
    two = one.replace(uavs=2)
    r1, r2 = solve_coupled(one, seed=0), solve_coupled(two, seed=0)
    assert validate_coupled(two, r2).ok
    assert len(r2.flying) == 2
    assert r2.uav_reward > r1.uav_reward


def test_team_fallback_keeps_every_uav_on_the_ugv() -> None:
    inst = _inst(20, 0, uavs=2).replace(max_flight_time_s=0.01)
    res = solve_coupled(inst, seed=0)
    assert res.fallback and res.uav_walks == ((), ())
    assert validate_coupled(inst, res).ok


def test_team_solver_names() -> None:
    assert team_solver("grasp") == "grasp-top"
    assert team_solver("grasp-top") == "grasp-top"
    assert team_solver("milp-gsec") == "milp-top"


def test_credited_rewards_count_a_node_once() -> None:
    g = nx.Graph()
    for u, r in (("a", 1.0), ("b", 2.0), ("c", 4.0)):
        g.add_node(u, reward=r)
    assert credited_rewards(g, [("a", "b"), ("b", "c"), ("a",)]) == (3.0, 4.0, 0.0)


@pytest.mark.parametrize("seed", range(3))
def test_air_top_never_beats_the_brute_force_team_optimum(seed: int) -> None:
    inst = _inst(12, seed, uavs=2)
    sel = select(inst)
    if sel.collect is None:
        pytest.skip("no feasible candidate")
    _, res, _ = solve_air_team(
        inst, sel.reach, sel.collect.air, "grasp", time_limit=None, seed=0, options={}
    )
    assert res is not None
    lg = Reach.compute(inst).uav
    op = lg.op_instance(
        lg.index[inst.release[1]], lg.index[sel.collect.air], inst.uav_budget_m, name="t"
    )
    if op.num_nodes > 12:
        pytest.skip("closure too large for the oracle")
    top = OPInstance(
        rewards=op.rewards, dist=op.dist, start=op.start, end=op.end, budget=op.budget, vehicles=2
    )
    best = brute_force_team_optimum(top)
    assert best is not None
    assert res.objective <= best + 1e-9
    _, res_exact, _ = solve_air_team(
        inst, sel.reach, sel.collect.air, "milp-top", time_limit=30, seed=0, options={}
    )
    assert res_exact is not None and res_exact.objective == pytest.approx(best)


@SETTINGS
@given(seed=st.integers(0, 60), k=st.integers(2, 3), coupling=st.sampled_from(["utility", "value"]))
def test_a_team_never_collects_less_in_the_air_than_one_uav(
    seed: int, k: int, coupling: str
) -> None:
    # with "value", the screened pairs skip the one-UAV-at-a-time rival; the kept one has it
    one = _inst(40, seed)
    team = one.replace(uavs=k)
    r1 = solve_coupled(one, coupling=coupling, seed=0)
    rk = solve_coupled(team, coupling=coupling, seed=0)
    assert validate_coupled(team, rk).ok
    if r1.collect == rk.collect and rk.stats.get("grounded", 0) == 0 and not r1.fallback:
        assert rk.uav_reward >= r1.uav_reward - 1e-9


def test_column_distance_counts_the_whole_climb() -> None:
    from eace_opt.coupled.schedule import column_distance

    top = np.array([0.0, 0.0, 2.0])
    assert column_distance(np.array([0.3, 0.4, 1.0]), top) == pytest.approx(0.5)  # beside it
    assert column_distance(np.array([0.0, 0.0, 2.6]), top) == pytest.approx(0.6)  # above it
    assert column_distance(np.array([0.3, 0.0, 0.1]), top) == pytest.approx(0.3)  # low down


@SETTINGS
@given(seed=st.integers(0, 50), k=st.integers(2, 3))
def test_no_uav_is_near_the_column_another_climbs_or_descends(seed: int, k: int) -> None:
    """Take-off and landing are instantaneous climbs between the UAV docked on the UGV (at
    the release or the collect ground node) and an air node: every other airborne UAV keeps
    the separation from that whole column, leaning or not, at that instant."""
    from eace_opt.coupled.schedule import column_distance, flight

    inst = _inst(30, seed, uavs=k)
    res = solve_coupled(inst, coupling="value", seed=seed)
    ground = inst.ugv_graph.nodes
    fl, bases = [], []
    for w, o, d in zip(res.uav_walks, res.takeoff_s, res.dwell_s, strict=True):
        if w:
            fl.append(flight(inst, w, o, d))
            bases.append((ground[inst.release[0]]["pos"], ground[inst.projection[w[-1]]]["pos"]))
    for i, a in enumerate(fl):
        for t, top, base in zip(a.times[[0, -1]], a.points[[0, -1]], bases[i], strict=True):
            for j, b in enumerate(fl):
                if j != i and b.times[0] < t < b.times[-1]:
                    p = b.at(np.array([t]))[0]
                    assert column_distance(p, top, base) >= inst.separation_m - 1e-6
