"""The committed routes above the published best known values hold on the benchmark files.

Every row of ``benchmarks/results/best_known_improvements.csv`` is re-checked with
:func:`eace_opt.validation.validate` against the instance read from the benchmark folder:
a feasible route within the budget whose recounted reward equals ``our_objective`` and
exceeds ``best_known``. A row marked proven optimal is proven by its own re-run or by the
committed ``milp-gsec``/SCIP run its ``proof_in`` names. Corrupted rows must fail the same
checks.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import load_all_best_known
from eace_opt.io.solution import route_from_ids
from eace_opt.validation import validate

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
CSV_PATH = RESULTS / "best_known_improvements.csv"


def committed_rows() -> list[dict[str, str]]:
    """The rows of the committed CSV (empty when it is absent)."""
    if not CSV_PATH.exists():
        return []
    with CSV_PATH.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def route_ids(text: str) -> list[int]:
    """Node ids of a route written with ``-`` or spaces between them."""
    return [int(tok) for tok in text.replace("-", " ").split()]


def check_row(instance: OPInstance, row: dict[str, str]) -> list[str]:
    """Every reason the row does not hold on ``instance`` (empty when it holds)."""
    problems: list[str] = []
    try:
        route = route_from_ids(instance, route_ids(row["route"]))
    except Exception as exc:
        return [f"route unreadable: {exc}"]
    report = validate(instance, route)
    problems += list(report.violations)
    if report.length > instance.budget + 1e-9:
        problems.append(f"length {report.length:g} > budget {instance.budget:g}")
    ours, best = float(row["our_objective"]), float(row["best_known"])
    if report.objective != ours:
        problems.append(f"recounted reward {report.objective:g} != our_objective {ours:g}")
    if not report.objective > best:
        problems.append(f"recounted reward {report.objective:g} does not exceed {best:g}")
    if float(row["budget"]) != instance.budget:
        problems.append(f"budget {row['budget']} != the file's {instance.budget:g}")
    return problems


def proof_problems(row: dict[str, str], results: Path) -> list[str]:
    """Every reason a row marked proven optimal lacks a proof (empty when it has one): its own
    re-run closed the gap, or ``proof_in`` names a CSV under ``results`` holding a valid
    gsec/scip run of the instance, optimal with bound = objective = ``our_objective``."""
    if row["proven_optimal"] != "True":
        return []
    ours = float(row["our_objective"])
    if float(row["bound"]) != ours:
        return [f"bound {row['bound']} != our_objective {ours:g}"]
    if not row.get("proof_in"):
        return [] if row["status"] == "optimal" else [f"status {row['status']} without proof_in"]
    path = results / row["proof_in"]
    if not path.is_file():
        return [f"proof_in {row['proof_in']} is not a committed file"]
    with path.open(newline="", encoding="utf-8") as fh:
        for run in csv.DictReader(fh):
            if (
                run.get("instance") == row["instance"]
                and (run.get("formulation"), run.get("backend")) == ("gsec", "scip")
                and run.get("status") == "optimal"
                and run.get("valid") == "True"
                and float(run["objective"]) == ours == float(run["bound"])
            ):
                return []
    return [f"no proven gsec/scip run at {ours:g} for the instance in {row['proof_in']}"]


def test_proof_check_fails_on_corrupted_proofs(tmp_path: Path) -> None:
    """A proof recorded elsewhere passes only when that run proved exactly this value."""
    run = {
        "instance": "a.oplib", "formulation": "gsec", "backend": "scip", "status": "optimal",
        "valid": "True", "objective": "12.0", "bound": "12.0",
    }  # fmt: skip
    (tmp_path / "runs.csv").write_text(",".join(run) + "\n" + ",".join(run.values()) + "\n")
    row = {
        "instance": "a.oplib", "our_objective": "12", "bound": "12", "status": "feasible",
        "proven_optimal": "True", "proof_in": "runs.csv",
    }  # fmt: skip
    assert proof_problems(row, tmp_path) == []
    corrupted = {
        "other value": {**row, "our_objective": "11", "bound": "11"},
        "bound above": {**row, "bound": "13"},
        "missing file": {**row, "proof_in": "gone.csv"},
        "other instance": {**row, "instance": "b.oplib"},
        "no proof at all": {**row, "proof_in": ""},
    }
    for name, bad in corrupted.items():
        assert proof_problems(bad, tmp_path), name
    for key, value in {"status": "time_limit", "backend": "highs", "bound": "13.0"}.items():
        text = ",".join(run) + "\n" + ",".join({**run, key: value}.values()) + "\n"
        (tmp_path / "runs.csv").write_text(text)
        assert proof_problems(row, tmp_path), key


def test_the_table_is_committed() -> None:
    """The CSV exists and has rows with routes."""
    rows = committed_rows()
    assert rows, f"{CSV_PATH.name} is missing or empty"
    assert all(r["route"] and r["validated"] == "True" for r in rows)


@pytest.mark.parametrize("row", committed_rows(), ids=lambda r: Path(r["instance"]).stem)
def test_committed_route_beats_best_known(bench_root: Path, row: dict[str, str]) -> None:
    """The route is feasible, scores ``our_objective``, above the folder's best known."""
    instance = read_instance(bench_root / row["instance"])
    assert check_row(instance, row) == []
    published = load_all_best_known(bench_root)[row["instance"]]
    assert float(row["best_known"]) == published.best_known
    assert (row["best_known_proven"] == "True") == published.proven_optimal
    assert int(row["n_nodes"]) == instance.num_nodes
    assert proof_problems(row, RESULTS) == []


