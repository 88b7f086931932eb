"""Export of explored maps: PLY point clouds (read back by Open3D) and OctoMap ``.bt`` files
(read back by OctoMap) hold exactly the map's occupied (and, for OctoMap, free) voxels."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("open3d")
pytest.importorskip("octomap")

from eace_opt.cli import main
from eace_opt.mapping.map_export import export_map, write_octomap, write_ply_points
from eace_opt.mapping.occupancy import FREE, OCCUPIED, OccupancyMap
from worlds.map_readback import octomap_sets, ply_occupied, state_set
from worlds.meshes import cube, join, quad, write_mesh
from worlds.test_world_cli import _one_line_error


def _random_map(origin=(-1.03, 0.0, -0.1), seed=0) -> OccupancyMap:
    occ = OccupancyMap(origin, np.asarray(origin) + np.array([2.0, 1.2, 0.6]), 0.1)
    occ.grid = np.random.default_rng(seed).integers(0, 3, occ.shape)
    return occ


@pytest.mark.parametrize("origin", [(-1.03, 0.0, -0.1), (0.0, 0.0, 0.0), (2.47, -3.01, -0.2)])
def test_ply_reads_back_as_the_occupied_set(tmp_path, origin):
    occ = _random_map(origin)
    path = write_ply_points(occ, tmp_path / "m.ply")
    assert ply_occupied(path, occ) == state_set(occ, OCCUPIED)
    import open3d as o3d

    assert o3d.io.read_point_cloud(str(path)).has_colors()
    assert b"comment voxel_size 0.1" in path.read_bytes()[:400]


@pytest.mark.parametrize("origin", [(-1.03, 0.0, -0.1), (0.0, 0.0, 0.0), (2.47, -3.01, -0.2)])
def test_octomap_reads_back_as_the_occupied_and_free_sets(tmp_path, origin):
    occ = _random_map(origin, seed=1)
    path = write_octomap(occ, tmp_path / "m.bt")
    occupied, free = octomap_sets(path, occ)
    assert occupied == state_set(occ, OCCUPIED)
    assert free == state_set(occ, FREE)


def test_octomap_of_a_solid_block_is_pruned_and_reads_back_whole(tmp_path):
    occ = OccupancyMap((0, 0, 0), (1.6, 1.6, 1.6), 0.1)
    occ.grid = np.full(occ.shape, OCCUPIED, dtype=np.int8)
    occupied, free = octomap_sets(write_octomap(occ, tmp_path / "m.bt"), occ)
    assert len(occupied) == 16**3 and not free


def test_the_readers_see_a_corrupted_export(tmp_path):
    occ = _random_map()
    ply = write_ply_points(occ, tmp_path / "m.ply")
    data = bytearray(ply.read_bytes())
    end = data.index(b"end_header\n") + len(b"end_header\n")
    x = np.frombuffer(bytes(data[end : end + 4]), "<f4")[0]
    data[end : end + 4] = np.float32(x + 0.3).tobytes()  # first point moved by 3 voxels
    ply.write_bytes(bytes(data))
    assert ply_occupied(ply, occ) != state_set(occ, OCCUPIED)
    other = _random_map(seed=5)
    bt = write_octomap(other, tmp_path / "other.bt")
    assert octomap_sets(bt, occ)[0] != state_set(occ, OCCUPIED)


def test_export_map_refuses_an_unknown_suffix_and_keeps_existing_files(tmp_path):
    from eace_opt.errors import EaceError, OutputExistsError

    occ = _random_map()
    with pytest.raises(EaceError, match="suffix"):
        export_map(occ, tmp_path / "m.xyz")
    (tmp_path / "keep.ply").write_text("mine")
    with pytest.raises(OutputExistsError):
        export_map(occ, tmp_path / "keep.ply", force=False)
    assert (tmp_path / "keep.ply").read_text() == "mine"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """One short mission on a tiny mesh world, with both exports."""
    tmp = tmp_path_factory.mktemp("maprun")
    V, T = join(quad((-1.5, -1.5, 0), (1.5, -1.5, 0), (1.5, 1.5, 0), (-1.5, 1.5, 0)),
                cube((0.6, 0.6, 0.0), (1.0, 1.0, 0.8)))  # fmt: skip
    mesh = write_mesh(tmp / "tiny.ply", V, T)
    out = tmp / "run"
    mp = pytest.MonkeyPatch()
    mp.setenv("EACE_CACHE", str(tmp / "cache"))
    args = ["explore", "--world", str(mesh), "--resolution", "0.2", "--max-tours", "1"]
    try:
        assert main([*args, "--out", str(out), "--export-map", "ply,bt"]) == 0
    finally:
        mp.undo()
    return out


def test_explore_exports_the_final_map(run_dir):
    occ = OccupancyMap.load(run_dir / "map.npz")
    assert state_set(occ, OCCUPIED)
    assert ply_occupied(run_dir / "map.ply", occ) == state_set(occ, OCCUPIED)
    occupied, free = octomap_sets(run_dir / "map.bt", occ)
    assert occupied == state_set(occ, OCCUPIED) and free == state_set(occ, FREE)
    assert json.loads((run_dir / "tours.json").read_text())["tours"]


def test_map_export_of_a_run_folder_and_of_its_npz(run_dir, tmp_path, capsys):
    occ = OccupancyMap.load(run_dir / "map.npz")
    assert main(["map", "export", str(run_dir), "-o", str(tmp_path / "a.ply")]) == 0
    assert "wrote" in capsys.readouterr().out
    assert ply_occupied(tmp_path / "a.ply", occ) == state_set(occ, OCCUPIED)
    npz = str(run_dir / "map.npz")
    assert main(["map", "export", npz, "-o", str(tmp_path / "b.dat"), "--format", "bt"]) == 0
    assert octomap_sets(tmp_path / "b.dat", occ)[0] == state_set(occ, OCCUPIED)


def test_map_export_keeps_an_existing_file(run_dir, tmp_path, capsys):
    (tmp_path / "a.ply").write_text("mine")
    assert main(["map", "export", str(run_dir), "-o", str(tmp_path / "a.ply")]) == 2
    _one_line_error(capsys, "a.ply")
    assert (tmp_path / "a.ply").read_text() == "mine"
    assert main(["map", "export", str(run_dir), "-o", str(tmp_path / "a.ply"), "--force"]) == 0


def test_map_export_bad_input(run_dir, tmp_path, capsys):
    assert main(["map", "export", str(tmp_path), "-o", str(tmp_path / "a.ply")]) == 2
    _one_line_error(capsys, "map.npz", "missing")
    bad = tmp_path / "map.npz"
    bad.write_bytes(b"not a zip")
    assert main(["map", "export", str(bad), "-o", str(tmp_path / "a.ply")]) == 2
    _one_line_error(capsys, "map.npz")
    assert main(["map", "export", str(run_dir), "-o", str(tmp_path / "a.xyz")]) == 2
    _one_line_error(capsys, "a.xyz", "suffix")
    assert main(["map", "export", str(run_dir), "-o", str(run_dir / "map.npz")]) == 2
    _one_line_error(capsys, "map.npz")
    assert not list(tmp_path.glob("a.*"))


def test_explore_refuses_an_unknown_map_format_before_any_work(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["explore", "--env", "3", "--out", str(out), "--export-map", "ply,las"]) == 2
    _one_line_error(capsys, "--export-map", "las")
    assert not out.exists()
