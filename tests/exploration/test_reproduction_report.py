"""benchmarks/reproduction.py: grid, resume test, cells against the paper's numbers."""

import importlib.util
import json
import sys
from pathlib import Path

import pytest

from eace_opt.exploration.resume import MARKER, STAGING, ResumeMismatch, write_marker

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def repro():
    spec = importlib.util.spec_from_file_location("repro", ROOT / "benchmarks" / "reproduction.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["repro"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_paper_numbers_are_in_one_data_file(repro):
    paper = json.loads(repro.PAPER.read_text())
    assert paper["table2"]["ours"]["1"]["t_exp95_min"] == [14.13, 1.28]
    assert paper["table3"]["terra"]["2"]["t_exp95_min"] == [24.18, 2.68]
    assert paper["table3"]["uav-only"]["1"]["t_exp95_min"] is None
    assert paper["table3"]["uav-only"]["2"]["exp_at_30_pct"] == [90.3, 1.5]


def test_grid_and_resume(repro, tmp_path):
    tasks = repro.grid(["env3", "lab", "env1-large"], 2, 30.0)
    assert len(tasks) == 3 * 2 + 1 * 2 + 2 * 2
    assert {t.minutes for t in tasks if t.env == "env1-large"} == {60.0}
    t = tasks[0]
    assert not repro.is_done(t, tmp_path)
    t.folder(tmp_path).mkdir(parents=True)
    log = {"config": {"mission": {"max_mission_time_s": 1800.0}}}
    (t.folder(tmp_path) / "tours.json").write_text(json.dumps(log))
    assert not repro.is_done(t, tmp_path)  # no marker: killed before it finished
    write_marker(t.folder(tmp_path), repro.task_params(t), {})
    assert repro.is_done(t, tmp_path)
    other = repro.Task(t.env, t.method, t.seed, 3.0)
    with pytest.raises(ResumeMismatch, match=r"params\.config\.mission\.max_mission_time_s"):
        repro.is_done(other, tmp_path)  # a different limit is refused, not overwritten


def _fake_mission(task, root: Path) -> str:
    task.folder(root).mkdir(parents=True)
    (task.folder(root) / "tours.json").write_text("{}")
    return f"{task.env} {task.method} seed {task.seed}"


def test_missions_are_finished_once_and_stale_staging_removed(repro, tmp_path):
    tasks = repro.grid(["env3"], 2, 1.0)[:2]
    (tmp_path / STAGING / "old").mkdir(parents=True)
    assert repro.run_missions(tasks, tmp_path, 1, run=_fake_mission) == 2
    assert all((t.folder(tmp_path) / MARKER).exists() for t in tasks)
    assert not (tmp_path / STAGING).exists()
    assert repro.run_missions(tasks, tmp_path, 1, run=_fake_mission) == 0


def test_cells(repro):
    assert repro.compare([8.63, 0.65], [8.0, 10.0]) == "8.63 ± 0.65 | 9.00 ± 1.41 | 1.04"
    assert repro.compare([8.63, 0.65], [None, 9.0]).endswith("9.00 ± 0.00 (1/2) | 1.04")
    assert repro.compare(None, [1.0]) == "— | 1.00 ± 0.00 | —"
    assert repro.compare([1.0, 0.1], [None]) == "1.00 ± 0.10 | — | —"