def _longer(instance: OPInstance, row: dict[str, str]) -> dict[str, str]:
    """The row with every unvisited node inserted before the return to the depot, and the
    objective of that longer route (so only the budget is broken)."""
    ids = route_ids(row["route"])
    assert instance.node_ids is not None
    extra = [int(i) for i in instance.node_ids if int(i) not in ids]
    longer = [*ids[:-1], *extra, ids[-1]]
    reward = instance.route_objective(route_from_ids(instance, longer))
    return {**row, "route": "-".join(map(str, longer)), "our_objective": f"{reward:g}"}


def _corruptions(instance: OPInstance, row: dict[str, str]) -> dict[str, dict[str, str]]:
    ids = route_ids(row["route"])
    return {
        "longer than the budget": _longer(instance, row),
        "objective raised": {**row, "our_objective": str(float(row["our_objective"]) + 1)},
        "objective lowered": {**row, "our_objective": str(float(row["our_objective"]) - 1)},
        "not above best known": {**row, "best_known": row["our_objective"]},
        "node repeated": {**row, "route": "-".join(map(str, [*ids[:2], *ids[1:]]))},
        "node dropped": {**row, "route": "-".join(map(str, [ids[0], *ids[2:]]))},
    }


TINY = """NAME : tiny
TYPE : OP
DIMENSION : 5
COST_LIMIT : 20
EDGE_WEIGHT_TYPE : EUC_2D
NODE_COORD_SECTION
1 0 0
2 5 0
3 5 5
4 0 5
5 40 40
NODE_SCORE_SECTION
1 0
2 3
3 4
4 5
5 100
DEPOT_SECTION
1
-1
EOF
"""


def test_check_fails_on_corrupted_rows(tmp_path: Path) -> None:
    """A small OPLib file: the honest row passes, every corruption is caught."""
    path = tmp_path / "tiny.oplib"
    path.write_text(TINY)
    instance = read_instance(path)
    row = {
        "instance": "tiny.oplib",
        "budget": "20",
        "best_known": "11",
        "our_objective": "12",
        "route": "1-2-3-4-1",
    }
    assert check_row(instance, row) == []
    for name, bad in _corruptions(instance, row).items():
        assert check_row(instance, bad), name
    assert any("budget" in p for p in check_row(instance, _longer(instance, row)))


