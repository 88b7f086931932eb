"""benchmarks/file_worlds.py on tiny settings: its synthetic buildings load, the real model is
found through EACE_WORLDS or skipped with a reason, the report is written."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

pytest.importorskip("open3d")

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("file_worlds", ROOT / "benchmarks/file_worlds.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["file_worlds"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_a_synthetic_building_loads(bench, tmp_path):
    from eace_opt.exploration.world_loader import load_world

    V, T = bench.building((8.0, 8.0, 3.0), 2000)
    assert 1500 <= len(T) <= 2500
    world = load_world(bench.write_ply(tmp_path / "b.ply", V, T), resolution=0.2)
    assert world.occupied.any() and (world.bounds_max[:2] - world.bounds_min[:2] >= 8.0).all()


def test_the_model_is_found_or_skipped_with_a_reason(bench, tmp_path, monkeypatch):
    path, why = bench.find_model(tmp_path / "none.ply")
    assert path is None and "none.ply" in why
    monkeypatch.setenv("EACE_WORLDS", str(tmp_path))
    (tmp_path / bench.MODEL_NAME).write_bytes(b"ply")
    assert bench.find_model(None) == (tmp_path / bench.MODEL_NAME, "")


def test_the_report_says_what_was_skipped(bench, tmp_path):
    out = tmp_path / "report.md"
    args = ["--envs", "", "--sizes", "", "--model", str(tmp_path / "none.ply"), "--out", str(out)]
    assert bench.main(args) == 0
    text = out.read_text()
    assert "uptime before" in text and "Skipped: " in text and "none.ply not found" in text


def test_the_report_escapes_a_model_name(bench, tmp_path):
    out = tmp_path / "report.md"
    model = tmp_path / "<script>x|`y.ply"
    assert bench.main(["--envs", "", "--sizes", "", "--model", str(model), "--out", str(out)]) == 0
    text = out.read_text()
    assert "<script>" not in text and "&lt;script&gt;x\\|'y.ply not found" in text
