"""``eace solve`` / ``eace validate`` hand coupled UAV/UGV instances to the coupled side."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eace_opt.cli import main
from eace_opt.coupled.generate import generate_coupled
from eace_opt.io import write_instance


@pytest.fixture
def coupled_file(tmp_path: Path) -> Path:
    return write_instance(generate_coupled(10, seed=2), tmp_path / "c.json")


def test_solve_and_validate_a_coupled_instance(
    coupled_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    argv = ["solve", str(coupled_file), "--solver", "greedy", "--format", "json"]
    assert main([*argv, "--output", str(out)]) == 0
    (line,) = capsys.readouterr().out.splitlines()
    row = json.loads(line)
    assert row["coupling"] == "utility" and row["status"] in ("feasible", "optimal")
    assert row["objective"] == pytest.approx(row["uav_reward"] + row["ugv_reward"])
    (sol,) = out.iterdir()
    assert main(["validate", str(coupled_file), str(sol)]) == 0
    assert "feasible" in capsys.readouterr().out


def test_a_tampered_coupled_solution_fails(
    coupled_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert main(["solve", str(coupled_file), "--solver", "greedy", "--output", str(out)]) == 0
    (sol,) = out.iterdir()
    data = json.loads(sol.read_text())
    data["objective"] += 1000
    sol.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["validate", str(coupled_file), str(sol)]) == 1
    assert "objective" in capsys.readouterr().out


def test_set_options_reach_the_op_solver_of_a_coupled_instance(
    coupled_file: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from eace_opt.coupled import utility

    seen: list[dict[str, object]] = []
    real = utility.solve_op

    def spy(op: object, solver: str, **kwargs: object) -> object:
        seen.append(dict(kwargs))
        return real(op, solver, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(utility, "solve_op", spy)
    argv = ["solve", str(coupled_file), "--coupling", "utility", "--set", "iterations=3"]
    assert main([*argv, "--format", "json"]) == 0
    assert seen and all(kw["iterations"] == 3 for kw in seen)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--coupling", "utility", "--set", "iteratons=3"], "has no option 'iteratons'"),
        (["--coupling", "utility", "--set", "alpha=2"], "alpha must be in [0, 1]"),
        (["--coupling", "joint", "--set", "iterations=3"], "joint coupling has no option"),
        (["--coupling", "joint", "--backend", "nope"], "unknown MILP backend 'nope'"),
    ],
)
def test_bad_set_on_a_coupled_instance_is_one_line(
    coupled_file: Path, extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["solve", str(coupled_file), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
