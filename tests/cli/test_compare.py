"""``eace compare``: table, outputs, reference CSV and bad requests."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eace_opt.cli import main


def test_compare_table_and_outputs(
    io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    files = [str(io_data / "classic_tiny.txt"), str(io_data / "tiny_euc.oplib")]
    ref = tmp_path / "ref.csv"
    ref.write_text("instance,best_known\nclassic_tiny.txt,1000\n")
    out = tmp_path / "out"
    args = ["compare", *files, "--solvers", "milp-mtz,grasp", "--seeds", "2"]
    args += ["--set", "grasp.iterations=10", "--reference", str(ref), "--output", str(out)]
    code = main([*args, "--no-lp-bound"])
    text = capsys.readouterr().out
    assert code == 0
    assert "solver comparison" in text and "summary" in text and "milp-mtz" in text
    assert {p.name for p in out.iterdir()} == {"compare.csv", "compare.json", "compare.png"}
    data = json.loads((out / "compare.json").read_text())
    first = data["instances"][0]
    assert first["best_known"] == 1000 and first["bound_source"] == "milp-mtz"
    assert first["solvers"]["grasp"]["runs"] == 2
    assert all(run["valid"] for run in data["runs"])
    code = main(["compare", files[0], "--solvers", "greedy", "--output", str(out)])
    assert code == 2 and "exists" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--solvers", "nope"], "unknown solver"),
        (["--solvers", "grasp", "--seeds", "0"], "--seeds"),
        (["--solvers", "grasp", "--set", "grasp.bogus=1"], "no option"),
        (["--solvers", "grasp", "--set", "greedy.x=1"], "SOLVER.KEY"),
    ],
)
def test_bad_requests(
    io_data: Path, extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["compare", str(io_data / "classic_tiny.txt"), *extra])
    assert code == 2
    assert message in capsys.readouterr().err
