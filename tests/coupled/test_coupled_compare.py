"""Coupled comparison harness and the coupled tour plot (smoke-level but checked)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pytest

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.compare import compare_coupled, parse_method
from eace_opt.coupled.generate import generate_coupled
from eace_opt.plotting.coupled import plot_coupled_tour


def test_compare_reports_loss_against_the_joint_optimum() -> None:
    insts = [generate_coupled(14, seed=s, reward_fraction=0.4) for s in (0, 1)]
    cmp = compare_coupled(insts, ["utility+greedy", "utility+milp-mtz", "joint"], seeds=2)
    assert all(r.valid for r in cmp.records)
    assert len(cmp.records) == 2 * (2 + 1 + 1)
    for inst in insts:
        assert cmp.proven[inst.name]
        assert cmp.loss_pct(inst.name, "joint") == pytest.approx(0.0)
        for m in ("utility+greedy", "utility+milp-mtz"):
            assert cmp.loss_pct(inst.name, m) >= -1e-9
    rows = cmp.rows()
    assert rows[0]["joint:loss_pct"] == pytest.approx(0.0) and rows[0]["proven"]


def test_parse_method_rejects_bad_names() -> None:
    assert parse_method("utility+grasp") == ("utility", "grasp")
    assert parse_method("joint") == ("joint", "")
    for bad in ("utility", "magic+grasp", "utility+nosuch"):
        with pytest.raises(ValueError):
            parse_method(bad)


def test_plot_draws_both_walks() -> None:
    inst = generate_coupled(30, seed=1)
    res = solve_coupled(inst, solver="greedy")
    ax = plot_coupled_tour(inst, res)
    labels = {t.get_text() for t in ax.get_legend().get_texts()}
    assert {"σ_ugv", "σ_uav", "release", "collect"} <= labels
    assert "objective" in ax.get_title()


def test_table_has_a_row_per_instance() -> None:
    from eace_opt.cli.compare_coupled import coupled_table

    inst = generate_coupled(12, seed=0, reward_fraction=0.4)
    table = coupled_table(compare_coupled([inst], ["utility+greedy", "joint"]))
    assert table.row_count == 1 and len(table.columns) == 2 + 3 * 2


def test_cli_helper_writes_files_and_never_overwrites(tmp_path) -> None:
    import argparse

    from eace_opt.cli.compare_coupled import run
    from eace_opt.coupled.compare import methods_from_solvers
    from eace_opt.errors import OutputExistsError

    assert methods_from_solvers("greedy") == ("utility+greedy", "joint")
    assert methods_from_solvers("joint,utility+greedy") == ("joint", "utility+greedy")
    inst = generate_coupled(12, seed=1, reward_fraction=0.4)
    args = argparse.Namespace(
        solvers="greedy", time_limit=None, seeds=1, output=tmp_path, force=False
    )
    assert run(args, [inst]) == 0
    assert (tmp_path / "compare-coupled.csv").read_text().startswith("instance,optimum,proven")
    with pytest.raises(OutputExistsError):
        run(args, [inst])
