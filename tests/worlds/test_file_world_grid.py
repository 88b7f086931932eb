"""``eace experiment --worlds``: a grid on file worlds, through the loader of ``--world``."""

from __future__ import annotations

import csv
import json

import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main
from worlds.meshes import cube, join, quad, write_mesh
from worlds.test_world_cli import _one_line_error


def _tiny(path):
    V, T = join(quad((-1.5, -1.5, 0), (1.5, -1.5, 0), (1.5, 1.5, 0), (-1.5, 1.5, 0)),
                cube((0.6, 0.6, 0.0), (1.0, 1.0, 0.8)))  # fmt: skip
    return write_mesh(path, V, T)


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


GRID = ["--methods", "ours,uav-only", "--seeds", "1", "--max-tours", "1", "--resolution", "0.2"]


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("grid")
    mesh = _tiny(tmp / "tiny room.ply")
    out = tmp / "out"
    mp = pytest.MonkeyPatch()
    mp.setenv("EACE_CACHE", str(tmp / "cache"))
    try:
        code = main(["experiment", "--worlds", str(mesh), *GRID, "--out", str(out)])
    finally:
        mp.undo()
    return code, mesh, out


def test_a_grid_on_a_mesh_world(grid):
    code, _, out = grid
    assert code == 0
    rows = _rows(out / "runs.csv")
    assert [(r["env"], r["method"], r["dir"]) for r in rows] == [
        ("tiny_room", "ours", "tiny_room/ours/seed0"),
        ("tiny_room", "uav-only", "tiny_room/uav-only/seed0"),
    ]
    assert all(r["violations"] == "0" and float(r["final_explored_pct"]) > 0 for r in rows)
    assert "tiny_room" in (out / "table3.md").read_text()
    info = json.loads((out / "experiment.json").read_text())
    assert info["envs"] == ["tiny_room"] and info["worlds"]["tiny_room"]["resolution"] == 0.2
    log = json.loads((out / "tiny_room" / "ours" / "seed0" / "tours.json").read_text())
    assert log["config"]["mission"]["resolution_m"] == 0.2


def test_resume_keeps_the_file_world_missions(grid, capsys, monkeypatch, tmp_path):
    _, mesh, out = grid
    monkeypatch.setenv("EACE_CACHE", str(tmp_path / "cache"))
    before = _rows(out / "runs.csv")
    args = ["experiment", "--worlds", str(mesh), *GRID, "--out", str(out), "--resume"]
    assert main(args) == 0
    assert "2 finished before, kept" in capsys.readouterr().out
    assert _rows(out / "runs.csv") == before
    other = [a if a != "0.2" else "0.25" for a in args]  # another resolution: not the same grid
    assert main(other) == 2
    _one_line_error(capsys)


def test_worlds_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    base = ["experiment", "--methods", "uav-only", "--seeds", "1", "--out", str(out)]
    assert main([*base, "--worlds", str(tmp_path / "none.ply")]) == 2
    _one_line_error(capsys, "none.ply")
    empty = tmp_path / "empty.ply"
    empty.write_bytes(b"")
    assert main([*base, "--worlds", str(empty)]) == 2
    _one_line_error(capsys, "empty.ply")
    assert main([*base, "--envs", "3", "--up", "y"]) == 2
    _one_line_error(capsys, "--up", "--worlds")
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = _tiny(tmp_path / "a" / "env3.ply")
    assert main([*base, "--envs", "3", "--worlds", str(a)]) == 2
    _one_line_error(capsys, "env3")
    b = _tiny(tmp_path / "b" / "env3.ply")
    assert main([*base, "--worlds", f"{a},{b}"]) == 2
    _one_line_error(capsys, "env3")
    assert not out.exists()


def test_file_world_names_and_order(tmp_path):
    from eace_opt.exploration.grid_worlds import FileWorld, file_label, grid_name

    assert file_label("a/../My Model (v2).ply") == "My_Model__v2_"
    assert file_label(".hidden.json") == "hidden" and file_label("...json") == "world"
    a, b = FileWorld(str(tmp_path / "b.json")), FileWorld(str(tmp_path / "a.ply"))
    keys = [(a, "ours", 0), ("env3", "ours", 0), (b, "ours", 1), (b, "ours", 0)]
    assert [(grid_name(e), s) for e, _, s in sorted(keys)] == [
        ("env3", 0), ("a", 0), ("a", 1), ("b", 0)
    ]  # fmt: skip
    assert grid_name(3) == "env3" and grid_name("row-name") == "row-name"
    assert a.describe() == {"path": str(tmp_path / "b.json")}
