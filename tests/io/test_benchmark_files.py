"""The public benchmark folder: every file reads, every verified route attains best_known.

The folder is ``$EACE_BENCHMARKS`` or ``../shared/benchmarks/op`` next to the repository;
these tests skip when it is absent. ``milp-mtz`` is checked against ``best_known`` on a
representative subset of the Tsiligirides sets (the small budgets of each set, a few
seconds in all); the full 49-file run takes far longer with the MTZ model (see the io/CLI
notes in the report) and belongs to ``benchmarks/``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from eace_opt.io import read_instance, read_solution, route_from_ids
from eace_opt.io.benchmarks import (
    BENCHMARK_SETS,
    benchmark_dir,
    benchmark_set,
    iter_benchmark_files,
    load_best_known,
    load_verified_routes,
)
from eace_opt.result import Status
from eace_opt.solvers.registry import solve
from eace_opt.validation import validate

MTZ_SUBSET = (
    "tsiligirides/set_1/tsiligirides_problem_1_budget_05.txt",
    "tsiligirides/set_1/tsiligirides_problem_1_budget_10.txt",
    "tsiligirides/set_1/tsiligirides_problem_1_budget_15.txt",
    "tsiligirides/set_2/tsiligirides_problem_2_budget_15.txt",
    "tsiligirides/set_2/tsiligirides_problem_2_budget_20.txt",
    "tsiligirides/set_3/tsiligirides_problem_3_budget_015.txt",
)
"""Tsiligirides files ``milp-mtz`` solves to optimality in seconds."""

SOL_SCORE_CAVEATS = {"rat195-gen3-50", "tsp225-gen3-50", "a280-gen3-50"}
"""gen3 instances rescored upstream after EA4OP wrote its ``.sol`` files (see the README)."""


def test_every_file_is_listed_once(bench_root: Path) -> None:
    files = [str(p.relative_to(bench_root)) for p in iter_benchmark_files(bench_root)]
    best = load_best_known(bench_root)
    routes = load_verified_routes(bench_root)
    assert len(files) == len(set(files)) == 224
    assert set(files) == set(best) == set(routes)


def test_every_file_reads_and_its_verified_route_attains_best_known(bench_root: Path) -> None:
    best = load_best_known(bench_root)
    routes = load_verified_routes(bench_root)
    failures = []
    for path in iter_benchmark_files(bench_root):
        rel = str(path.relative_to(bench_root))
        row = best[rel]
        inst = read_instance(path)
        assert benchmark_set(bench_root, path) == row.set
        assert inst.num_nodes == row.n_nodes, rel
        assert inst.budget == row.budget, rel
        assert inst.is_tour == row.set.startswith("oplib"), rel
        route = routes[rel].indices(inst)
        report = validate(inst, route)
        if not report.ok or report.objective != row.best_known:
            failures.append((rel, report.objective, row.best_known, report.violations))
        assert report.length == pytest.approx(routes[rel].length, abs=1e-5), rel
    assert not failures


def test_ea4op_solutions_are_feasible_and_score_as_stated(bench_root: Path) -> None:
    sol_root = bench_root / "oplib" / "solutions" / "ea4op"
    checked = 0
    for path in iter_benchmark_files(bench_root, ["oplib_gen1", "oplib_gen2", "oplib_gen3"]):
        sol = sol_root / path.parent.name / (path.stem + ".sol")
        inst = read_instance(path)
        data = read_solution(sol)
        route = route_from_ids(inst, data["route_ids"], path=sol)
        report = validate(inst, route)
        assert report.ok, (path.name, report.violations)
        assert report.length == float(data["header"]["ROUTE_COST"]), path.name
        if path.stem not in SOL_SCORE_CAVEATS:
            assert report.objective == float(data["header"]["ROUTE_SCORE"]), path.name
        checked += 1
    assert checked == 135


def test_unknown_set_is_rejected(bench_root: Path) -> None:
    with pytest.raises(KeyError, match="unknown benchmark set"):
        list(iter_benchmark_files(bench_root, ["nope"]))
    assert set(BENCHMARK_SETS) == {row.set for row in load_best_known(bench_root).values()}


@pytest.mark.parametrize("rel", MTZ_SUBSET)
def test_milp_mtz_reproduces_best_known_on_tsiligirides(bench_root: Path, rel: str) -> None:
    inst = read_instance(bench_root / rel)
    best = load_best_known(bench_root)[rel]
    res = solve(inst, "milp-mtz", time_limit=120)
    assert res.status is Status.OPTIMAL
    assert res.objective == best.best_known
    assert validate(inst, res).ok


def test_benchmark_dir_follows_the_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("EACE_BENCHMARKS", str(tmp_path))
    assert benchmark_dir() == tmp_path
    monkeypatch.setenv("EACE_BENCHMARKS", str(tmp_path / "absent"))
    assert benchmark_dir() is None


def test_the_large_oplib_best_knowns_join_the_folder_table(bench_root: Path) -> None:
    from eace_opt.io.benchmarks import LARGE_OPLIB, load_all_best_known

    small = load_best_known(bench_root)
    every = load_all_best_known(bench_root)
    large = {k: v for k, v in every.items() if k.startswith(f"{LARGE_OPLIB}/")}
    if not (bench_root / LARGE_OPLIB / "best_known.csv").is_file():
        pytest.skip("the oplib-large folder is absent")
    assert len(large) == 123 and set(every) == set(small) | set(large)
    for key, row in large.items():
        assert row.instance_file == key and (bench_root / key).is_file(), key
        assert row.n_nodes > 400
