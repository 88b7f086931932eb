"""``eace solve``: table and JSON output, route ids, solution files, option checks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eace_opt.cli import main
from eace_opt.io import read_instance, read_solution, result_from_dict
from eace_opt.validation import validate

KEYS = {"instance", "solver", "status", "objective", "bound", "gap", "runtime_s", "length", "route"}


def _json_lines(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def test_json_lines_one_per_instance(io_data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    names = ("classic_tiny.txt", "tiny_euc.oplib", "tiny_roadmap.json")
    files = [io_data / name for name in names]
    code = main(["solve", *map(str, files), "--solver", "milp-mtz", "--format", "json"])
    assert code == 0
    rows = _json_lines(capsys.readouterr().out)
    assert len(rows) == 3
    for row, path in zip(rows, files, strict=True):
        assert set(row) >= KEYS
        assert row["status"] == "optimal" and row["gap"] == 0.0
        inst = read_instance(path)
        assert validate(inst, row["route"]).ok
        assert row["objective"] == validate(inst, row["route"]).objective
    assert rows[0]["route"][0] == 0 and rows[0]["route"][-1] == 1
    assert rows[1]["route_ids"] == [read_instance(files[1]).node_ids[i] for i in rows[1]["route"]]
    assert "route_ids" not in rows[0]
    assert rows[2]["walk"][0] == 0 and rows[2]["walk"][-1] == "b"


def test_table_output(io_data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", str(io_data / "tiny_euc.oplib"), "--solver", "greedy"]) == 0
    out = capsys.readouterr().out
    assert "tiny_euc" in out and "greedy" in out and "feasible" in out
    assert "tiny_euc: route 1" in out  # OPLib routes are shown with the file's ids


def test_infeasible_budget_is_a_result_not_an_error(
    io_data: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = str(io_data / "classic_infeasible_budget.txt")
    assert main(["solve", path, "--solver", "greedy", "--format", "json"]) == 0
    (row,) = _json_lines(capsys.readouterr().out)
    assert row["status"] == "infeasible" and row["route"] == []
    assert "exceeds the budget" in row["message"]


def test_output_dir_writes_solutions_and_never_overwrites(
    io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inst_path = io_data / "tiny_euc.oplib"
    args = ["solve", str(inst_path), "--solver", "milp-mtz", "--output", str(tmp_path)]
    assert main(args) == 0
    sol = tmp_path / "tiny_euc.solution.json"
    data = read_solution(sol)
    assert data["instance"] == "tiny_euc" and "route_ids" in data
    inst = read_instance(inst_path)
    assert validate(inst, result_from_dict(data, inst)).ok
    before = sol.read_text()
    capsys.readouterr()
    assert main([*args, "--solver", "greedy"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "exists" in err and "--force" in err
    assert sol.read_text() == before
    assert main([*args, "--solver", "greedy", "--force"]) == 0
    assert read_solution(sol)["solver"] == "greedy"


def test_same_seed_same_output(io_data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = str(io_data / "classic_tiny.txt")
    outs = []
    for _ in range(2):
        assert main(["solve", path, "--solver", "greedy", "--seed", "3", "--format", "json"]) == 0
        (row,) = _json_lines(capsys.readouterr().out)
        outs.append((row["route"], row["objective"]))
    assert outs[0] == outs[1]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--solver", "nope"], "unknown solver 'nope'"),
        (["--solver", "greedy", "--backend", "scipy"], "has no option 'backend'"),
        (["--solver", "milp-mtz", "--set", "colour=red"], "has no option 'colour'"),
        (["--solver", "milp-mtz", "--set", "junk"], "expected KEY=VALUE"),
        (["--solver", "greedy", "--time-limit", "0"], "--time-limit: 0 must be a positive"),
        (["--solver", "greedy", "--seed", "-3"], "--seed: -3 must be >= 0"),
    ],
)
def test_bad_options_exit_2_with_one_line(
    io_data: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    assert main(["solve", str(io_data / "classic_tiny.txt"), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_backend_and_options_pass_through(
    io_data: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = str(io_data / "classic_tiny.txt")
    code = main(
        [
            "solve",
            path,
            "--solver",
            "milp-mtz",
            "--backend",
            "scipy",
            "--set",
            "mip_rel_gap=0",
            "--format",
            "json",
        ]
    )
    assert code == 0
    (row,) = _json_lines(capsys.readouterr().out)
    assert row["solver"] == "milp-mtz/scipy" and row["status"] == "optimal"


def test_clashing_instance_names_are_refused(
    io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = str(io_data / "classic_tiny.txt")
    assert main(["solve", path, path, "--solver", "greedy", "--output", str(tmp_path)]) == 2
    assert "two instances are named" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
