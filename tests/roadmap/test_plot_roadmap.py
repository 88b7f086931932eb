"""Roadmap figures render from roadmap data and a map (no solving, no sampling)."""

from __future__ import annotations

import numpy as np

from eace_opt.mapping.occupancy import FREE, OCCUPIED
from eace_opt.plotting.roadmap import plot_roadmap_3d, plot_roadmap_top, slice_image
from eace_opt.roadmap.prm import DualLayerPRM

from .helpers import TUNNEL_INSIDE, Frontier, mapped_within


def test_slice_classes(truth):
    img = slice_image(truth, 0.3)
    i, j, _ = truth.world_to_index(np.array([4.0, 0.0, 0.3]))
    assert img[i, j] == 3  # free with the tunnel roof overhead
    i, j, _ = truth.world_to_index(np.array([0.75, 2.25, 0.3]))
    assert img[i, j] == 2  # pillar
    i, j, _ = truth.world_to_index(np.array([-5.5, 4.5, 0.3]))
    assert img[i, j] == 1
    part = mapped_within(truth, (-1, -1, -0.1), (1, 1, 3))
    assert (slice_image(part, 0.3) == 0).any()
    assert set(np.unique(img)) <= {0, 1, 2, 3} and int(FREE) == 1 and int(OCCUPIED) == 2


def test_figures_render(tmp_path, truth):
    prm = DualLayerPRM(seed=0)
    prm.update(truth, (0.0, -3.0, 1.5), (0.0, -3.0, 0.4), [])
    fr = [Frontier(np.array([6.5, 0.0, 0.5]), 1.5, 2.0)]
    regions = {"tunnel": TUNNEL_INSIDE}
    ax = plot_roadmap_top(prm, truth, frontiers=fr, regions=regions, title="t")
    assert len(ax.collections) >= 4 and ax.get_title() == "t"
    ax.figure.savefig(tmp_path / "top.png")
    ax3 = plot_roadmap_3d(prm, truth, regions=regions, max_voxels=500)
    ax3.figure.savefig(tmp_path / "3d.png")
    assert (tmp_path / "top.png").stat().st_size > 10_000
    assert (tmp_path / "3d.png").stat().st_size > 10_000
