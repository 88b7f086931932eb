"""Explorable-set cache: a content key over world, robots and options; stale files unused."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.boxes import Box
from eace_opt.exploration import explorable
from eace_opt.exploration.explorable import cache_key, cache_path, cached_explorable_parts
from eace_opt.exploration.worlds import World
from eace_opt.robots import UAVParams, UGVParams

OPTS = {"stride_xy": 0.6, "stride_z": 0.6, "free_stride_xy": 1.2, "free_stride_z": 1.2}


def room(crate_height: float = 0.6) -> World:
    """3 × 2 × 1.5 m room with one crate."""
    r = 0.1
    boxes = [
        Box((-1.0, -1.0, -r), (2.0, 1.0, 0.0), "floor"),
        Box((-1.0, -1.0, 0.0), (2.0, -0.9, 1.5), "wall"),
        Box((-1.0, 0.9, 0.0), (2.0, 1.0, 1.5), "wall"),
        Box((-1.0, -0.9, 0.0), (-0.9, 0.9, 1.5), "wall"),
        Box((1.9, -0.9, 0.0), (2.0, 0.9, 1.5), "wall"),
        Box((1.0, -0.3, 0.0), (1.4, 0.3, crate_height)),
    ]
    return World("room", boxes, (-1.0, -1.0, -r), (2.0, 1.0, 1.5), r, (0.0, 0.0))


UAV = UAVParams(min_flight_z_m=0.6, max_flight_z_m=1.3, body_half_m=0.15)


def test_key_changes_with_every_input() -> None:
    w = room()
    base = cache_key(w, UAV, UGVParams(), **OPTS)
    assert base == cache_key(room(), UAV, UGVParams(), **OPTS)
    changed = [
        cache_key(room(0.7), UAV, UGVParams(), **OPTS),  # world content
        cache_key(w, UAVParams(min_flight_z_m=0.6, max_flight_z_m=1.2), UGVParams(), **OPTS),
        cache_key(w, UAV, UGVParams(sensor_range_m=4.0), **OPTS),
        cache_key(w, UAV, UGVParams(), **{**OPTS, "stride_xy": 0.5}),
    ]
    assert len({base, *changed}) == 5
    assert cache_path(w, UAV, UGVParams(), None, **OPTS) != cache_path(
        w, UAV, UGVParams(sensor_range_m=4.0), None, **OPTS
    )


def test_algorithm_version_is_part_of_the_key(monkeypatch) -> None:
    w = room()
    before = cache_key(w, UAV, UGVParams(), **OPTS)
    monkeypatch.setattr(explorable, "ALGORITHM_VERSION", explorable.ALGORITHM_VERSION + 1)
    assert cache_key(w, UAV, UGVParams(), **OPTS) != before


def _spy(monkeypatch) -> list[int]:
    """Count calls of the real computation behind the cache."""
    calls: list[int] = []
    real = explorable.explorable_parts

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(explorable, "explorable_parts", counted)
    return calls


def test_cache_is_reused_only_when_it_matches(tmp_path, monkeypatch) -> None:
    w = room()
    calls = _spy(monkeypatch)
    first = cached_explorable_parts(w, UAV, UGVParams(), cache_dir=tmp_path, **OPTS)
    again = cached_explorable_parts(w, UAV, UGVParams(), cache_dir=tmp_path, **OPTS)
    assert len(calls) == 1
    np.testing.assert_array_equal(first.union, again.union)
    np.testing.assert_array_equal(first.only_ground, again.only_ground)
    path = cache_path(w, UAV, UGVParams(), tmp_path, **OPTS)
    # A stale file (another key written under this name) is recomputed, not read.
    with np.load(path) as data:
        stored = dict(data)
    stored["key"] = np.array("0" * 64)
    stored["air"] = np.zeros_like(stored["air"])
    np.savez_compressed(path, **stored)
    stale = cached_explorable_parts(w, UAV, UGVParams(), cache_dir=tmp_path, **OPTS)
    assert len(calls) == 2
    np.testing.assert_array_equal(stale.air, first.air)
    # A corrupted file is recomputed too.
    path.write_bytes(b"not an npz")
    broken = cached_explorable_parts(w, UAV, UGVParams(), cache_dir=tmp_path, **OPTS)
    assert len(calls) == 3
    np.testing.assert_array_equal(broken.union, first.union)


def test_world_recomputes_for_other_robots(tmp_path) -> None:
    w = room()
    a = w.compute_explorable(UAV, UGVParams(), cache_dir=tmp_path, **OPTS).copy()
    low = UAVParams(min_flight_z_m=0.6, max_flight_z_m=0.7, body_half_m=0.15)
    b = w.compute_explorable(low, UGVParams(), cache_dir=tmp_path, **OPTS)
    assert a.sum() > b.sum()  # flying lower sees less of the room's top
