"""``eace explore`` and ``eace experiment`` through ``main()`` on tiny missions."""

import json

import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main


def test_explore_writes_every_file(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(
        [
            "explore",
            "--env",
            "3",
            "--method",
            "ours",
            "--seed",
            "1",
            "--max-tours",
            "1",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    for name in ("coverage.csv", "tours.json", "topview.png", "map.npz", "roadmap.json"):
        assert (out / name).exists(), name
    page = (out / "viewer.html").read_text()
    assert "plotly" in page.lower() and "<script src=" not in page
    log = json.loads((out / "tours.json").read_text())
    assert log["config"]["method"] == "ours" and len(log["tours"]) == 1
    assert (out / "instances" / "tour-000.json").exists()
    assert "0 violations" in capsys.readouterr().out


def test_explore_rejects_unknown_solver(tmp_path, capsys):
    code = main(["explore", "--env", "3", "--solver", "nope", "--out", str(tmp_path)])
    assert code == 2
    assert "unknown solver 'nope'" in capsys.readouterr().err


def test_experiment_tables_and_figure(tmp_path):
    out = tmp_path / "grid"
    code = main(
        [
            "experiment",
            "--envs",
            "3",
            "--methods",
            "uav-only,terra",
            "--seeds",
            "1",
            "--max-minutes",
            "3",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    for name in ("runs.csv", "table2.md", "table3.md", "table3.csv", "coverage.png"):
        assert (out / name).exists(), name
    head = (out / "table3.md").read_text().splitlines()[0]
    assert "uav-only Exp@30 (%)" in head and "terra t_exp^95% (min)" in head
    assert (out / "env3" / "terra" / "seed0" / "tours.json").exists()
