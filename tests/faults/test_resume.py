"""``eace experiment --resume``: finished missions kept, the rest run, a mission made with
other parameters or another package version refused in one line."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main
from eace_opt.exploration.resume import MARKER, STAGING

from .grid import grid_argv, leftovers, markers, one_line, rows


@pytest.fixture(scope="module")
def finished_grid(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished 2-mission grid (1-tour UAV-only missions on Env 3), made once."""
    out = tmp_path_factory.mktemp("grid") / "out"
    assert main(grid_argv(out, 2)) == 0
    return out


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def test_resume_keeps_the_finished_and_runs_the_rest(
    finished_grid: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = _copy(finished_grid, tmp_path / "out")
    before = rows(out / "runs.csv")
    seed0 = markers(out)["env3/uav-only/seed0"]
    (out / "env3" / "uav-only" / "seed1" / MARKER).unlink()  # as if killed before its marker
    (out / STAGING / "x" / "env3").mkdir(parents=True)  # what a killed run leaves
    (out / ".runs.csv.abc.tmp.csv").write_text("half")
    (out / "runs.csv").unlink()
    capsys.readouterr()
    assert main(grid_argv(out, 3, "--resume")) == 0
    after = markers(out)
    assert after["env3/uav-only/seed0"] == seed0  # not run again
    assert set(after) == {f"env3/uav-only/seed{k}" for k in range(3)}
    assert rows(out / "runs.csv")[:2] == before and len(rows(out / "runs.csv")) == 3
    assert leftovers(out) == []
    assert "(1 finished before, kept)" in capsys.readouterr().out


def test_resume_refuses_other_parameters_in_one_line(
    finished_grid: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    seen = markers(finished_grid)
    assert main(grid_argv(finished_grid, 2, "--resume", tours=2)) == 2
    line = one_line(capsys.readouterr().err)
    assert f"seed0/{MARKER}: params.config.max_tours is 1 there and 2 here" in line
    assert markers(finished_grid) == seen


def test_resume_refuses_another_package_version(
    finished_grid: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = _copy(finished_grid, tmp_path / "out")
    marker = out / "env3" / "uav-only" / "seed1" / MARKER
    data = json.loads(marker.read_text())
    marker.write_text(json.dumps({**data, "version": "0.0.1"}))
    assert main(grid_argv(out, 2, "--resume")) == 2
    line = one_line(capsys.readouterr().err)
    assert f"seed1/{MARKER}: made by eace-opt 0.0.1" in line


def test_resume_and_force_together_are_refused(
    finished_grid: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(grid_argv(finished_grid, 2, "--resume", "--force")) == 2
    assert "--resume" in one_line(capsys.readouterr().err)


def test_resume_refuses_a_folder_that_is_not_a_grid(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    assert main(grid_argv(tmp_path, 1, "--resume")) == 2
    assert "experiment.json not found" in one_line(capsys.readouterr().err)
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


def test_a_full_folder_without_resume_names_resume(
    finished_grid: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(grid_argv(finished_grid, 2)) == 2
    line = one_line(capsys.readouterr().err)
    assert "exists and is not empty" in line and "--resume" in line
