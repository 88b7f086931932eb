"""The coupled validator's rules for several UAVs: each test corrupts one valid team tour
and sees the validator refuse it; the separation check is exact and independent."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eace_opt.coupled import solve_coupled, validate_coupled
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.schedule import Flight, least_distance
from eace_opt.coupled.validation import _closest
from eace_opt.io.coupled_json import read_coupled_json

ROOT = Path(__file__).resolve().parents[2]
N50 = ROOT / "instances" / "coupled" / "coupled-n50-s0.json"


@pytest.fixture(scope="module")
def case() -> tuple[CoupledInstance, CoupledResult]:
    inst = read_coupled_json(N50).replace(uavs=2)
    res = solve_coupled(inst, seed=0)
    assert validate_coupled(inst, res).ok and len(res.flying) == 2
    return inst, res


def _rebuild(inst: CoupledInstance, res: CoupledResult, **changes: object) -> CoupledResult:
    """A team result with changed walks or times and honestly recounted figures."""
    walks = changes.get("uav_walks", res.uav_walks)
    return CoupledResult.from_team_walks(
        inst,
        walks,  # type: ignore[arg-type]
        changes.get("ugv_walk", res.ugv_walk),  # type: ignore[arg-type]
        takeoff_s=changes.get("takeoff_s", res.takeoff_s),  # type: ignore[arg-type]
        landing_s=changes.get("landing_s", res.landing_s),  # type: ignore[arg-type]
        dwell_s=changes.get("dwell_s", res.dwell_s),  # type: ignore[arg-type]
        collect=res.collect,
        status=res.status,
        coupling=res.coupling,
        solver=res.solver,
        runtime_s=0.0,
    )


def _refused(inst: CoupledInstance, res: CoupledResult, words: str) -> None:
    report = validate_coupled(inst, res)
    assert not report.ok
    assert any(words in v for v in report.violations), report.violations


def test_the_valid_tour_passes(case: tuple[CoupledInstance, CoupledResult]) -> None:
    inst, res = case
    assert validate_coupled(inst, _rebuild(inst, res)).ok


def test_one_uav_moved_onto_the_others_path_at_the_same_time_is_refused(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    inst, res = case
    bad = _rebuild(
        inst,
        res,
        uav_walks=(res.uav_walks[0], res.uav_walks[0]),
        takeoff_s=(res.takeoff_s[0], res.takeoff_s[0]),
        landing_s=(res.landing_s[0], res.landing_s[0]),
        dwell_s=(res.dwell_s[0], res.dwell_s[0]),
    )
    _refused(inst, bad, "less than the separation")


def test_a_take_off_without_the_stagger_is_refused(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    inst, res = case
    shift = res.takeoff_s[1]
    bad = _rebuild(
        inst,
        res,
        takeoff_s=(res.takeoff_s[0], 0.0),
        landing_s=(res.landing_s[0], res.landing_s[1] - shift),
    )
    report = validate_coupled(inst, bad)
    assert not report.ok  # both at v'_rel at t = 0 (and the landing slot is lost)
    assert any("separation" in v for v in report.violations), report.violations


def test_a_larger_separation_refuses_the_same_tour(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    inst, res = case
    _refused(inst.replace(separation_m=50.0), res, "less than the separation")


def test_a_uav_over_its_flight_budget_is_refused(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    inst, res = case
    w = list(res.uav_walks[1])
    a, b = w[0], w[1]
    loops = int(inst.uav_budget_m / inst.uav_graph.edges[a, b]["length"]) + 2
    long = tuple([a, *([b, a] * loops), *w[1:]])
    bad = _rebuild(
        inst,
        res,
        uav_walks=(res.uav_walks[0], long),
        dwell_s=(res.dwell_s[0], (0.0,) * len(long)),
        landing_s=(res.landing_s[0], res.takeoff_s[1] + inst.path_length("uav", long) / inst.v_uav),
    )
    _refused(inst, bad, "flight length")


def test_a_uav_airborne_longer_than_the_flight_time_is_refused(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    inst, res = case
    hold = list(res.dwell_s[1])
    hold[-1] += inst.max_flight_time_s
    bad = _rebuild(
        inst,
        res,
        dwell_s=(res.dwell_s[0], tuple(hold)),
        landing_s=(res.landing_s[0], res.landing_s[1] + inst.max_flight_time_s),
    )
    _refused(inst, bad, "airborne")


def test_a_landing_that_does_not_add_up_is_refused(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    inst, res = case
    bad = _rebuild(inst, res, landing_s=(res.landing_s[0] + 1.0, res.landing_s[1]))
    _refused(inst, bad, "take-off + flight + holds")


def test_a_landing_before_the_ugv_arrives_is_refused(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    inst, res = case
    ugv = list(res.ugv_walk)
    # the UGV drives its walk there and back again before the collect: it arrives later
    detour = tuple(ugv + ugv[-2::-1] + ugv[1:])
    bad = _rebuild(inst.replace(takeoff_interval_s=0.0), res, ugv_walk=detour)
    _refused(inst, bad, "before the UGV reaches the collect")


@pytest.mark.parametrize("where", ["start", "end"])
def test_a_uav_off_the_release_or_collect_is_refused(
    case: tuple[CoupledInstance, CoupledResult], where: str
) -> None:
    inst, res = case
    w = list(res.uav_walks[1])
    cut = tuple(w[1:]) if where == "start" else tuple(w[:-1])
    bad = _rebuild(
        inst,
        res,
        uav_walks=(res.uav_walks[0], cut),
        dwell_s=(res.dwell_s[0], (0.0,) * len(cut)),
    )
    _refused(inst, bad, "release air node" if where == "start" else "collect air node")


def test_a_reward_counted_twice_is_refused(case: tuple[CoupledInstance, CoupledResult]) -> None:
    inst, res = case
    g = inst.uav_graph
    own = tuple(float(sum(g.nodes[u]["reward"] for u in set(w))) for w in res.uav_walks)
    shared = set(res.uav_walks[0]) & set(res.uav_walks[1])
    assert sum(g.nodes[u]["reward"] for u in shared) > 0  # the collect node at least
    bad = dataclasses.replace(res, uav_route_rewards=own)
    _refused(inst, bad, "counted twice")


def test_a_wrong_number_of_walks_is_refused(case: tuple[CoupledInstance, CoupledResult]) -> None:
    inst, res = case
    _refused(inst.replace(uavs=3), res, "result has 2 UAVs")
    bad = dataclasses.replace(res, takeoff_s=res.takeoff_s[:1])
    _refused(inst, bad, "takeoff_s has 1 entries")


def test_an_inflated_objective_is_refused(case: tuple[CoupledInstance, CoupledResult]) -> None:
    inst, res = case
    bad = dataclasses.replace(res, uav_reward=res.uav_reward + 5, objective=res.objective + 5)
    _refused(inst, bad, "reported uav_reward")


def test_a_team_fallback_with_a_flying_uav_is_refused(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    inst, res = case
    bad = dataclasses.replace(res, collect=None, fallback=True)
    _refused(inst, bad, "every UAV stays on the UGV")


def test_the_validator_imports_no_planner_code() -> None:
    tree = ast.parse((ROOT / "eace_opt" / "coupled" / "validation.py").read_text())
    names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    names |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    banned = ("eace_opt.coupled.schedule", "eace_opt.coupled.team", "eace_opt.solvers")
    assert not [m for m in names if m.startswith(banned)], names


def _flights(draw: st.DrawFn) -> Flight:
    n = draw(st.integers(1, 5))
    start = draw(st.floats(0, 5))
    # strictly increasing times: a jump at one instant has no defined position
    gaps = draw(st.lists(st.floats(0.01, 3.0), min_size=n - 1, max_size=n - 1))
    times = np.cumsum([start, *gaps])
    pts = np.array(
        draw(st.lists(st.tuples(*[st.floats(-3, 3)] * 3), min_size=n, max_size=n)), dtype=float
    )
    return Flight(times, pts)


flights = st.composite(_flights)


@settings(max_examples=150, deadline=None)
@given(flights(), flights())
def test_least_distance_is_exact_and_agrees_with_the_validator(a: Flight, b: Flight) -> None:
    d, _ = least_distance(a, b)
    track_a = [(float(t), tuple(map(float, p))) for t, p in zip(a.times, a.points, strict=True)]
    track_b = [(float(t), tuple(map(float, p))) for t, p in zip(b.times, b.points, strict=True)]
    dv, _ = _closest(track_a, track_b)  # type: ignore[arg-type]
    lo, hi = max(a.times[0], b.times[0]), min(a.times[-1], b.times[-1])
    if lo > hi:
        assert d == dv == float("inf")
        return
    assert d == pytest.approx(dv, abs=1e-6)
    ts = np.linspace(lo, hi, 2001)
    sampled = float(np.min(np.linalg.norm(a.at(ts) - b.at(ts), axis=1)))
    assert d <= sampled + 1e-9
    # the nearest sample is within half a step of the closest instant: off by at most the
    # two speeds times that
    speed = 0.0
    for f in (a, b):
        dt = np.diff(f.times)
        moving = dt > 0
        if moving.any():
            steps = np.linalg.norm(np.diff(f.points, axis=0), axis=1)[moving] / dt[moving]
            speed += float(steps.max())
    assert sampled - d <= speed * (hi - lo) / 2000 / 2 + 1e-6


def test_a_uav_beside_another_ones_landing_column_is_refused(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    from eace_opt.coupled.validation import _column_violations

    inst, _ = case
    lands = [(0.0, (0.0, 0.0, 1.0)), (10.0, (5.0, 0.0, 2.0))]  # lands at t = 10 at x = 5
    clear = [(0.0, (0.0, 3.0, 1.5)), (20.0, (8.0, 3.0, 1.5))]  # 3 m away throughout
    low = [(0.0, (1.0, 0.0, 0.6)), (20.0, (9.0, 0.0, 0.6))]  # under the top, at x = 5 at t = 10
    upright = (None, None)  # the carrier right under each air node
    assert _column_violations({0: lands, 1: clear}, inst, upright) == []
    bad = _column_violations({0: lands, 1: low}, inst, upright)
    assert len(bad) == 1 and "column of UAV 0's landing" in bad[0]
    # the pairwise distance alone does not see it: 1.4 m between the two at t = 10
    assert _closest(lands, low)[0] > inst.separation_m


def test_a_leaning_landing_column_reaches_to_the_carrier(
    case: tuple[CoupledInstance, CoupledResult],
) -> None:
    # the descent runs from (5, 0, 2) to the UAV docked on a carrier at (5, 0.5): a UAV
    # 0.5 m past the air node, beside the carrier, is too close; upright it would not be
    from eace_opt.coupled.validation import _column_violations

    inst, _ = case
    lands = [(0.0, (0.0, 0.0, 1.0)), (10.0, (5.0, 0.0, 2.0))]
    beside = [(0.0, (5.0, 0.9, 1.0)), (20.0, (5.0, 1.1, 1.0))]  # at (5, 1.0, 1.0) at t = 10
    assert _column_violations({0: lands, 1: beside}, inst, (None, None)) == []
    bad = _column_violations({0: lands, 1: beside}, inst, (None, (5.0, 0.5)))
    assert len(bad) == 1 and "0.5 m from the column" in bad[0]
