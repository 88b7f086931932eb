"""Coverage-aware rewards in the mission: invariants, planned gains as the tours' union,
determinism, the default left alone, and the option's validation."""

from __future__ import annotations

import pytest

pytest.importorskip("open3d")

from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.mission import Mission
from eace_opt.mapping.coverage import CoverageCache
from eace_opt.mapping.gain_cache import GainCache
from eace_opt.robots import MissionParams, UAVParams
from eace_opt.solvers.coverage import route_voxels

UAV = UAVParams(max_flight_time_s=60.0)
MISSION = MissionParams(max_mission_time_s=300.0)


def _config(rewards: str, seed: int = 0) -> MissionConfig:
    return MissionConfig(seed=seed, uav=UAV, mission=MISSION, max_tours=3, rewards=rewards)


@pytest.fixture(scope="module")
def world():
    from eace_opt.exploration.worlds import make_world

    return make_world(3)


class _Recording(Mission):
    """A mission that keeps each coupled plan's union, recomputed from its walks' sets."""

    unions: list[tuple[float, int]]

    def tour(self, planner):  # type: ignore[no-untyped-def]
        self.unions = getattr(self, "unions", [])

        def wrapped(m):  # type: ignore[no-untyped-def]
            plan = planner(m)
            if plan.kind == "coupled":
                ua = [self.gains.uav.voxels(u) for u in plan.uav_walk]
                ug = [self.gains.ugv.voxels(u) for u in plan.ugv_walk]
                union = len(route_voxels(ua + ug, range(len(ua) + len(ug))))
                self.unions.append((plan.planned_uav_gain + plan.planned_ugv_gain, union))
            return plan

        return super().tour(wrapped)


@pytest.fixture(scope="module")
def coverage(world):
    m = _Recording(world, _config("coverage"))
    return m, m.run()


def test_coverage_mission_keeps_every_invariant(coverage) -> None:
    m, res = coverage
    assert isinstance(m.gains.uav, CoverageCache) and isinstance(m.gains.ugv, CoverageCache)
    assert res.violations == 0, [c for t in res.tours for c in t.violations]
    coupled = [t for t in res.tours if t.kind == "coupled"]
    assert coupled
    for t in coupled:
        assert t.info["rewards"] == "coverage"
        assert t.info["order"] in ("uav-first", "ugv-first")
        assert t.info["planned_union"] == t.planned_uav_gain + t.planned_ugv_gain
        assert t.info["planned_union"] == max(t.info["union_uav_first"], t.info["union_ugv_first"])
        assert t.info["planned_union"] <= t.info["planned_sum"]
    assert res.config["rewards"] == "coverage"


def test_planned_gain_is_at_most_the_union_of_the_walks(coverage) -> None:
    m, _ = coverage
    assert m.unions
    for planned, walk_union in m.unions:
        # the routes' closure nodes are part of the walks, which pass more nodes
        assert 0 < planned <= walk_union


def test_coverage_missions_are_deterministic(world, coverage) -> None:
    _, res = coverage
    again = Mission(world, _config("coverage")).run()
    assert [t.uav_walk for t in again.tours] == [t.uav_walk for t in res.tours]
    assert [t.ugv_walk for t in again.tours] == [t.ugv_walk for t in res.tours]


def test_sum_is_the_default_with_plain_caches(world) -> None:
    assert MissionConfig().rewards == "sum"
    m = Mission(world, _config("sum"))
    assert type(m.gains.uav) is GainCache and type(m.gains.ugv) is GainCache
    terra = Mission(world, MissionConfig(method="terra", rewards="coverage"))
    assert type(terra.gains.uav) is GainCache


def test_option_validation() -> None:
    with pytest.raises(ValueError, match="rewards"):
        MissionConfig(rewards="max")
    with pytest.raises(ValueError, match="utility"):
        MissionConfig(rewards="coverage", coupling="joint")


def test_cli_accepts_rewards_and_refuses_other_couplings(tmp_path, mission_parser) -> None:
    from eace_opt.cli import main
    from eace_opt.cli.explore import config_from_args

    assert main(["explore", "--env", "3", "--rewards", "coverage", "--coupling", "joint",
                 "--out", str(tmp_path / "a")]) == 2  # fmt: skip
    assert not (tmp_path / "a").exists() or not any((tmp_path / "a").iterdir())
    parser = mission_parser
    for cmd in (["explore", "--env", "3"], ["experiment"]):
        args = parser.parse_args([*cmd, "--rewards", "coverage", "--out", str(tmp_path)])
        assert config_from_args(args).rewards == "coverage"
        args = parser.parse_args([*cmd, "--out", str(tmp_path)])
        assert config_from_args(args).rewards == "sum"
