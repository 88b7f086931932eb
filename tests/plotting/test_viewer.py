"""``eace view``: the page built from a real short mission, and that page in headless Chromium.

The browser test drives the distribution's Chromium over the DevTools protocol: the page
must load with no console error and no network request, its 3-D canvas must show the map,
and moving the tour slider must change which tours are drawn.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main
from eace_opt.errors import InstanceFormatError, InvalidParameterError, OutputExistsError
from eace_opt.plotting.run_files import read_run
from eace_opt.plotting.viewer import (
    DIV_ID,
    MAX_MAP_POINTS,
    build_viewer,
    decimate_voxels,
    write_viewer,
)


def _shared_client() -> ModuleType:
    """``benchmarks/cdp.py``, the DevTools client the viewer benchmark uses too (loaded from its
    path: ``benchmarks/`` is a folder of scripts, not a package)."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "cdp.py"
    spec = importlib.util.spec_from_file_location("benchmarks_cdp", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


cdp = _shared_client()
CHROMIUM = cdp.CHROMIUM
WIDTH, HEIGHT = 1200, 1000


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real Env 3 mission of two tours, written by ``eace explore``."""
    out = tmp_path_factory.mktemp("viewer") / "run"
    argv = ["explore", "--env", "3", "--seed", "0", "--max-tours", "2", "--out", str(out)]
    assert main(argv) == 0
    return out


@pytest.fixture(scope="module")
def page(run_dir: Path) -> Path:
    return write_viewer(run_dir, run_dir / "view.html")


def tour_names(fig: Any) -> list[str]:
    return [t.name for t in fig.data if " · tour " in (t.name or "")]


# ---------------------------------------------------------------- the page itself


def test_page_is_self_contained_and_complete(run_dir: Path, page: Path) -> None:
    html = page.read_text()
    assert "<script src=" not in html  # nothing loaded from elsewhere (see the browser test)
    assert "plotly.js v" in html  # the library itself is embedded
    fig = build_viewer(run_dir)
    names = " | ".join(t.name or "" for t in fig.data)
    for layer in ("occupied voxels", "UAV roadmap", "UGV roadmap", "rendezvous edges"):
        assert layer in names, layer
    assert tour_names(fig) == [
        f"{layer} · tour {k} (coupled)"
        for k in (1, 2)
        for layer in ("UAV path", "UGV path", "release pair", "collect pair")
    ]
    steps = fig.layout.sliders[0].steps
    assert [s.label for s in steps] == ["all", "1", "2"]
    shown = [sum(s.args[0]["visible"]) for s in steps]
    assert shown == [8, 5, 5]  # all 3-D tour traces; one tour and its stretch of coverage


def test_release_and_collect_pairs_join_ground_and_air(run_dir: Path) -> None:
    log = json.loads((run_dir / "tours.json").read_text())
    fig = build_viewer(run_dir)
    by_name = {t.name: t for t in fig.data}
    for k, tour in enumerate(log["tours"], start=1):
        release = by_name[f"release pair · tour {k} (coupled)"]
        collect = by_name[f"collect pair · tour {k} (coupled)"]
        assert np.allclose(
            np.c_[release.x, release.y, release.z], [tour["ugv_path"][0], tour["uav_path"][0]]
        )
        assert np.allclose(
            np.c_[collect.x, collect.y, collect.z], [tour["ugv_path"][-1], tour["uav_path"][-1]]
        )


def test_map_points_are_bounded(run_dir: Path) -> None:
    fig = build_viewer(run_dir, max_points=2_000)
    cloud = next(t for t in fig.data if (t.name or "").startswith("occupied voxels"))
    assert 0 < len(cloud.x) <= 2_000 and "merged" in cloud.name
    assert min(cloud.z) > read_run(run_dir).occupancy.origin[2] + 0.1  # floor layer left out


def test_decimation_merges_on_a_coarser_grid() -> None:
    ijk = np.argwhere(np.ones((40, 40, 10), dtype=bool))
    centres, factor = decimate_voxels(ijk, 2_000)  # 20 x 20 x 5 cells of 2^3 voxels
    assert len(centres) == 2_000 and factor == 2
    assert centres.min(axis=0).tolist() == [0.5, 0.5, 0.5]  # between voxels 0 and 1
    assert decimate_voxels(ijk, 1_999)[1] == 3
    assert decimate_voxels(ijk, MAX_MAP_POINTS)[1] == 1
    with pytest.raises(InvalidParameterError):
        decimate_voxels(ijk, 0)


def test_final_roadmap_is_preferred_when_the_run_folder_has_it(run_dir: Path, tmp_path) -> None:
    folder = tmp_path / "run"
    shutil.copytree(run_dir, folder)
    roadmap = {
        "format": "eace-dual-prm",
        "air_nodes": [[0, 0.0, 0.0, 1.5, 1.0, 0.0], [1, 1.0, 0.0, 1.5, 2.0, 0.0]],
        "ground_nodes": [[2, 0.0, 0.0, 0.4, 0.0, 0.0], [3, 1.0, 0.0, 0.4, 0.0, 0.0]],
        "air_edges": [[0, 1, 1.0]],
        "ground_edges": [[2, 3, 1.0]],
        "projection": [[0, 2], [1, 3]],
    }
    (folder / "roadmap.json").write_text(json.dumps(roadmap))
    names = [t.name for t in build_viewer(folder).data]
    assert "UAV roadmap: 2 nodes, 1 edges" in names and "rendezvous edges (2)" in names
    (folder / "roadmap.json").write_text("{}")
    with pytest.raises(InstanceFormatError, match=r"roadmap\.json"):
        build_viewer(folder)


def test_run_without_roadmap_says_so(run_dir: Path, tmp_path) -> None:
    folder = tmp_path / "run"
    shutil.copytree(run_dir, folder)
    shutil.rmtree(folder / "instances")
    (folder / "roadmap.json").unlink()
    fig = build_viewer(folder)
    assert "no roadmap in the run folder" in fig.layout.title.text
    assert not [t for t in fig.data if "roadmap" in (t.name or "")]


def test_overwrite_needs_force_and_leaves_no_temp_file(run_dir: Path, tmp_path) -> None:
    out = tmp_path / "page.html"
    out.write_text("old")
    with pytest.raises(OutputExistsError):
        write_viewer(run_dir, out)
    assert out.read_text() == "old"
    write_viewer(run_dir, out, force=True)
    assert out.read_text().startswith("<!doctype html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page.html"]


def test_cli_names_the_missing_file(run_dir: Path, tmp_path, capsys) -> None:
    folder = tmp_path / "partial"
    shutil.copytree(run_dir, folder)
    (folder / "map.npz").unlink()
    (folder / "viewer.html").unlink()
    assert main(["view", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"eace: error: {folder / 'map.npz'}: missing (RUN_DIR must be a folder "
        "written by 'eace explore')"
    ]
    out = tmp_path / "v.html"
    assert main(["view", str(run_dir), "-o", str(out)]) == 0
    assert main(["view", str(run_dir), "-o", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["view", str(run_dir), "-o", str(out), "--force"]) == 0


# ---------------------------------------------------------------- in headless Chromium


READY = f"""new Promise(done => {{
  const gd = document.getElementById('{DIV_ID}');
  const ready = () => gd && gd._fullLayout && gd.querySelector('.gl-container canvas');
  const frames = n => n ? requestAnimationFrame(() => frames(n - 1)) : done(true);
  const poll = () => ready() ? frames(5) : setTimeout(poll, 25);
  poll();
}})"""

RECT = """(all => {{
  const r = all[all.length - 1].getBoundingClientRect();
  return {{x: r.x, y: r.y, width: r.width, height: r.height}};
}})(document.querySelectorAll({!r}))"""
"""The bounding box of the last element matching a CSS selector."""

TOUR_VISIBILITY = f"""document.getElementById('{DIV_ID}').data
  .filter(t => (t.name || '').includes(' · tour '))
  .map(t => [t.name, t.visible !== false])"""


@pytest.mark.skipif(
    not Path(CHROMIUM).exists(),
    reason=f"no Chromium at {CHROMIUM} (Debian package 'chromium'; "
    "'make setup' installs it when run as root)",
)
def test_page_renders_in_headless_chromium(page: Path, tmp_path) -> None:
    pytest.importorskip("websocket", reason="websocket-client (dev extra) is not installed")
    browser = cdp.DevTools(tmp_path / "profile")
    try:
        for domain in ("Runtime", "Log", "Network", "Page"):
            browser.send(f"{domain}.enable")
        browser.send(
            "Emulation.setDeviceMetricsOverride",
            width=WIDTH,
            height=HEIGHT,
            deviceScaleFactor=1,
            mobile=False,
        )
        browser.send("Page.navigate", url=page.resolve().as_uri())
        browser.wait_event("Page.loadEventFired")
        assert browser.js(READY) is True
        scene = browser.js(RECT.format(".gl-container canvas"))
        before = browser.screenshot(scene)
        visible_before = browser.js(TOUR_VISIBILITY)

        rail = browser.js(RECT.format(".slider-rail-touch-rect"))
        tick = browser.js(RECT.format(".slider-tick-rect"))  # the last step: tour 2
        browser.click(tick["x"] + tick["width"] / 2, rail["y"] + rail["height"] / 2)
        assert browser.js(READY) is True
        after = browser.screenshot(scene)
        visible_after = browser.js(TOUR_VISIBILITY)
        errors = cdp.console_errors(browser.events)
        requests = cdp.network_requests(browser.events)
    finally:
        browser.close()

    assert errors == []
    assert requests == []
    colours = len(np.unique(before.reshape(-1, 3), axis=0))
    background = (before == before[0, 0]).all(axis=2).mean()
    assert colours > 200 and background < 0.9, (colours, background)

    assert all(shown for _, shown in visible_before)
    assert [name for name, shown in visible_after if shown] == [
        f"{layer} · tour 2 (coupled)"
        for layer in ("UAV path", "UGV path", "release pair", "collect pair")
    ]
    changed = (before != after).any(axis=2).mean()
    assert changed > 0.005, f"slider left the 3-D view unchanged ({changed:.2%} pixels)"
