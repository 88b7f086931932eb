"""The Tsiligirides sets solved by milp-gsec reproduce best_known.csv (proven optima); the
ablation mode of ``benchmarks/exact.py`` stays in step with the solver's components."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest

from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir, iter_benchmark_files, load_best_known
from eace_opt.result import Status
from eace_opt.solvers.cutloop import CUT_FAMILIES
from eace_opt.solvers.exact import GSEC_FLAGS
from eace_opt.solvers.registry import check_arguments, solve
from eace_opt.validation import validate

ROOT = benchmark_dir()


def _files() -> list[Path]:
    if ROOT is None:
        return []
    files = list(iter_benchmark_files(ROOT, ["tsiligirides_2"]))
    for name in ("tsiligirides_1", "tsiligirides_3"):
        files += list(iter_benchmark_files(ROOT, [name]))[::4]
    return files


@pytest.mark.slow
@pytest.mark.skipif(ROOT is None, reason="benchmark folder not found (set EACE_BENCHMARKS)")
@pytest.mark.parametrize("path", _files(), ids=lambda p: p.stem)
def test_tsiligirides_reproduces_best_known(path: Path) -> None:
    assert ROOT is not None
    best = load_best_known(ROOT)[path.relative_to(ROOT).as_posix()]
    inst = read_instance(path)
    res = solve(inst, "milp-gsec", time_limit=120, warm_start="greedy")
    assert validate(inst, res).ok
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(best.best_known)


def _benchmark_script() -> ModuleType:
    """``benchmarks/exact.py`` loaded from its path (it is a script, not a package module)."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "exact.py"
    spec = importlib.util.spec_from_file_location("exact_benchmark", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_ablation_configurations_are_solver_options_and_cover_every_component() -> None:
    bench = _benchmark_script()
    assert bench.CUT_FAMILIES == CUT_FAMILIES and bench.FLAGS == GSEC_FLAGS
    for options in bench.ABLATION.values():
        check_arguments("milp-gsec", options=options)
    switched = {label.removeprefix("no-") for label in bench.ABLATION if label.startswith("no-")}
    assert switched == {*CUT_FAMILIES, *GSEC_FLAGS}


def test_hardest_instances_are_the_slowest_gsec_scip_runs(tmp_path: Path) -> None:
    bench = _benchmark_script()
    head = "instance,formulation,backend,seconds\n"
    (tmp_path / "exact_classic.csv").write_text(
        head + "a,gsec,scip,3\nb,gsec,scip,30\nc,flow,highs,99\n"
    )
    (tmp_path / "exact_oplib.csv").write_text(head + "d,gsec,scip,12\nb,gsec,scip,1\n")
    assert bench.hardest_instances(tmp_path, 2) == ["b", "d"]
    assert bench.hardest_instances(tmp_path, 9) == ["b", "d", "a"]
