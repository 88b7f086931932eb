"""plan_ours with the couplings beyond the paper's: ``value`` and ``joint`` in the loop."""

from __future__ import annotations

import pytest

from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.planners import plan_ours
from eace_opt.pair import Pair
from eace_opt.roadmap.layers import UAV, UGV
from eace_opt.roadmap.prm import DualLayerPRM

from .test_planners import TEST_UAV, FakeContext, _edge, _node


def _fork() -> tuple[DualLayerPRM, dict[str, int]]:
    """A1 (reward 10) above G1 and A2 (reward 1) above G2, 1 m either side of the release;
    G2 carries a ground gain of 50. eq. (1) collects at A1, where the UGV gains nothing."""
    prm = DualLayerPRM(uav=TEST_UAV)
    n = {"G0": _node(prm, UGV, 0, 0), "G1": _node(prm, UGV, 1, 0)}
    n["G2"] = _node(prm, UGV, -1, 0, 50.0)
    n["A0"] = _node(prm, UAV, 0, 0)
    n["A1"] = _node(prm, UAV, 1, 0, 10.0)
    n["A2"] = _node(prm, UAV, -1, 0, 1.0)
    for a, b in (("0", "1"), ("0", "2")):
        _edge(prm, UGV, n["G" + a], n["G" + b])
        _edge(prm, UAV, n["A" + a], n["A" + b])
    for i in "012":
        prm.projection[n[f"A{i}"]] = n[f"G{i}"]
    return prm, n


def _ctx(coupling: str) -> tuple[FakeContext, dict[str, int]]:
    prm, n = _fork()
    cfg = MissionConfig(method="ours", solver="grasp", coupling=coupling, uav=TEST_UAV)
    m = FakeContext(prm, cfg, ugv_node=n["G0"], uav_node=n["A0"], cands=(n["A1"], n["A2"]))
    return m, n


def test_utility_collects_where_eq_1_points() -> None:
    m, n = _ctx("utility")
    plan = plan_ours(m)
    assert plan.collect == Pair(n["G1"], n["A1"])
    assert plan.planned_uav_gain + plan.planned_ugv_gain == pytest.approx(11.0)
    assert "coupling" not in plan.info  # the paper's record is unchanged


@pytest.mark.parametrize("coupling", ["value", "joint"])
def test_value_and_joint_collect_where_both_robots_gain(coupling: str) -> None:
    m, n = _ctx(coupling)
    plan = plan_ours(m)
    assert plan.kind == "coupled"
    assert plan.collect == Pair(n["G2"], n["A2"])
    assert plan.ugv_walk == (n["G0"], n["G2"])
    assert plan.planned_uav_gain == pytest.approx(11.0)  # A1 and back, then A2
    assert plan.planned_ugv_gain == pytest.approx(50.0)
    assert plan.info["coupling"] == coupling
    assert m.seeds == [0]
    if coupling == "joint":
        assert plan.info["gap"] == pytest.approx(0.0)
        assert plan.info["bound"] == pytest.approx(61.0)


def test_mission_config_checks_the_coupling() -> None:
    with pytest.raises(ValueError, match="coupling must be one of"):
        MissionConfig(coupling="best")
    with pytest.raises(ValueError, match="coupling_time_limit"):
        MissionConfig(coupling="joint", coupling_time_limit=0.0)
    assert MissionConfig(coupling="value").to_dict()["coupling"] == "value"
    with pytest.raises(ValueError, match="lookahead needs coupling 'value'"):
        MissionConfig(lookahead=1.0)
    with pytest.raises(ValueError, match="lookahead"):
        MissionConfig(coupling="value", lookahead=1.0, lookahead_m=0.0)
    cfg = MissionConfig(coupling="value", lookahead=0.5, lookahead_m=3.0).to_dict()
    assert (cfg["lookahead"], cfg["lookahead_m"]) == (0.5, 3.0)


@pytest.mark.parametrize("coupling", ["value", "joint"])
def test_short_env3_mission_keeps_every_invariant(coupling: str) -> None:
    pytest.importorskip("open3d")
    from eace_opt.exploration.mission import Mission
    from eace_opt.exploration.worlds import make_world
    from eace_opt.robots import MissionParams

    cfg = MissionConfig(
        coupling=coupling,
        coupling_time_limit=0.5,
        mission=MissionParams(max_mission_time_s=300.0),
        max_tours=3,
    )
    res = Mission(make_world(3), cfg).run()
    assert res.violations == 0, [c for t in res.tours for c in t.violations]
    coupled = [t for t in res.tours if t.kind == "coupled"]
    assert coupled and all(t.info["coupling"] == coupling for t in coupled)
    for t in coupled:
        if coupling == "value":
            assert t.planned_uav_gain + t.planned_ugv_gain >= t.info["utility_objective"]
        else:
            assert t.info["bound"] >= t.planned_uav_gain + t.planned_ugv_gain - 1e-9


def test_cli_passes_the_lookahead_and_refuses_it_without_value(tmp_path, mission_parser) -> None:
    from eace_opt.cli import main
    from eace_opt.cli.explore import config_from_args

    assert main(["explore", "--env", "3", "--lookahead", "1", "--out", str(tmp_path / "a")]) == 2
    assert not (tmp_path / "a").exists() or not any((tmp_path / "a").iterdir())
    parser = mission_parser
    for cmd in (["explore", "--env", "3"], ["experiment"]):
        extra = ["--coupling", "value", "--lookahead", "0.5", "--lookahead-m", "3"]
        cfg = config_from_args(parser.parse_args([*cmd, *extra, "--out", str(tmp_path)]))
        assert (cfg.coupling, cfg.lookahead, cfg.lookahead_m) == ("value", 0.5, 3.0)
        with pytest.raises(SystemExit):
            parser.parse_args([*cmd, "--lookahead", "-1", "--out", str(tmp_path)])
