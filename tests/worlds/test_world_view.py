"""``eace world view`` and ``eace world info --png``: a top view (and 3-D page) of a world."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main
from eace_opt.plotting.world_view import height_image
from worlds.meshes import room, write_mesh
from worlds.test_world_cli import _one_line_error


def drawn(path) -> bool:
    """Whether a PNG shows something: many colours, not one flat image."""
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path))[:, :, :3]
    colours = np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    return img.std() > 0.05 and len(colours) > 20


def test_the_drawing_check_refuses_a_blank_image(tmp_path):
    import matplotlib.image as mpimg

    mpimg.imsave(tmp_path / "blank.png", np.ones((50, 50, 3)))
    assert not drawn(tmp_path / "blank.png")


def test_height_image():
    occ = np.zeros((3, 1, 4), dtype=bool)
    occ[:, :, 0] = True  # floor everywhere but column 2
    occ[2, 0, 0] = False
    occ[1, 0, 2] = True  # a voxel in [0.1, 0.2) above the floor layer [-0.1, 0)
    img = height_image(occ, -0.1, 0.1)
    assert img[0, 0] == 0.0 and img[1, 0] == pytest.approx(0.2) and np.isnan(img[2, 0])


def test_world_view_writes_a_top_view_and_a_page(tmp_path, capsys, monkeypatch):
    mesh = write_mesh(tmp_path / "room.ply", *room())
    monkeypatch.chdir(tmp_path)
    args = ["world", "view", str(mesh), "--resolution", "0.2", "--html", "room.html"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "room-topview.png" in out and drawn(tmp_path / "room-topview.png")
    page = (tmp_path / "room.html").read_text()
    assert "occupied voxels" in page and "start" in page


def test_world_info_png(room_file, tmp_path, capsys):
    png = tmp_path / "info.png"
    assert main(["world", "info", str(room_file), "--resolution", "0.2", "--png", str(png)]) == 0
    assert "start" in capsys.readouterr().out and drawn(png)


def test_world_view_escapes_the_name_of_a_world_file(tmp_path, capsys):
    write_mesh(tmp_path / "room.ply", *room())
    hostile = "<script>alert(1)</script> $\\frac{$"
    doc = {"format": "eace-world", "version": 1, "name": hostile, "resolution": 0.2,
           "frame": True, "meshes": [{"path": "room.ply"}]}  # fmt: skip
    (tmp_path / "w.json").write_text(json.dumps(doc))
    png, page = tmp_path / "w.png", tmp_path / "w.html"
    assert (
        main(["world", "view", str(tmp_path / "w.json"), "-o", str(png), "--html", str(page)]) == 0
    )
    text = page.read_text()
    assert "<script>alert" not in text and "\\u003cscript\\u003ealert" not in text
    assert "&lt;script&gt;alert" in text and drawn(png)


def test_world_view_keeps_existing_files_and_the_input(room_file, tmp_path, capsys):
    png = tmp_path / "mine.png"
    png.write_text("mine")
    assert main(["world", "view", str(room_file), "-o", str(png)]) == 2
    _one_line_error(capsys, "mine.png")
    assert png.read_text() == "mine"
    assert main(["world", "info", str(room_file), "--png", str(png)]) == 2
    _one_line_error(capsys, "mine.png")
    assert png.read_text() == "mine"
    before = room_file.read_bytes()
    assert main(["world", "view", str(room_file), "-o", str(room_file), "--force"]) == 2
    _one_line_error(capsys, "room.ply")
    assert room_file.read_bytes() == before


def test_world_view_bad_input_is_one_line(tmp_path, capsys):
    assert main(["world", "view", str(tmp_path / "none.ply"), "-o", str(tmp_path / "a.png")]) == 2
    _one_line_error(capsys, "none.ply")
    assert not (tmp_path / "a.png").exists()
