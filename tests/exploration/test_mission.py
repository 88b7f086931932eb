"""End-to-end missions on Env 3 with a reduced budget: invariants, baselines, determinism."""

import json

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.mission import Mission
from eace_opt.plotting.runs import write_mission_files
from eace_opt.robots import MissionParams, UAVParams

UAV = UAVParams(max_flight_time_s=60.0)
MISSION = MissionParams(max_mission_time_s=300.0)


@pytest.fixture(scope="module")
def world():
    from eace_opt.exploration.worlds import make_world

    return make_world(3)


def _config(method: str, seed: int = 0, tours: int = 4) -> MissionConfig:
    return MissionConfig(method=method, seed=seed, uav=UAV, mission=MISSION, max_tours=tours)


@pytest.fixture(scope="module")
def ours(world, tmp_path_factory):
    out = tmp_path_factory.mktemp("ours")
    m = Mission(world, _config("ours"), instance_dir=out / "instances")
    res = m.run()
    files = write_mission_files(res, out, occ=m.map, world=world)
    return m, res, files, out


def test_ours_runs_and_keeps_every_invariant(ours):
    m, res, _, _ = ours
    assert res.n_tours >= 1
    assert res.violations == 0, [c for t in res.tours for c in t.violations]
    names = {c.name for t in res.tours for c in t.checks}
    assert {"uav_airborne_time", "uav_collision_free", "ugv_collision_free"} <= names
    assert {"takeoff_on_carrier", "landing_on_carrier", "tour_continuity"} <= names
    coupled = [t for t in res.tours if t.kind == "coupled"]
    assert coupled, "no tour chose a collect pair"
    for t in coupled:
        assert t.uav_time_s <= UAV.max_flight_time_s + 1e-6
        assert t.ugv_time_s <= UAV.max_flight_time_s + 1e-6
        assert "rendezvous" in {c.name for c in t.checks}
        assert t.duration_s == pytest.approx(max(t.uav_time_s, t.ugv_time_s))
    # explored fraction grows and the clocks add up
    ex = [p.explored for p in res.trace]
    assert ex == sorted(ex) and ex[-1] > res.initial_explored
    last = res.trace[-1]
    assert last.mission_s == pytest.approx(last.active_s + last.comp_s + last.charge_s)
    assert m.clocks.charge_s == pytest.approx(MISSION.charge_time_s * res.n_flights)


def test_logged_trajectory_rechecked_from_the_file(ours, world):
    """The tour log in tours.json alone, with the world's boxes, gives the same verdicts."""
    from eace_opt.exploration.invariants import Limits, check_logs
    from eace_opt.exploration.trajectory import TourLog

    m, res, files, _ = ours
    log = json.loads(files["tours"].read_text())
    logs = [TourLog.from_dict(log["prologue"])]
    logs += [TourLog.from_dict(t["trajectory"]) for t in log["tours"]]
    limits = Limits.from_params(UAV, m.cfg.ugv, m.prm.params.projection_radius_m)
    again = check_logs(logs, world.boxes, limits)
    assert len(again) == len(res.all_checks("trajectory")) > 0
    assert all(c.ok for c in again), [c for c in again if not c.ok]
    assert log["checks_by_scope"]["trajectory"]["violations"] == 0
    # a pose moved into a wall of the ground truth is caught from the file
    wall = next(b for b in world.boxes if b.lo[2] <= 1.5 <= b.hi[2])
    flight = next(lg for lg in logs[1:] if lg.events)
    k = flight.uav.mode.index("air") + 1
    flight.uav.xyz[k] = [(wall.lo[i] + wall.hi[i]) / 2 for i in range(2)] + [1.5]
    bad = [c.name for c in check_logs(logs, world.boxes, limits) if not c.ok]
    assert "uav_collision_free" in bad


def test_outputs_and_saved_instances(ours):
    from eace_opt.coupled import solve_coupled
    from eace_opt.io.coupled_json import read_coupled_json

    _, res, files, out = ours
    log = json.loads(files["tours"].read_text())
    assert log["violations"] == 0 and len(log["tours"]) == len(res.tours)
    assert files["topview"].stat().st_size > 1000
    assert files["coverage"].read_text().startswith("tour,mission_s")
    saved = sorted((out / "instances").glob("tour-*.json"))
    assert saved
    inst = read_coupled_json(saved[0])
    r = solve_coupled(inst, seed=0)
    assert r.uav_time_s <= inst.max_flight_time_s + 1e-6


def test_uav_only_never_leaves_its_budget(world):
    m = Mission(world, _config("uav-only", tours=5))
    res = m.run()
    assert res.violations == 0, [c for c in res.all_checks() if not c.ok]
    names = {c.name for c in res.all_checks()}
    assert {"takeoff_on_carrier", "landing_on_carrier", "uav_airborne_time"} <= names
    flights = [t for t in res.tours if t.uav_flew]
    assert flights
    depot = flights[0].uav_walk[0]
    # The depot is the charger's rendezvous pair: its air node straight above the charger.
    assert m.depot is not None and (m.depot.ground, m.depot.air) == m.prm.anchor_pair()
    assert np.allclose(m.prm.uav_graph.nodes[depot]["pos"], m.start_air)
    assert m.depot.air == depot
    for t in flights:
        assert t.uav_time_s <= UAV.max_flight_time_s + 1e-6
        assert t.uav_walk[0] == depot and t.uav_walk[-1] == depot
        assert t.ugv_walk == [] and t.ugv_length_m == 0.0