def test_committed_row_fails_when_corrupted(bench_root: Path) -> None:
    """The first committed row, corrupted in each way, fails the check."""
    rows = committed_rows()
    if not rows:
        pytest.skip(f"{CSV_PATH.name} has no rows")
    instance = read_instance(bench_root / rows[0]["instance"])
    assert check_row(instance, rows[0]) == []
    for name, bad in _corruptions(instance, rows[0]).items():
        assert check_row(instance, bad), name
    longer = check_row(instance, _longer(instance, rows[0]))
    assert longer and all("budget" in p for p in longer), longer


def test_a_recorded_route_is_kept_only_when_it_holds(tmp_path: Path) -> None:
    """benchmarks/best_known.py lists a sweep's recorded route only when it validates, scores
    its recorded objective and beats the best known; corrupted records are refused."""
    from benchmark_modules import load_benchmark

    from eace_opt.io.benchmarks import BestKnown

    bk_mod = load_benchmark("best_known", "best_known_bench")
    (tmp_path / "tiny.oplib").write_text(TINY)
    best = BestKnown("oplib_gen1", "tiny.oplib", 5, 20.0, 11.0, False, "test")

    def record(route: list[int], objective: float) -> object:
        cand = bk_mod.Candidate("tiny.oplib", best, objective, "grasp", "op_scale.csv", 0,
                                {"iterations": 7})  # fmt: skip
        return bk_mod.RecordedRoute(cand, route, 60.0)

    row = bk_mod.check_recorded(tmp_path, record([1, 2, 3, 4, 1], 12.0))
    assert row is not None and row["our_objective"] == "12" and row["validated"] is True
    assert row["recorded_in"] == "op_scale.csv" and row["route"] == "1-2-3-4-1"
    corrupted = {
        "over the budget": ([1, 2, 3, 5, 4, 1], 112.0),
        "objective claimed too high": ([1, 2, 3, 4, 1], 13.0),
        "not above the best known": ([1, 2, 3, 1], 7.0),
        "unknown node": ([1, 2, 9, 1], 12.0),
    }
    for name, (route, objective) in corrupted.items():
        assert bk_mod.check_recorded(tmp_path, record(route, objective)) is None, name


def test_recorded_routes_come_from_both_sweeps(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The best valid route above the best known is taken per instance over the 60 s and the
    600 s sweep files (the earlier file on ties); invalid, routeless or not-better rows never."""
    from benchmark_modules import load_benchmark

    from eace_opt.io.benchmarks import LARGE_OPLIB, BestKnown

    bk_mod = load_benchmark("best_known", "best_known_bench")
    head = "instance,objective,valid,route,seed,iterations,cpu_s\n"
    first, second = tmp_path / "op_scale.csv", tmp_path / "op_scale-restart.csv"
    first.write_text(
        head
        + "a-gen1-50,12,True,1-2-1,0,10,60\n"
        + "b-gen1-50,15,True,1-3-1,0,11,60\n"
        + "c-gen1-50,30,False,1-4-1,0,12,60\n"
    )
    second.write_text(
        head
        + "a-gen1-50,14,True,1-5-1,0,100,600\n"
        + "b-gen1-50,15,True,1-6-1,0,101,600\n"
        + "c-gen1-50,9,True,1-7-1,0,102,600\n"
        + "d-gen1-50,20,True,,0,103,600\n"
    )
    monkeypatch.setattr(bk_mod, "SCALE_CSVS", (first, second))
    best = {
        f"{LARGE_OPLIB}/instances/gen1/{name}-gen1-50.oplib": BestKnown(
            "oplib_gen1", f"{name}-gen1-50.oplib", 5, 20.0, 10.0, False, "test"
        )
        for name in "abcd"
    }
    found = {Path(r.cand.instance).stem: r for r in bk_mod.scale_candidates(best)}
    assert sorted(found) == ["a-gen1-50", "b-gen1-50"]
    a, b = found["a-gen1-50"], found["b-gen1-50"]
    assert (a.cand.objective, a.route, a.cand.source) == (14.0, [1, 5, 1], second.name)
    assert a.cand.options == {"iterations": 100} and a.cpu_s == 600.0
    assert (b.route, b.cand.source) == ([1, 3, 1], first.name)
