"""The ``eace`` entry point: bad input gives one line and exit 2, ``--debug`` a traceback."""

from __future__ import annotations

import csv
import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from eace_opt.cli import COMMANDS, build_parser, main
from eace_opt.errors import InvalidInstanceError, OutputExistsError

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


def _tiny(tmp_path: Path, **change: object) -> Path:
    inst = {
        "format": "eace-op",
        "version": 1,
        "kind": "coordinates",
        "name": "tiny",
        "coords": [[0, 0], [1, 0], [1, 1], [0, 1]],
        "rewards": [0, 3, 4, 5],
        "start": 0,
        "end": 0,
        "budget": 4,
        **change,
    }
    path = tmp_path / "tiny.json"
    path.write_text(json.dumps(inst))
    return path


def test_usage_errors_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", "x", "--format", "xml"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("eace: error: solve: argument --format") and err.count("\n") == 1


@pytest.mark.parametrize(
    ("exc", "code", "start"),
    [
        (RuntimeError("boom"), 3, "eace: internal error: RuntimeError: boom (run with --debug"),
        (KeyboardInterrupt(), 130, "eace: interrupted"),
        (OSError(28, "No space left on device", "/x/y"), 2, "eace: error: /x/y: "),
        (OutputExistsError("/x/y"), 2, "eace: error: /x/y: file exists"),
    ],
)
def test_every_error_is_caught_in_main(
    exc: BaseException,
    code: int,
    start: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    def fail(*args: object, **kwargs: object) -> None:
        raise exc

    monkeypatch.setattr("eace_opt.cli.solve.solve", fail)
    assert main(["solve", str(_tiny(tmp_path)), "--solver", "greedy"]) == code
    err = capsys.readouterr().err
    assert err.startswith(start) and err.count("\n") == 1 and "Traceback" not in err


def test_internal_error_with_debug_shows_the_traceback(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def fail(*args: object, **kwargs: object) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr("eace_opt.cli.solve.solve", fail)
    assert main(["--debug", "solve", str(_tiny(tmp_path)), "--solver", "greedy"]) == 3
    assert "Traceback" in capsys.readouterr().err


def test_runtime_warnings_are_not_printed_before_the_error_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def fail(*args: object, **kwargs: object) -> None:
        np.array([1e308]) * 10
        raise InvalidInstanceError("too large", field="coords")

    monkeypatch.setattr("eace_opt.cli.solve.solve", fail)
    assert main(["solve", str(_tiny(tmp_path)), "--solver", "greedy"]) == 2
    err = capsys.readouterr().err
    assert err == "eace: error: coords: too large\n"
