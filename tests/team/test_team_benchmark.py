"""benchmarks/team.py: its variants' configurations, the table's ratio to one UAV and the
speed-up targets (no mission is run)."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import pytest
from benchmark_modules import load_benchmark

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def team() -> ModuleType:
    return load_benchmark("team", "team_bench")


def _row(variant: str, t95: float | None, seed: int = 0, step: float = 0.15) -> dict[str, object]:
    return {
        "env": "env1", "method": variant, "seed": seed, "t_exp80_min": 5.0,
        "t_exp95_min": t95, "n_tours": 10, "exp_at_30_pct": 97.0, "plan_cpu_s": step + 0.05,
        "plan_step_cpu_s": step, "gaze_cpu_s": 0.05, "violations": 0, "checks": 100,
    }  # fmt: skip


def test_variants_fly_one_two_and_three_uavs(team: ModuleType) -> None:
    for variant, k in (("k1", 1), ("k2", 2), ("k3", 3), ("paper-k2", 2)):
        cfg = team.mission_config(team.Task("env1", variant, 0, 30.0))
        assert cfg.uavs == k and cfg.team_uavs == k
    assert team.mission_config(team.Task("env1", "k2", 0, 30.0)).coupling == "value"
    assert team.mission_config(team.Task("env1", "paper-k2", 0, 30.0)).coupling == "utility"


def test_ratio_and_targets(team: ModuleType) -> None:
    rows = [_row("k1", 20.0), _row("k2", 12.0), _row("k3", 11.0), _row("paper-k2", None)]
    lines = team.table(rows, ["env1"], ["k1", "k2", "k3", "paper-k2"])
    k2 = next(line for line in lines if "| k2 |" in line)
    assert "| 0.60 |" in k2 and k2.endswith("| yes |")
    assert next(line for line in lines if "| paper-k2 |" in line).endswith("| no |")
    verdicts = team.targets(rows, ["env1"])
    assert any("2 UAVs" in v and "met" in v for v in verdicts)
    assert any("3 UAVs" in v and "missed" in v for v in verdicts)
    assert any("planning step 0.15 s" in v and "met" in v for v in verdicts)
    slow = [*rows[:2], _row("k3", 11.0, step=2.5)]
    assert any("planning step 2.50 s" in v and "missed" in v for v in team.targets(slow, ["env1"]))


def test_one_uav_rows_are_compared_with_the_committed_table(team: ModuleType, tmp_path) -> None:
    (tmp_path / "planners-runs.csv").write_text(
        "env,method,seed,t_exp80_min,t_exp95_min,n_tours,exp_at_30_pct\n"
        "env1,value-gaze,0,5.0,12.0,10,97.0\nenv1,value-gaze,1,5.0,,10,97.0\n"
    )
    rows = [{**_row("k1", 12.0), "seed": 0}, {**_row("k1", 12.0), "seed": 1}]
    lines = team.one_uav_unchanged(rows, tmp_path)
    assert len(lines) == 3 and "| 1/2 |" in lines[2]
    assert "seed 1: t_exp95_min 12 vs —" in lines[2]  # reached here, not in the committed run


@pytest.fixture(scope="module")
def team_joint() -> ModuleType:
    return load_benchmark("team_joint", "team_joint_bench")


def test_joint_benchmark_row_is_validated(team_joint: ModuleType) -> None:
    row = team_joint.solve_one(team_joint.INSTANCES / "coupled-n20-s0.json", 2, 20.0, 0)
    assert row["valid"] and row["status"] == "optimal"
    assert row["joint_objective"] >= row["value_objective"] - 1e-6
    assert row["uav_reward_nodes"] > 0 and row["ugv_reward_nodes"] > 0


def test_joint_benchmark_flags_a_proven_answer_below_the_value_coupling(
    team_joint: ModuleType, monkeypatch
) -> None:
    import dataclasses

    real = team_joint.solve_coupled

    def worse(inst, *, coupling, **kw):
        result = real(inst, coupling=coupling, **kw)
        if coupling == "joint":
            return dataclasses.replace(result, objective=result.objective - 50.0)
        return result

    monkeypatch.setattr(team_joint, "solve_coupled", worse)
    row = team_joint.solve_one(team_joint.INSTANCES / "coupled-n20-s0.json", 2, 20.0, 0)
    assert not row["valid"] and "< value" in row["problems"]
