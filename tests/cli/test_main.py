"""The ``eace`` entry point: bad input gives one line and exit 2, ``--debug`` a traceback."""

from __future__ import annotations

import csv
import sys
import types
from pathlib import Path

import pytest

from eace_opt.cli import COMMANDS, build_parser, main

DATA = Path(__file__).parents[1] / "data" / "io"
CASES = list(csv.DictReader((DATA / "bad_inputs.csv").open(encoding="utf-8")))


@pytest.mark.parametrize("case", CASES, ids=[c["file"] for c in CASES])
@pytest.mark.parametrize("command", ["solve", "validate"])
def test_bad_input_is_one_line_exit_2(
    case: dict[str, str], command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = DATA / case["file"]
    argv = ["solve", str(path), "--solver", "greedy"]
    if command == "validate":
        sol = tmp_path / "s.json"
        sol.write_text('{"route": [0, 1]}')
        argv = ["validate", str(path), str(sol)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    where = f"{path}:{case['line']}:" if case["line"] else f"{path}:"
    assert captured.err.startswith(f"eace: error: {where}")
    assert case["message"] in captured.err
    assert captured.err.count("\n") == 1 and "Traceback" not in captured.err
    assert captured.out == ""


def test_debug_shows_the_traceback(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--debug", "solve", str(DATA / "empty.txt")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.rstrip().endswith("empty file")


def test_missing_file_and_no_command(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["solve", str(tmp_path / "none.txt")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main([]) == 2
    assert "usage" in capsys.readouterr().err


def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve"]) == 2
    assert main(["solve", "x", "--format", "xml"]) == 2
    assert main(["--version"]) == 0


def test_available_commands_are_registered() -> None:
    parser = build_parser()
    choices = parser._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    assert {"solve", "validate", "solvers"} <= set(choices) <= set(COMMANDS)


def test_a_command_with_a_missing_optional_dependency_is_reported(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def broken_import(name: str) -> types.ModuleType:
        if name == "eace_opt.cli.explore":
            raise ModuleNotFoundError("No module named 'open3d'", name="open3d")
        return real_import(name)

    real_import = __import__("importlib").import_module
    monkeypatch.setattr("eace_opt.cli.importlib.import_module", broken_import)
    monkeypatch.delitem(sys.modules, "eace_opt.cli.explore", raising=False)
    assert main(["solvers", "--format", "json"]) == 0
    capsys.readouterr()
    assert main(["explore", "--env", "1"]) == 2
    err = capsys.readouterr().err
    assert "needs the optional package 'open3d'" in err and err.count("\n") == 1
