"""Mission clocks: planning is charged in CPU time, the initial scan its duration, and the
mission-time cut-off stops sensing and counting."""

import pytest

pytest.importorskip("open3d")

from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.metrics import explored_at
from eace_opt.exploration.mission import Mission
from eace_opt.exploration.plan import TourPlan
from eace_opt.robots import MissionParams


@pytest.fixture(scope="module")
def world():
    from eace_opt.exploration.worlds import make_world

    return make_world(3)


class FakeClock:
    """A sleep-free stand-in for the ``time`` module: both clocks move only when told."""

    def __init__(self) -> None:
        self.wall = 100.0
        self.cpu = 10.0

    def perf_counter(self) -> float:
        return self.wall

    def process_time(self) -> float:
        return self.cpu

    def advance(self, wall: float, cpu: float) -> None:
        self.wall += wall
        self.cpu += cpu


@pytest.mark.parametrize(("wall", "cpu"), [(0.6, 0.0), (0.25, 0.25), (0.1, 0.3)])
def test_planning_is_charged_its_cpu_time_not_its_wall_time(world, monkeypatch, wall, cpu):
    """A planner that waits (wall time, no CPU) costs no mission time; one that computes is
    charged exactly its CPU time, even when its threads exceed the wall time."""
    m = Mission(world, MissionConfig(method="ours", seed=0))
    m.initial_scan()
    clock = FakeClock()
    monkeypatch.setattr("eace_opt.exploration.mission.time", clock)

    def planner(_ctx) -> TourPlan:
        clock.advance(wall, cpu)
        return TourPlan("idle")

    comp_before, wall_before = m.clocks.comp_s, m.clocks.comp_wall_s
    rec = m.tour(planner)
    assert rec.comp_breakdown_s["plan"] == pytest.approx(cpu, abs=1e-12)
    assert rec.comp_s == pytest.approx(cpu, abs=1e-12)
    assert m.clocks.comp_s - comp_before == pytest.approx(cpu, abs=1e-12)
    assert m.clocks.comp_wall_s - wall_before == pytest.approx(wall, abs=1e-12)
    assert rec.info["comp_wall_s"] == pytest.approx(wall, abs=1e-12)


def test_initial_scan_is_charged_its_duration(world):
    cfg = MissionConfig(method="ours", seed=0)
    m = Mission(world, cfg)
    m.initial_scan()
    climb = (m.start_air[2] - m.geometry.land_z) / cfg.uav.speed_mps
    assert m.clocks.active_s == pytest.approx(2 * climb + 360.0 / cfg.scan_yaw_rate_dps)
    assert m.clocks.active_s > 12.0
    assert m.prologue is not None and m.prologue.end_s == pytest.approx(m.clocks.active_s)
    assert all(c.ok for c in m.prologue_checks)
    slow = Mission(world, cfg.replace(scan_yaw_rate_dps=15.0))
    slow.initial_scan()
    assert slow.clocks.active_s == pytest.approx(m.clocks.active_s + 12.0)


def test_nothing_counts_after_the_cut_off(world):
    cut = 45.0
    cfg = MissionConfig(method="ours", seed=0, mission=MissionParams(max_mission_time_s=cut))
    res = Mission(world, cfg).run()
    assert res.stop_reason == "time limit"
    last = res.tours[-1]
    assert last.trajectory is not None and last.trajectory.truncated
    assert last.trajectory.end_s <= cut + 1e-9
    assert res.trace[-1].active_s + res.trace[-1].charge_s + res.trace[-1].comp_s <= cut + 1e-6
    at_cut = explored_at(res.trace, cut)
    assert all(p.explored == at_cut for p in res.trace if p.mission_s > cut)
    assert res.metrics().final_explored_pct == pytest.approx(100.0 * at_cut)
    assert res.violations == 0, [c for c in res.all_checks() if not c.ok]
