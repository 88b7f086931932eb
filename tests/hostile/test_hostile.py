"""Hostile inputs: each malformed file gives exit 2 and one ``eace: error:`` line naming it.

The committed cases are listed in ``hostile.csv`` next to this file (see ``README.md``); the
inputs that cannot be committed (a FIFO, ``/dev/zero``, a file above the node limit, one above
the size limit) are made here.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import pytest

from eace_opt.cli import main
from eace_opt.errors import InstanceFormatError
from eace_opt.io import common as io_common
from eace_opt.io import read_instance
from eace_opt.io.common import MAX_NODES

HERE = Path(__file__).parent
FILES = HERE / "files"
CASES = list(csv.DictReader((HERE / "hostile.csv").open(encoding="utf-8")))
INSTANCE_CASES = [c for c in CASES if not c["instance"]]
SOLUTION_CASES = [c for c in CASES if c["instance"]]


def _one_error_line(
    argv: list[str], culprit: Path | str, expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """``eace argv`` exits 2 with exactly one stderr line naming ``culprit`` and ``expected``."""
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"eace: error: {culprit}"), lines[0]
    assert expected in lines[0], lines[0]
    assert "Traceback" not in captured.err
    assert captured.out == ""


def _control_solution(instance: str) -> Path:
    """The valid solution of a control instance (so ``validate`` reaches the instance)."""
    return FILES / instance.replace(".json", ".solution.json")


def test_manifest_lists_every_corpus_file() -> None:
    controls = {"tiny.json", "tiny.solution.json", "coupled_tiny.json"}
    controls.add("coupled_tiny.solution.json")
    listed = {c["file"] for c in CASES}
    assert len(listed) == len(CASES)
    assert listed | controls == {p.name for p in FILES.iterdir()}


@pytest.mark.parametrize(
    ("instance", "solution"),
    [("tiny.json", "tiny.solution.json"), ("coupled_tiny.json", "coupled_tiny.solution.json")],
)
def test_the_controls_are_valid(
    instance: str, solution: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["validate", str(FILES / instance), str(FILES / solution)]) == 0
    assert "feasible" in capsys.readouterr().out


@pytest.mark.parametrize("case", INSTANCE_CASES, ids=[c["file"] for c in INSTANCE_CASES])
@pytest.mark.parametrize("command", ["solve", "validate"])
def test_malformed_instance_is_one_line(
    case: dict[str, str], command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = FILES / case["file"]
    if command == "solve":
        argv = ["solve", str(path), "--solver", "greedy"]
    else:
        argv = ["validate", str(path), str(FILES / "tiny.solution.json")]
    _one_error_line(argv, path, case["expected"], capsys)


@pytest.mark.parametrize("case", SOLUTION_CASES, ids=[c["file"] for c in SOLUTION_CASES])
def test_malformed_solution_is_one_line(
    case: dict[str, str], capsys: pytest.CaptureFixture[str]
) -> None:
    path = FILES / case["file"]
    argv = ["validate", str(FILES / case["instance"]), str(path)]
    _one_error_line(argv, path, case["expected"], capsys)


def test_a_fifo_is_refused_without_opening_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fifo = tmp_path / "pipe.txt"
    os.mkfifo(fifo)
    _one_error_line(["solve", str(fifo)], fifo, "not a regular file", capsys)


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_dev_zero_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    _one_error_line(["solve", "/dev/zero"], "/dev/zero", "not a regular file", capsys)


def test_too_many_nodes_is_refused_before_the_matrix(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    n = MAX_NODES + 1
    big = tmp_path / "big.txt"
    big.write_text("100 1\n" + "".join(f"{i % 1000} {i // 1000} 1\n" for i in range(n)))
    _one_error_line(["solve", str(big)], big, f"{n} nodes is too many", capsys)
    coords = tmp_path / "big.json"
    coords.write_text(
        json.dumps(
            {
                "format": "eace-op",
                "version": 1,
                "kind": "coordinates",
                "coords": [[i, 0] for i in range(n)],
                "rewards": [1] * n,
                "start": 0,
                "budget": 1,
            }
        )
    )
    _one_error_line(["solve", str(coords)], coords, f"{n} nodes is too many", capsys)


def test_a_file_above_the_size_limit_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(io_common, "MAX_FILE_BYTES", 64)
    path = tmp_path / "long.json"
    path.write_text(json.dumps({"format": "eace-op", "pad": "x" * 100}))
    with pytest.raises(InstanceFormatError, match="file too large") as err:
        read_instance(path)
    assert err.value.path == str(path)
