"""Save/load round trip of the roadmap."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eace_opt.errors import InstanceFormatError
from eace_opt.roadmap.params import PRMParams
from eace_opt.roadmap.persist import load_prm, save_prm
from eace_opt.roadmap.prm import DualLayerPRM
from eace_opt.robots import MissionParams

from .helpers import mapped_within


def _same(a: DualLayerPRM, b: DualLayerPRM) -> None:
    for layer in ("uav", "ugv"):
        ia, pa = a.positions(layer)
        ib, pb = b.positions(layer)
        assert np.array_equal(ia, ib) and np.array_equal(pa, pb)
        ga, gb = a.graph(layer), b.graph(layer)
        assert dict(ga.edges.items()) == dict(gb.edges.items())
        for u in ga.nodes:
            assert ga.nodes[u]["reward"] == gb.nodes[u]["reward"]
            assert ga.nodes[u]["best_yaw"] == gb.nodes[u]["best_yaw"]
    assert a.projection == b.projection


def test_round_trip_and_continuation(tmp_path, truth, frontiers):
    part = mapped_within(truth, (-3.0, -4.5, -0.1), (3.0, 1.0, 3.0))
    prm = DualLayerPRM(mission=MissionParams(d_min_m=1.0), seed=7, params=PRMParams(k_connect=10))
    prm.update(part, (0.0, -3.0, 1.5), (0.0, -3.0, 0.4), frontiers)
    a = next(iter(prm.uav_graph.nodes))
    prm.set_rewards(uav={a: 3.5}, best_yaws={a: 1.25})
    path = save_prm(prm, tmp_path / "prm.json")
    back = load_prm(path)
    _same(prm, back)
    assert back.mission.d_min_m == 1.0 and back.params.k_connect == 10 and back.seed == 7
    # Both continue identically on the next update.
    s1 = prm.update(truth, (0.0, -3.0, 1.5), (0.0, -3.0, 0.4), frontiers)
    s2 = back.update(truth, (0.0, -3.0, 1.5), (0.0, -3.0, 0.4), frontiers)
    assert s1.new_air == s2.new_air and s1.new_ground == s2.new_ground
    _same(prm, back)


def test_bad_files_raise_with_the_path(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text("{not json")
    with pytest.raises(InstanceFormatError, match=r"bad\.json"):
        load_prm(p)
    p.write_text(json.dumps({"format": "something-else", "version": 1}))
    with pytest.raises(InstanceFormatError, match="not an eace-dual-prm"):
        load_prm(p)
    good = save_prm(DualLayerPRM(), tmp_path / "ok.json")
    d = json.loads(good.read_text())
    d["air_edges"] = [[0, 1, 1.0]]
    p.write_text(json.dumps(d))
    with pytest.raises(InstanceFormatError, match="missing node"):
        load_prm(p)
