"""``eace validate``: exit 0 when feasible, 1 listing every violation, 2 on bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eace_opt.cli import main


def _write(path: Path, data: object) -> str:
    path.write_text(json.dumps(data))
    return str(path)


def test_feasible_solution_exits_0(
    io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inst = str(io_data / "classic_tiny.txt")
    assert main(["solve", inst, "--solver", "milp-mtz", "--output", str(tmp_path)]) == 0
    capsys.readouterr()
    assert main(["validate", inst, str(tmp_path / "classic_tiny.solution.json")]) == 0
    assert "feasible" in capsys.readouterr().out


def test_every_violation_is_listed(
    io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inst = str(io_data / "classic_tiny.txt")
    # starts at 2, ends at 5, visits 3 twice, too long, false objective and length
    sol = _write(
        tmp_path / "bad.json",
        {"route": [2, 3, 5, 3, 5], "objective": 1000, "length": 1.0, "status": "feasible"},
    )
    assert main(["validate", inst, sol]) == 1
    out = capsys.readouterr().out
    for fragment in (
        "starts at 2",
        "ends at 5",
        "more than once",
        "exceeds the budget",
        "reported objective",
        "reported length",
    ):
        assert fragment in out
    assert out.count("  - ") == 6


def test_route_ids_and_ea4op_sol_files(
    io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inst = str(io_data / "tiny_euc.oplib")
    assert main(["validate", inst, _write(tmp_path / "a.json", {"route_ids": [1, 5, 1]})]) == 0
    assert main(["validate", inst, _write(tmp_path / "b.json", {"route_ids": [1, 3, 1]})]) == 1
    sol = tmp_path / "c.sol"
    sol.write_text("NAME : tiny\nNODE_SEQUENCE_SECTION\n1\n5\n-1\nEOF\n")
    assert main(["validate", inst, str(sol)]) == 0
    out = capsys.readouterr().out
    assert "exceeds the budget" in out


def test_roadmap_walk_is_checked(
    io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inst = str(io_data / "tiny_roadmap.json")
    assert main(["solve", inst, "--solver", "milp-mtz", "--output", str(tmp_path)]) == 0
    sol = tmp_path / "tinyr.solution.json"
    assert main(["validate", inst, str(sol)]) == 0
    data = json.loads(sol.read_text())
    data["walk"] = [0, "b"]  # not a roadmap edge
    assert main(["validate", inst, _write(tmp_path / "w.json", data)]) == 1
    assert "is not a roadmap edge" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("solution", "message"),
    [
        ('{"objective": 3}', "field 'route': missing"),
        ('{"route": [0, "x"]}', "integer indices"),
        ("{not json", "invalid JSON"),
        ('{"route_ids": [1, 99, 1]}', "unknown node id 99"),
    ],
)
def test_bad_solution_files_exit_2(
    io_data: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    solution: str,
    message: str,
) -> None:
    sol = tmp_path / "s.json"
    sol.write_text(solution)
    assert main(["validate", str(io_data / "tiny_euc.oplib"), str(sol)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(sol) in err and err.count("\n") == 1


def test_an_infeasible_claim_is_checked(
    io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inst = str(io_data / "classic_infeasible_budget.txt")
    assert main(["solve", inst, "--solver", "greedy", "--output", str(tmp_path)]) == 0
    sol = str(tmp_path / "classic_infeasible_budget.solution.json")
    capsys.readouterr()
    assert main(["validate", inst, sol]) == 0
    assert "infeasible claim confirmed" in capsys.readouterr().out
    claim = json.loads(Path(sol).read_text())
    Path(sol).write_text(json.dumps({**claim, "instance": "classic_tiny"}))
    assert main(["validate", str(io_data / "classic_tiny.txt"), sol]) == 1
    assert "fits the budget" in capsys.readouterr().out
