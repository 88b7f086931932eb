"""``eace world info|check`` and ``eace explore --world``; every bad input is one line, exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main
from worlds.meshes import cube, join, quad, room, write_mesh


def _one_line_error(capsys, *needles: str) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("eace: error: ") and "Traceback" not in err, err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def test_info_describes_a_mesh(room_file, capsys):
    assert main(["world", "info", str(room_file)]) == 0
    out = capsys.readouterr().out
    assert "18 triangles" in out and "42 x 42 x 17" in out and "start" in out


def test_info_json_figures(room_file, capsys):
    assert main(["world", "info", str(room_file), "--json", "--resolution", "0.2"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["grid"] == [22, 22, 10] and info["mesh_triangles"] == 18
    assert info["voxels"] == info["free_voxels"] + info["occupied_voxels"]
    assert info["free_m3"] == pytest.approx(info["free_voxels"] * 0.2**3, abs=1e-3)
    assert 0 < info["ugv_reachable_floor_m2"] < 4.4 * 4.4
    assert info["floor"]["reachable_m2"] <= info["floor"]["traversable_m2"]
    assert 0 < info["explorable_m3"] <= info["free_m3"] + info["occupied_m3"]
    assert 0 <= info["only_uav_share"] <= 1 and 0 <= info["only_ugv_share"] <= 1
    assert info["scenario"] == "simulation"
    assert info["closed_parts"] == 1 and info["closed_part_triangles"] == 12  # the crate
    assert main(["world", "info", str(room_file), "--json", "--scenario", "lab"]) == 0
    assert json.loads(capsys.readouterr().out)["scenario"] == "lab"


def test_check_ok_and_geometry_flags(tmp_path, capsys):
    V, T = room()
    turned = V[:, [0, 2, 1]] * np.array([1.0, 1.0, -1.0]) * 100.0  # Y-up, centimetres
    path = write_mesh(tmp_path / "cm.obj", turned, T)
    args = ["world", "check", str(path), "--up", "y", "--scale", "0.01", "--start=-1,0"]
    assert main(args) == 0
    assert "ok" in capsys.readouterr().out
    crop = ["--crop=-2,-2,-1,0,2,3"]
    assert main(["world", "info", str(path), "--up", "y", "--scale", "0.01", *crop, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["bounds_max"][0] == pytest.approx(0.1)  # cropped at x = 0, plus the frame


def test_check_a_world_file(tmp_path, capsys):
    write_mesh(tmp_path / "room.glb", *room())
    doc = {"format": "eace-world", "version": 1, "frame": True, "meshes": [{"path": "room.glb"}]}
    (tmp_path / "w.json").write_text(json.dumps(doc))
    assert main(["world", "check", str(tmp_path / "w.json"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["name"] == "w"


def test_explore_a_world_file_and_escape_its_name(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("EACE_CACHE", str(tmp_path / "cache"))
    V, T = join(quad((-1.5, -1.5, 0), (1.5, -1.5, 0), (1.5, 1.5, 0), (-1.5, 1.5, 0)),
                cube((0.6, 0.6, 0.0), (1.0, 1.0, 0.8)))  # fmt: skip
    write_mesh(tmp_path / "tiny.ply", V, T)
    hostile = "<script>alert(1)</script>[red]x/../../../up $\\frac{$"
    doc = {
        "format": "eace-world",
        "version": 1,
        "name": hostile,
        "resolution": 0.2,
        "frame": True,
        "meshes": [{"path": "tiny.ply"}],
    }
    (tmp_path / "w.json").write_text(json.dumps(doc))
    out = tmp_path / "run"
    args = ["explore", "--world", str(tmp_path / "w.json"), "--max-tours", "1", "--out", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "0 violations" in text and "[red]x" in text
    log = json.loads((out / "tours.json").read_text())
    assert log["world"] == hostile
    assert log["config"]["mission"]["resolution_m"] == 0.2  # the roadmap uses the world's voxels
    page = (out / "viewer.html").read_text()
    assert "<script>alert" not in page and "\\u003cscript\\u003ealert" not in page
    assert "&lt;script&gt;alert" in page
    cached = list((tmp_path / "cache").rglob("*.npz"))
    assert len(cached) == 1 and cached[0].parent == tmp_path / "cache" / "explorable"
    assert cached[0].name.startswith("script_alert_1___script__red_x_.._.._.._up___frac-")


# ---------------------------------------------------------------------------- bad input


def test_missing_mesh(tmp_path, capsys):
    assert main(["world", "check", str(tmp_path / "none.ply")]) == 2
    _one_line_error(capsys, "none.ply", "no such mesh file")


def test_missing_mesh_of_a_world_file(tmp_path, capsys):
    doc = {"format": "eace-world", "version": 1, "meshes": [{"path": "gone.obj"}]}
    (tmp_path / "w.json").write_text(json.dumps(doc))
    assert main(["world", "check", str(tmp_path / "w.json")]) == 2
    _one_line_error(capsys, "gone.obj", "no such mesh file")


def test_missing_world_file(tmp_path, capsys):
    assert main(["world", "info", str(tmp_path / "none.json")]) == 2
    _one_line_error(capsys, "none.json", "no such world file")


def test_empty_mesh_file(tmp_path, capsys):
    (tmp_path / "empty.stl").write_bytes(b"")
    assert main(["world", "check", str(tmp_path / "empty.stl")]) == 2
    _one_line_error(capsys, "empty.stl", "empty mesh file")


@pytest.mark.parametrize(
    ("name", "content"),
    [
        ("garbage.ply", b"hello, not a mesh"),
        ("points.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                       b"property float y\nproperty float z\nend_header\n0 0 0\n"),
        ("lines.obj", b"v 0 0 0\nv 1 0 0\nl 1 2\n"),
        ("broken.glb", b"glTF\x02\x00\x00\x00garbage"),
    ],
)  # fmt: skip
def test_mesh_without_triangles(tmp_path, capfd, name, content):
    (tmp_path / name).write_bytes(content)
    assert main(["world", "check", str(tmp_path / name)]) == 2
    captured = capfd.readouterr()
    lines = captured.err.strip().splitlines()
    assert lines == [lines[0]] and "no triangles" in lines[0] and name in lines[0], captured.err
    assert captured.out == ""  # nothing from the native readers either


def test_unknown_format(tmp_path, capsys):
    (tmp_path / "model.xyz").write_text("0 0 0\n")
    assert main(["world", "check", str(tmp_path / "model.xyz")]) == 2
    _one_line_error(capsys, "model.xyz", "unknown world format '.xyz'")
    doc = {"format": "eace-world", "version": 1, "meshes": [{"path": "model.xyz"}]}
    (tmp_path / "w.json").write_text(json.dumps(doc))
    assert main(["world", "check", str(tmp_path / "w.json")]) == 2
    _one_line_error(capsys, "model.xyz", "unknown mesh format '.xyz'", "ply, obj, stl")


def test_non_finite_coordinates(tmp_path, capsys):
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    assert main(["world", "check", str(tmp_path / "nan.obj")]) == 2
    _one_line_error(capsys, "nan.obj", "vertex 2 has a non-finite coordinate")
    V, T = cube((0, 0, 0), (1, 1, 1))
    V[5, 1] = np.inf
    write_mesh(tmp_path / "inf.ply", V, T)
    assert main(["world", "check", str(tmp_path / "inf.ply")]) == 2
    _one_line_error(capsys, "inf.ply", "non-finite coordinate")


def test_absurd_coordinates(room_file, capsys):
    assert main(["world", "check", str(room_file), "--scale", "1e6"]) == 2
    _one_line_error(capsys, "room.ply", "absurd coordinates", "wrong scale or units")


def test_start_inside_an_obstacle(room_file, capsys):
    assert main(["world", "check", str(room_file), "--start", "1.25,1.25"]) == 2
    _one_line_error(capsys, "room.ply", "start: (1.25, 1.25) is inside an obstacle")
    assert main(["world", "check", str(room_file), "--start", "0.33,-1"]) == 2  # in the thin wall
    _one_line_error(capsys, "start: (0.33, -1) is inside an obstacle")


def test_start_outside_the_bounds(room_file, capsys):
    assert main(["world", "check", str(room_file), "--start", "5,0"]) == 2
    _one_line_error(capsys, "room.ply", "start: (5, 0) is outside the bounds")


def test_no_floor_under_the_start(tmp_path, capsys):
    write_mesh(tmp_path / "crate.off", *cube((1.0, 1.0, 0.0), (1.5, 1.5, 0.6)))
    doc = {
        "format": "eace-world",
        "version": 1,
        "bounds": {"min": [-2, -2, -0.1], "max": [2, 2, 2]},
        "start": [-1, -1],
        "meshes": [{"path": "crate.off"}],
    }
    (tmp_path / "w.json").write_text(json.dumps(doc))
    assert main(["world", "check", str(tmp_path / "w.json")]) == 2
    _one_line_error(capsys, "w.json", "start: no floor under (-1, -1)")


def test_crop_that_leaves_nothing(room_file, capsys):
    assert main(["world", "check", str(room_file), "--crop", "10,10,0,11,11,1"]) == 2
    _one_line_error(capsys, "room.ply", "crop: no triangle of the 18 read lies in the crop box")


def test_model_below_the_floor_leaves_nothing(tmp_path, capsys):
    write_mesh(tmp_path / "deep.ply", *cube((0, 0, -5.0), (1, 1, -4.0)))
    assert main(["world", "check", str(tmp_path / "deep.ply")]) == 2
    _one_line_error(capsys, "deep.ply", "the floor is at z = 0")


def test_world_too_large_for_memory(room_file, tmp_path, capsys):
    assert main(["world", "check", str(room_file), "--max-memory-gb", "0.0001"]) == 2
    line = _one_line_error(
        capsys, "room.ply", "resolution: 0.1 m gives 42 x 42 x 17 voxels", "crop it"
    )
    fit = line.rsplit("resolution ", 1)[1].split(" m ")[0]
    args = ["world", "check", str(room_file), "--max-memory-gb", "0.0001", "--resolution", fit]
    assert main(args) == 0
    capsys.readouterr()
    doc = {
        "format": "eace-world",
        "version": 1,
        "resolution": 0.001,
        "bounds": {"min": [-5000, -5000, -1], "max": [5000, 5000, 100]},
        "boxes": [{"lo": [-5000, -5000, -1], "hi": [5000, 5000, 0]}],
    }
    (tmp_path / "huge.json").write_text(json.dumps(doc))
    assert main(["world", "check", str(tmp_path / "huge.json")]) == 2
    _one_line_error(capsys, "huge.json", "would fit")


def test_world_file_with_unknown_keys(tmp_path, capsys):
    doc = {"format": "eace-world", "version": 1, "meshes": [{"path": "a.ply", "colour": 1}]}
    (tmp_path / "w.json").write_text(json.dumps(doc))
    assert main(["world", "check", str(tmp_path / "w.json")]) == 2
    _one_line_error(capsys, "w.json", "meshes[0].colour: unknown key")


def test_bad_geometry_flags(room_file, capsys):
    assert main(["world", "check", str(room_file), "--crop", "1,1,1,0,2,2"]) == 2
    _one_line_error(capsys, "--crop: each max must exceed its min")
    assert main(["world", "check", str(room_file), "--start", "1,nan"]) == 2
    _one_line_error(capsys, "--start x,y: expected 2 finite numbers")
    assert main(["world", "check", str(room_file), "--up", "x"]) == 2
    _one_line_error(capsys, "--up")


def test_explore_refuses_geometry_flags_with_env_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["explore", "--env", "3", "--scale", "2", "--out", str(out)]) == 2
    _one_line_error(capsys, "--scale applies to --world")
    assert main(["explore", "--world", str(tmp_path / "no.ply"), "--out", str(out)]) == 2
    _one_line_error(capsys, "no.ply", "no such mesh file")
    assert not out.exists()
    assert main(["explore", "--env", "3", "--world", "x.ply", "--out", str(out)]) == 2
    _one_line_error(capsys, "not allowed with argument")
