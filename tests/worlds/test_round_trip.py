"""Round trip: built-in worlds exported to world files (``eace world export``) and run through
``eace experiment --worlds`` give the ``runs.csv`` of ``--envs`` (every column but the measured
times), on a short mission. Env 3 and the lab here; all four worlds × 3 seeds in
``benchmarks/file_worlds.py``."""

from __future__ import annotations

import csv

import pytest

from eace_opt.cli import main

CLOCKS = {"wall_s", "cpu_s", "mission_min", "t_exp50_min", "t_exp80_min", "t_exp95_min"}
CLOCKS |= {"t_comp95_s"}
"""Columns that carry measured time (as in tests/exploration/test_grid_executors.py)."""


def runs_without_clocks(path) -> list[dict[str, str]]:
    """The rows of a ``runs.csv`` without the measured-time columns, in a fixed order."""
    with open(path, newline="") as fh:
        rows = [{k: v for k, v in r.items() if k not in CLOCKS} for r in csv.DictReader(fh)]
    return sorted(rows, key=lambda r: (r["env"], r["method"], r["seed"]))


def test_the_comparison_sees_a_changed_row(tmp_path):
    text = "env,method,seed,n_tours,wall_s\nenv3,ours,0,2,1.5\n"
    (tmp_path / "a.csv").write_text(text)
    (tmp_path / "b.csv").write_text(text.replace(",2,1.5", ",2,9.9"))
    (tmp_path / "c.csv").write_text(text.replace(",2,1.5", ",3,1.5"))
    assert runs_without_clocks(tmp_path / "a.csv") == runs_without_clocks(tmp_path / "b.csv")
    assert runs_without_clocks(tmp_path / "a.csv") != runs_without_clocks(tmp_path / "c.csv")


@pytest.mark.slow
def test_exported_worlds_run_as_the_built_in_ones(tmp_path, monkeypatch, capsys):
    pytest.importorskip("open3d")
    monkeypatch.setenv("EACE_CACHE", str(tmp_path / "cache"))
    files = []
    for env in ("3", "lab"):
        name = "env3" if env == "3" else env
        path = tmp_path / "worlds" / f"{name}.json"
        assert main(["world", "export", env, "-o", str(path)]) == 0
        files.append(str(path))
    grid = ["--methods", "ours", "--seeds", "1", "--max-tours", "2"]
    assert main(["experiment", "--envs", "3,lab", *grid, "--out", str(tmp_path / "env")]) == 0
    worlds = ["--worlds", ",".join(files)]
    assert main(["experiment", *worlds, *grid, "--out", str(tmp_path / "file")]) == 0
    capsys.readouterr()
    built_in = runs_without_clocks(tmp_path / "env" / "runs.csv")
    assert [r["env"] for r in built_in] == ["env3", "lab"]
    assert runs_without_clocks(tmp_path / "file" / "runs.csv") == built_in
