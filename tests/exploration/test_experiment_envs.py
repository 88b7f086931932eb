"""``eace experiment --envs`` takes world names (1, 2, 3 stand for env1-3), and the grid runs
each world with its own scenario."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from eace_opt.cli.experiment import _env_list
from eace_opt.exploration.experiment import (
    read_runs_csv,
    run_dir,
    run_experiment,
    table2_rows,
    write_tables,
)
from eace_opt.robots import LAB


def test_env_list_accepts_numbers_and_names() -> None:
    assert _env_list("1,2,3,lab,env1-large") == ["env1", "env2", "env3", "lab", "env1-large"]
    assert _env_list("3, env3 ,1") == ["env3", "env1"]
    with pytest.raises(argparse.ArgumentTypeError, match="env4"):
        _env_list("1,env4")


def _row(env: str | int, seed: int) -> dict[str, object]:
    times = {"t_exp80_min": 2.0, "t_exp95_min": 5.0, "t_comp95_s": 0.5}
    return {"env": env, "method": "ours", "seed": seed, **times, "n_tours": 3}


def test_tables_group_and_order_by_world_name(tmp_path: Path) -> None:
    runs = [_row("lab", 0), _row("env1-large", 0), _row("env1", 1), _row("env1", 0)]
    write_tables(tmp_path, runs, ["env1", "env1-large", "lab"], ["ours"])
    back = read_runs_csv(tmp_path / "runs.csv")
    assert [(r["env"], r["seed"]) for r in back] == [
        ("env1", 0),
        ("env1", 1),
        ("env1-large", 0),
        ("lab", 0),
    ]
    rows = table2_rows(back, [1, "env1-large", "lab"])
    assert [r[0] for r in rows[1:]] == ["env1", "env1-large", "lab"]
    assert run_dir(tmp_path, 2, "ours", 0) == tmp_path / "env2" / "ours" / "seed0"


def test_grid_runs_the_lab_with_its_scenario(tmp_path: Path) -> None:
    def no_files(*_args: object, **_kwargs: object) -> dict[str, Path]:
        return {}

    overrides = {"max_tours": 1}
    result = run_experiment(
        ["lab"], ["ours"], [0], tmp_path, overrides=overrides, summary_writer=no_files
    )
    assert not result.failures and len(result.runs) == 1
    assert result.runs[0]["env"] == "lab" and result.runs[0]["n_tours"] == 1
    tours = json.loads((tmp_path / "lab" / "ours" / "seed0" / "tours.json").read_text())
    assert tours["config"]["uav"]["max_flight_time_s"] == LAB.uav.max_flight_time_s
    assert tours["config"]["mission"]["charge_time_s"] == LAB.mission.charge_time_s
