"""Mission clocks: planning is charged in CPU time, the initial scan its duration, and the
mission-time cut-off stops sensing and counting."""

import time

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


def test_waiting_planner_costs_no_mission_time(world):
    """A planner that sleeps (wall time, no CPU) leaves the computation clock unchanged."""
    m = Mission(world, MissionConfig(method="ours", seed=0))
    m.initial_scan()

    def sleepy(_ctx) -> TourPlan:
        time.sleep(0.6)
        return TourPlan("idle")

    before = m.clocks.comp_s
    rec = m.tour(sleepy)
    assert m.clocks.comp_wall_s >= 0.6
    assert rec.info["comp_wall_s"] >= 0.6
    # construction of the roadmap costs some CPU (its threads may even exceed its wall time),
    # the planning step's 0.6 s of sleep none of it
    assert m.clocks.comp_s - before == pytest.approx(rec.comp_s)
    assert rec.comp_breakdown_s["plan"] < 0.1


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