def test_terra_ugv_idle_while_uav_flies(world):
    res = Mission(world, _config("terra", tours=4)).run()
    assert res.violations == 0
    flights = [t for t in res.tours if t.kind == "terra" and t.uav_flew]
    assert flights
    for t in flights:
        ugv, uav = t.info["ugv_window_s"], t.info["uav_window_s"]
        assert ugv[1] <= uav[0] + 1e-9  # the UGV stopped sensing/moving before take-off
        assert t.duration_s == pytest.approx(t.ugv_time_s + t.uav_time_s)
        assert t.uav_walk[0] == t.uav_walk[-1]  # closed tour back to the waiting UGV
        assert t.uav_time_s <= UAV.max_flight_time_s + 1e-6


def test_same_seed_same_mission(world):
    a = Mission(world, _config("ours", seed=3, tours=2)).run()
    b = Mission(world, _config("ours", seed=3, tours=2)).run()
    assert [t.uav_walk for t in a.tours] == [t.uav_walk for t in b.tours]
    assert [t.ugv_walk for t in a.tours] == [t.ugv_walk for t in b.tours]
    assert [p.explored for p in a.trace] == [p.explored for p in b.trace]
    assert [p.active_s for p in a.trace] == [p.active_s for p in b.trace]


@pytest.mark.parametrize("env", [1, 3])
@pytest.mark.parametrize("method", ["uav-only", "terra", "ours"])
def test_short_missions_keep_every_check(env, method):
    """Four minutes with Table I robots: every trajectory and plan check holds, carrier
    checks included (the UAV-only charger has its own rendezvous pair)."""
    from eace_opt.exploration.worlds import make_world

    cfg = MissionConfig(method=method, seed=0, mission=MissionParams(max_mission_time_s=240.0))
    res = Mission(make_world(env), cfg).run()
    checks = res.all_checks()
    assert res.violations == 0, [c for c in checks if not c.ok]
    assert sum(t.uav_flew for t in res.tours) >= 2
    flown = {c.name for t in res.tours if t.uav_flew for c in t.checks}
    assert {"takeoff_on_carrier", "landing_on_carrier", "uav_collision_free"} <= flown


def test_the_team_does_not_snap_to_a_dead_end(world):
    # a ground node sampled inside the cleared take-off volume has no edge, nor has the air
    # node above it: the team must not pick it; with an air edge it may
    from eace_opt.mapping.frontiers import heuristic_frontiers

    m = Mission(world, _config("ours"))
    m.initial_scan()
    m.prm.update(m.map, m.uav_pos, m.ugv_pos, heuristic_frontiers(m.map))
    g, air = m.prm.ugv_graph, m.prm.uav_graph
    (lone,) = m.prm.add_nodes("ugv", m.start_ground[None])
    assert g.degree(lone) == 0 and m.prm.nearest_ground(m.start_ground) == lone
    above = m.prm.air_above(lone, m.map)
    if above is not None:
        air.remove_edges_from(list(air.edges(above)))
    m.ugv_node = None
    m.after_prm_update()
    assert m.ugv_node != lone and g.degree(m.ugv_node) > 0
    if above is not None:
        other = next(a for a in air.nodes if a != above and air.degree(a) > 0)
        air.add_edge(above, other, length=1.0)
        assert m._release_ground(m.start_ground) == lone  # the UAV can leave: it may stay
        air.remove_edge(above, other)
    g.remove_edges_from(list(g.edges))
    air.remove_edges_from(list(air.edges))
    assert m._release_ground(m.start_ground) == lone  # every node a dead end: the nearest


def test_the_team_does_not_drive_through_a_mapped_obstacle_to_its_first_node(world):
    # the UGV drives straight to the node it snaps to: a voxel known occupied on the way
    # makes it take the next nearest node whose approach is clear
    from eace_opt.mapping.frontiers import heuristic_frontiers
    from eace_opt.mapping.occupancy import OCCUPIED

    m = Mission(world, _config("ours"))
    m.initial_scan()
    m.prm.update(m.map, m.uav_pos, m.ugv_pos, heuristic_frontiers(m.map))
    pos = m.start_ground
    near = m._release_ground(pos)
    target = np.asarray(m.prm.ugv_graph.nodes[near]["pos"], float)
    assert np.linalg.norm(target[:2] - pos[:2]) > 0.2
    mid = (pos + target) / 2
    mid[2] = m.geometry.ugv_body_z
    m.map.set_states(m.map.index_to_flat(m.map.world_to_index(mid[None])), int(OCCUPIED))
    assert m._approach_hits(pos, target)
    other = m._release_ground(pos)
    assert other != near
    assert not m._approach_hits(pos, np.asarray(m.prm.ugv_graph.nodes[other]["pos"], float))
