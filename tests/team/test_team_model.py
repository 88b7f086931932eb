"""The team OP in the one data model: ``vehicles`` on the instance, one route per vehicle in
the result, formats that carry both, single-vehicle solvers that refuse a team clearly."""

from __future__ import annotations

import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from eace_opt.errors import InstanceFormatError, InvalidInstanceError, InvalidParameterError
from eace_opt.instance import OPInstance
from eace_opt.io import (
    detect_format,
    instance_to_dict,
    read_instance,
    read_solution,
    result_from_dict,
    write_instance,
    write_solution,
)
from eace_opt.io.top import read_top, write_top
from eace_opt.result import Result, Status
from eace_opt.solvers import solve
from eace_opt.validation import validate

TOP_TEXT = "n 5\r\nm 2\r\ntmax 5\r\n0\t0\t0\r\n1\t1\t5\r\n1\t-1\t7\r\n3\t0\t2\r\n4\t0\t0\r\n"


@pytest.fixture
def top_file(tmp_path: Path) -> Path:
    path = tmp_path / "p0.2.a.txt"
    path.write_bytes(TOP_TEXT.encode())
    return path


def test_the_chao_file_reads_with_start_first_and_end_last(top_file: Path) -> None:
    assert detect_format(top_file) == "top"
    inst = read_instance(top_file)
    assert isinstance(inst, OPInstance)
    assert (inst.num_nodes, inst.vehicles, inst.budget) == (5, 2, 5.0)
    assert (inst.start, inst.end, inst.is_team) == (0, 4, True)
    assert inst.rewards.tolist() == [0, 5, 7, 2, 0]
    assert inst.dist[0, 4] == 4.0 and inst.name == "p0.2.a"


def test_top_write_then_read_gives_the_same_instance(top_file: Path, tmp_path: Path) -> None:
    inst = read_top(top_file)
    out = write_instance(inst, tmp_path / "again.txt")
    assert detect_format(out) == "top"
    back = read_top(out)
    assert back.vehicles == 2 and back.budget == inst.budget
    assert np.array_equal(back.coords, inst.coords) and np.array_equal(back.rewards, inst.rewards)
    with pytest.raises(InvalidInstanceError, match="open paths"):
        write_top(inst.replace(end=0), tmp_path / "tour.txt")


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("n 3\nm 2\n0 0 0\n1 1 1\n2 2 0\n", 3, "tmax <number>"),
        ("n 3\nk 2\ntmax 4\n0 0 0\n1 1 1\n2 2 0\n", 2, "m <number>"),
        ("n 4\nm 2\ntmax 4\n0 0 0\n1 1 1\n2 2 0\n", 6, "n says 4 points"),
        ("n 3\nm 0\ntmax 4\n0 0 0\n1 1 1\n2 2 0\n", 2, "at least 1"),
        ("n 3\nm 2\ntmax -4\n0 0 0\n1 1 1\n2 2 0\n", 3, "negative"),
        ("n 3\nm 2\ntmax 4\n0 0 0\n1 1\n2 2 0\n", 5, "3 fields"),
        ("n 3\nm 2\ntmax 4\n0 0 0\n1 1 -1\n2 2 0\n", 5, "score"),
        ("n 3\nm 2.5\ntmax 4\n0 0 0\n1 1 1\n2 2 0\n", 2, "not an integer"),
    ],
)
def test_bad_top_files_give_one_line_naming_the_line(
    tmp_path: Path, text: str, line: int, message: str
) -> None:
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(InstanceFormatError, match=message) as err:
        read_top(path)
    assert err.value.line == line and "\n" not in str(err.value)


def test_vehicles_are_validated_on_the_instance() -> None:
    base = OPInstance.from_coords([[0, 0], [1, 0], [2, 0]], [0, 1, 0], end=2, budget=5)
    assert base.vehicles == 1 and not base.is_team
    assert base.replace(vehicles=3).vehicles == 3
    for bad in (0, -1, True, 2.5, "2"):
        with pytest.raises(InvalidInstanceError, match="vehicles"):
            base.replace(vehicles=bad)
    g = nx.path_graph(3)
    nx.set_edge_attributes(g, 1.0, "weight")
    road = OPInstance.from_roadmap(g, {1: 2.0}, start=0, end=2, budget=5)
    with pytest.raises(InvalidInstanceError, match="roadmap instances have one vehicle"):
        road.replace(vehicles=2)


def test_json_carries_vehicles_and_single_vehicle_files_are_unchanged(tmp_path: Path) -> None:
    one = OPInstance.from_coords([[0, 0], [1, 0], [2, 0]], [0, 1, 0], end=2, budget=5)
    assert "vehicles" not in instance_to_dict(one)
    team = one.replace(vehicles=3)
    path = write_instance(team, tmp_path / "team.json")
    assert json.loads(path.read_text())["vehicles"] == 3
    back = read_instance(path)
    assert isinstance(back, OPInstance) and back.vehicles == 3
    data = json.loads(path.read_text())
    data["vehicles"] = 0
    (tmp_path / "bad.json").write_text(json.dumps(data))
    with pytest.raises(InstanceFormatError, match="vehicles"):
        read_instance(tmp_path / "bad.json")


