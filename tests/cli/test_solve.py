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
        (["--solver", "greedy", "--time-limit", "0"], "--time-limit: 0 must be a finite number"),
        (["--solver", "greedy", "--time-limit", "inf"], "--time-limit: inf must be a finite"),
        (["--solver", "greedy", "--time-limit", "nan"], "--time-limit: nan must be a finite"),
        (["--solver", "greedy", "--time-limit", "-1"], "--time-limit: -1 must be a finite"),
        (["--solver", "greedy", "--time-limit", "abc"], "--time-limit: 'abc' is not a number"),
        (["--solver", "greedy", "--seed", "-3"], "--seed: -3 must be an integer >= 0"),
        (["--solver", "grasp", "--set", "iterations=-5"], "iterations: must be an integer >= 0"),
        (["--solver", "grasp", "--set", "iterations=abc"], "iterations: must be an integer"),
        (["--solver", "grasp", "--set", "alpha=2"], "alpha must be in [0, 1]"),
        (["--solver", "grasp", "--set", "stop=xyz"], "stop: must be a StoppingCriterion"),
        (["--solver", "milp-gsec", "--set", "mip_rel_gap=-1"], "mip_rel_gap: must be a finite"),
        (["--solver", "milp-gsec", "--backend", "nope"], "--backend: unknown MILP backend 'nope'"),
        (["--solver", "milp-mtz", "--set", "warm_start=x"], "warm_start: must be one of auto"),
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


@pytest.mark.parametrize(
    ("name", "written"),
    [
        ("../../x", "_.._x.solution.json"),
        ("/tmp/eace-escape", "_tmp_eace-escape.solution.json"),
        ("a\u0000b", "a_b.solution.json"),
        ("a\nb", "a_b.solution.json"),
        ("", "case.solution.json"),
        ("...", "case.solution.json"),
        (".hidden", "hidden.solution.json"),
    ],
)
def test_output_file_names_stay_inside_the_output_folder(
    name: str, written: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    inst = {
        "format": "eace-op", "version": 1, "kind": "coordinates", "name": name,
        "coords": [[0, 0], [1, 0], [1, 1], [0, 1]], "rewards": [0, 3, 4, 5],
        "start": 0, "end": 0, "budget": 4,
    }  # fmt: skip
    path = work / "case.json"
    path.write_text(json.dumps(inst))
    out = work / "out"
    assert main(["solve", str(path), "--solver", "greedy", "--output", str(out)]) == 0
    files = [p for p in tmp_path.rglob("*") if p.is_file() and p != path]
    assert files == [out / written]


def test_output_that_is_a_file_is_refused_before_solving(
    io_data: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("solved although the output folder is a file")

    monkeypatch.setattr("eace_opt.cli.solve.solve", never)
    afile = tmp_path / "afile"
    afile.write_text("x")
    argv = ["solve", str(io_data / "classic_tiny.txt"), "--output", str(afile)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "is a file, not a folder" in err and err.count("\n") == 1
    assert main([*argv[:2], "--output", str(afile / "sub")]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


def test_bad_options_are_refused_before_any_instance_is_solved(
    io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    argv = ["solve", str(io_data / "classic_tiny.txt"), str(io_data / "tiny_euc.oplib")]
    assert main([*argv, "--solver", "grasp", "--set", "alpha=2", "--output", str(out)]) == 2
    assert not out.exists()
