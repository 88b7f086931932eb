"""Algorithm 2 (coupling="utility") on hand-built instances: the paper's logic, one rule each."""

from __future__ import annotations

import math

import pytest
from coupled_cases import line_instance

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.fallback import Reach
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.utility import select_collect
from eace_opt.coupled.validation import validate_coupled
from eace_opt.result import Status

GROUND = {0: 0, 4: 0, 10: 0, 18: 0, 25: 0}


def test_candidate_out_of_ugv_reach_is_rejected() -> None:
    # a25 is within the UAV budget (25 <= 30 m) but g25 is beyond the UGV's 20.4 m.
    inst = line_instance({0: 0, 4: 10, 25: 500}, GROUND)
    collect, scored = select_collect(inst, Reach.compute(inst))
    assert [c["air"] for c in scored] == ["a4"]
    assert collect == ("g4", "a4")
    res = solve_coupled(inst, solver="greedy")
    assert res.collect == ("g4", "a4") and not res.fallback
    assert validate_coupled(inst, res).ok


def test_candidate_out_of_uav_reach_is_rejected() -> None:
    inst = line_instance({0: 0, 4: 10, 18: 50}, {0: 0, 4: 0, 18: 0}).replace(
        max_flight_time_s=60.0
    )  # UAV budget 15 m, UGV budget 10.2 m: only a4 fits both
    collect, scored = select_collect(inst, Reach.compute(inst))
    assert collect == ("g4", "a4") and len(scored) == 1


def test_lambda_zero_picks_the_max_gain_candidate() -> None:
    air = {0: 0, 4: 10, 18: 50}
    res = solve_coupled(line_instance(air, GROUND, lambda_=0.0), solver="greedy")
    assert res.collect == ("g18", "a18")
    # a large λ discounts the far candidate: 50 e^{-3.6} < 10 e^{-0.8}
    res = solve_coupled(line_instance(air, GROUND, lambda_=0.2), solver="greedy")
    assert res.collect == ("g4", "a4")


def test_utility_is_eq_1() -> None:
    inst = line_instance({0: 0, 4: 10, 18: 50}, GROUND, lambda_=0.05)
    _, scored = select_collect(inst, Reach.compute(inst))
    by_air = {c["air"]: c["U"] for c in scored}
    assert by_air["a4"] == pytest.approx(10 * math.exp(-0.05 * 4))
    assert by_air["a18"] == pytest.approx(50 * math.exp(-0.05 * 18))


def test_ops_start_at_release_and_end_at_collect_on_their_layers() -> None:
    inst = line_instance({0: 0, 4: 10, 10: 7, 18: 50}, {0: 0, 4: 3, 10: 9, 18: 0, 25: 0})
    res = solve_coupled(inst, solver="milp-mtz")
    assert res.uav_walk[0] == "a0" and res.uav_walk[-1] == "a18"
    assert res.ugv_walk[0] == "g0" and res.ugv_walk[-1] == "g18"
    assert res.uav_reward == 67 and res.ugv_reward == 12
    assert res.objective == 79
    assert res.uav_time_s == pytest.approx(res.uav_length_m / inst.v_uav)
    assert validate_coupled(inst, res).ok


def test_fallback_towards_max_gain_ground_node() -> None:
    inst = line_instance({0: 0, 25: 40}, {0: 0, 4: 0, 25: 0, 30: 200})
    res = solve_coupled(inst, solver="greedy")
    assert res.fallback and res.collect is None and res.uav_walk == ()
    assert res.ugv_walk[-1] == "g30" and res.stats["fallback_reason"] == "ground"
    assert res.ugv_reward == 200 and res.uav_reward == 0
    assert validate_coupled(inst, res).ok


def test_fallback_towards_projection_of_max_gain_air_node() -> None:
    inst = line_instance({0: 0, 25: 400}, {0: 0, 4: 0, 25: 0, 30: 200})
    res = solve_coupled(inst, solver="greedy")
    assert res.fallback and res.ugv_walk == ("g0", "g4", "g25")
    assert res.stats["fallback_reason"] == "air" and res.stats["fallback_node"] == "a25"
    assert validate_coupled(inst, res).ok


def test_fallback_air_node_without_projection_goes_to_nearest_ground_node() -> None:
    # u13 has no projection: the UGV drives to the ground node nearest (x, y) = (13, 0.5).
    inst = line_instance({0: 0, 25: 40}, {0: 0, 4: 0, 12: 0, 25: 0}, unprojected={13: 900})
    res = solve_coupled(inst, solver="greedy")
    assert res.fallback and res.ugv_walk[-1] == "g12"
    assert res.stats["fallback_node"] == "u13"
    assert validate_coupled(inst, res).ok


def test_fallback_stays_when_no_gain_anywhere() -> None:
    inst = line_instance({0: 0, 25: 0}, {0: 0, 4: 0, 25: 0})
    res = solve_coupled(inst, solver="greedy")
    assert res.fallback and res.ugv_walk == ("g0",) and res.uav_walk == ()
    assert res.objective == 0 and res.stats["fallback_reason"] == "stay"
    assert validate_coupled(inst, res).ok


@pytest.mark.parametrize("coupling", ["joint", "exhaustive"])
def test_fallback_applies_to_exact_couplings(coupling: str) -> None:
    inst = line_instance({0: 0, 25: 400}, {0: 0, 4: 0, 25: 0, 30: 200})
    res = solve_coupled(inst, coupling=coupling, solver="milp-mtz")
    assert res.fallback and res.ugv_walk[-1] == "g25" and res.coupling == coupling
    assert validate_coupled(inst, res).ok


def test_collect_at_release_is_a_closed_tour() -> None:
    inst = line_instance({0: 5, 4: 10}, {0: 0, 4: 7}, candidates=("a0",))
    for coupling in ("utility", "joint", "exhaustive"):
        res = solve_coupled(inst, coupling=coupling, solver="milp-mtz")
        assert res.collect == ("g0", "a0")
        assert res.uav_walk == ("a0", "a4", "a0") and res.ugv_walk == ("g0", "g4", "g0")
        assert res.objective == 22
        assert validate_coupled(inst, res).ok


def test_result_round_trips_through_dict() -> None:
    inst = line_instance({0: 0, 4: 10, 18: 50}, GROUND)
    res = solve_coupled(inst, solver="greedy")
    back = CoupledResult.from_dict(res.to_dict())
    assert back == res
    assert "collect" in res.summary()


def test_options_reach_the_op_solver_and_bad_coupling_is_refused() -> None:
    inst = line_instance({0: 0, 4: 10, 18: 50}, GROUND)
    res = solve_coupled(inst, solver="grasp", iterations=3, seed=1)
    assert res.status is Status.FEASIBLE and validate_coupled(inst, res).ok
    with pytest.raises(ValueError, match="coupling"):
        solve_coupled(inst, coupling="pairwise")
    with pytest.raises(TypeError):
        solve_coupled(inst.uav_op("a4"))  # type: ignore[arg-type]