def test_classic_files_with_several_paths_are_team_instances(tmp_path: Path) -> None:
    path = tmp_path / "two.txt"
    path.write_text("6 2\n0 0 0\n4 0 0\n1 1 5\n")
    inst = read_instance(path)
    assert isinstance(inst, OPInstance) and inst.vehicles == 2
    out = write_instance(inst, tmp_path / "again.txt")
    assert out.read_text().splitlines()[0] == "6\t2"


def test_team_result_recounts_shared_rewards_once(top_file: Path) -> None:
    inst = read_top(top_file)
    res = Result.from_routes(
        inst, [(0, 1, 4), (0, 2, 3, 4)], status=Status.FEASIBLE, solver="hand", runtime_s=0.0
    )
    assert res.is_team and res.route == () and res.is_feasible
    assert res.objective == 14.0
    assert res.length == pytest.approx(
        inst.route_length((0, 1, 4)) + inst.route_length((0, 2, 3, 4))
    )
    assert validate(inst, res).ok
    assert "route 2" in res.summary()
    single = Result.from_route(
        inst.replace(vehicles=1), (0, 1, 4), status=Status.FEASIBLE, solver="x", runtime_s=0.0
    )
    assert single.routes == ((0, 1, 4),) and not single.is_team and "routes" not in single.to_dict()


def test_team_solutions_round_trip_through_json(top_file: Path, tmp_path: Path) -> None:
    inst = read_top(top_file)
    res = Result.from_routes(
        inst, [(0, 1, 4), (0, 2, 4)], status=Status.FEASIBLE, solver="hand", runtime_s=0.0
    )
    path = write_solution(res, tmp_path / "sol.json", instance=inst)
    data = read_solution(path)
    assert data["routes"] == [[0, 1, 4], [0, 2, 4]] and data["route"] == []
    again = result_from_dict(data, inst, path=path)
    assert isinstance(again, Result) and again.routes == res.routes
    assert validate(inst, again).ok
    bare = result_from_dict({"routes": [[0, 1, 4], [0, 2, 4]]}, inst)
    assert bare == [[0, 1, 4], [0, 2, 4]] and validate(inst, bare).ok
    (tmp_path / "bad.json").write_text(json.dumps({"routes": [[0, "a", 4]]}))
    with pytest.raises(InstanceFormatError, match="routes"):
        read_solution(tmp_path / "bad.json")


def test_single_vehicle_solvers_refuse_a_team_in_one_line(top_file: Path) -> None:
    inst = read_top(top_file)
    for solver in ("grasp", "greedy", "milp-gsec"):
        with pytest.raises(InvalidParameterError, match="2 vehicles") as err:
            solve(inst, solver)
        assert "\n" not in str(err.value) and err.value.field == "vehicles"
    assert solve(inst.replace(vehicles=1), "greedy").is_feasible


def test_cli_refuses_a_team_instance_for_a_single_vehicle_solver(top_file: Path, capsys) -> None:
    from eace_opt.cli import main

    assert main(["solve", str(top_file), "--solver", "grasp"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "2 vehicles" in err[0], err


def test_all_chao_top_files_read_as_the_table_says() -> None:
    from eace_opt.io.benchmarks import load_top_best_known, top_benchmark_dir

    root = top_benchmark_dir()
    if root is None:
        pytest.skip("team orienteering folder not found: ../shared/benchmarks/top")
    table = load_top_best_known(root)
    assert len(table) == 387
    for rel, row in table.items():
        inst = read_top(root / rel)
        assert (inst.num_nodes, inst.vehicles, inst.budget) == (row.n_nodes, row.vehicles, row.tmax)
        assert inst.start == 0 and inst.end == inst.num_nodes - 1
        assert inst.rewards[0] == inst.rewards[-1] == 0
        assert row.best_known <= inst.rewards.sum()
        if row.proven_optimal:  # the trivial ones: no point but start and end within reach
            inner = range(1, inst.num_nodes - 1)
            assert row.best_known == 0
            assert all(not inst.fits(inst.from_start[k] + inst.to_end[k]) for k in inner)


def test_no_single_vehicle_bound_is_claimed_for_a_team(top_file: Path, tmp_path: Path) -> None:
    from eace_opt.compare import compare
    from eace_opt.solvers.bounds import lp_bound

    inst = read_top(top_file)
    with pytest.raises(ValueError, match="several vehicles"):
        lp_bound(inst)
    report = compare(
        [inst], ["grasp-top"], time_limit=None, seeds=1, options={"grasp-top": {"iterations": 5}}
    )
    (summary,) = report.instances
    assert summary.bound is None
