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


def test_a_shared_model_is_found_checked_or_skipped_with_a_reason(bench, tmp_path, monkeypatch):
    import real_models

    morse = real_models.MODELS[0]
    monkeypatch.setenv("EACE_WORLDS", str(tmp_path))
    monkeypatch.setattr(real_models, "ROOT", tmp_path / "no-repo")
    path, why = real_models.fetch(morse, tmp_path / "cache")
    assert path is None and "morse-apartment.ply not found" in why
    (tmp_path / morse.file).write_bytes(b"ply")  # another file under the model's name
    path, why = real_models.fetch(morse, tmp_path / "cache")
    assert path is None and "another SHA-256" in why


def test_a_registry_model_that_cannot_be_fetched_is_skipped(bench, tmp_path, monkeypatch):
    import real_models

    monkeypatch.setenv("EACE_PIP_PYTHON", str(tmp_path / "no-python"))
    path, why = real_models.fetch(real_models.MODELS[1], tmp_path / "cache")
    assert path is None and "pip download pybullet==3.2.7 failed" in why


def test_the_report_says_what_was_skipped(bench, tmp_path, monkeypatch):
    import real_models

    monkeypatch.setenv("EACE_WORLDS", str(tmp_path))
    monkeypatch.setattr(real_models, "ROOT", tmp_path / "no-repo")
    out = tmp_path / "report.md"
    args = ["--envs", "", "--sizes", "", "--models", "morse-apartment", "--out", str(out)]
    assert bench.main([*args, "--no-bad-input"]) == 0
    text = out.read_text()
    assert "uptime before" in text and "Skipped: " in text and "not found" in text


def test_the_bad_input_table_has_one_line_per_case(bench, tmp_path):
    out = tmp_path / "report.md"
    assert bench.main(["--envs", "", "--sizes", "", "--models", "", "--out", str(out),
                       "--work", str(tmp_path / "w")]) == 0  # fmt: skip
    text = out.read_text()
    table = [ln for ln in text.splitlines() if ln.startswith("| ") and "| 2 | yes |" in ln]
    assert len(table) == 13, text
    assert "<script>" not in text and "&lt;script&gt;" in text
    assert "is not floor the UGV can drive" in text and "would fit" in text
