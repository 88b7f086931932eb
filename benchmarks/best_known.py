"""Routes of ours that beat the published best known values, re-solved and validated.

The committed result CSVs (``exact_*.csv``, ``heuristic_*.csv``, ``quiet/*.csv`` in
``benchmarks/results/``) are scanned for runs whose ``objective`` exceeds ``best_known`` of
the benchmark folder's ``best_known.csv``. Each such instance is solved again through the CLI
with the run that found the value:

* ``milp-gsec`` on SCIP (time limit of the run, at most ``--max-time``) when that run proved
  its value optimal;
* otherwise the seeded ``grasp`` run with the highest objective, with ``--set
  iterations=N`` (``N`` = the iterations the time-limited run did), which replays it exactly
  whatever the machine load.

The written solution goes through ``eace validate`` (exit code 0 required) and its route is
recounted with :func:`eace_opt.validation.validate`. Only rows whose route validates and whose
recounted objective exceeds the best known go to
``benchmarks/results/best_known_improvements.csv`` (rewritten atomically after every
instance; instances already in it are skipped, so an interrupted run resumes) and to the
table ``best_known_improvements.md``.

Rows of ``op_scale.csv`` and ``op_scale-restart.csv`` (GRASP on the OPLib instances above
400 nodes at 60 s and 600 s, whose best known values are in ``oplib-large/best_known.csv``)
carry the route the run found. Those are not re-solved (a replay costs the run's minutes
again): the best recorded route per instance is read back and recounted with
:func:`~eace_opt.validation.validate`, and kept when it holds and scores the recorded
objective, above the best known. ``options`` names the replay (the seed and
``iterations=N``; restarts count iterations, so the replay is exact), and ``recorded_in`` is
the CSV that recorded it.

``--attach-proofs`` solves nothing: a row whose route is not proven optimal becomes proven
when a committed ``milp-gsec``/SCIP run on the same instance closed its gap (status
``optimal``, bound = objective) at exactly the row's validated objective. The row keeps its
route and status and names that run's CSV in ``proof_in``.

``--prove SUBSTRING`` re-solves the matching instances with ``milp-gsec`` on SCIP for
``--max-time`` seconds instead, and keeps that row when it scores more than the recorded one,
or as much with a proof of optimality.

Run: ``.venv/bin/python benchmarks/best_known.py [--only SUBSTRING] [--prove SUBSTRING]
[--max-time 600] [--list]``.
"""

from __future__ import annotations

import argparse
import csv
import io
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from eace_opt.atomic import atomic_write_text
from eace_opt.io import read_instance, read_solution, result_from_dict
from eace_opt.io.benchmarks import LARGE_OPLIB, BestKnown, benchmark_dir, load_all_best_known
from eace_opt.io.solution import route_from_ids
from eace_opt.validation import validate

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
CSV_PATH = RESULTS / "best_known_improvements.csv"
MD_PATH = RESULTS / "best_known_improvements.md"
SOURCES = ("exact_*.csv", "heuristic_*.csv", "quiet/*.csv", "quiet/*/*.csv")
# the large-instance sweeps whose rows carry their routes (earlier file first: it wins ties)
SCALE_CSVS = (RESULTS / "op_scale.csv", RESULTS / "op_scale-restart.csv")


def _eace() -> list[str]:
    """The ``eace`` command of this interpreter's environment (else the one on PATH)."""
    local = Path(sys.executable).parent / "eace"
    return [str(local)] if local.exists() else [shutil.which("eace") or "eace"]


EACE = _eace()

COLUMNS = [
    "instance",
    "set",
    "n_nodes",
    "budget",
    "best_known",
    "best_known_proven",
    "our_objective",
    "improvement",
    "improvement_pct",
    "solver",
    "seed",
    "options",
    "status",
    "bound",
    "proven_optimal",
    "proof_in",
    "length",
    "validated",
    "recorded_objective",
    "recorded_in",
    "solve_s",
    "load_before",
    "load_after",
    "route",
]


@dataclass
class Candidate:
    """One instance with a recorded objective above its best known value, and how to redo it."""

    instance: str
    best: BestKnown
    objective: float
    solver: str
    source: str
    seed: int | None = None
    options: dict[str, Any] = field(default_factory=dict)
    time_limit: float | None = None

    def cli_args(self) -> list[str]:
        """The ``eace solve`` flags of the re-run (instance and output excluded)."""
        args = ["--solver", self.solver]
        if self.seed is not None:
            args += ["--seed", str(self.seed)]
        if self.time_limit is not None:
            args += ["--time-limit", f"{self.time_limit:g}"]
        for key, value in self.options.items():
            flag = "--backend" if key == "backend" else "--set"
            args += [flag, str(value) if key == "backend" else f"{key}={value}"]
        return args

    def options_text(self) -> str:
        """The options as ``key=value`` pairs separated by spaces."""
        opts = dict(self.options)
        if self.time_limit is not None:
            opts["time_limit"] = f"{self.time_limit:g}"
        return " ".join(f"{k}={v}" for k, v in opts.items())


def _float(text: str | None) -> float | None:
    try:
        return float(text) if text not in (None, "") else None
    except ValueError:
        return None


def recorded_rows() -> list[tuple[str, dict[str, str]]]:
    """Every row of the result CSVs that has ``instance`` and ``objective``, with its file."""
    out: list[tuple[str, dict[str, str]]] = []
    for pattern in SOURCES:
        for path in sorted(RESULTS.glob(pattern)):
            if path.name == CSV_PATH.name:
                continue
            with path.open(newline="", encoding="utf-8") as fh:
                for row in csv.DictReader(fh):
                    if row.get("instance") and _float(row.get("objective")) is not None:
                        out.append((path.relative_to(RESULTS).as_posix(), row))
    return out


def _gsec_scip_optimal(row: dict[str, str]) -> bool:
    """Whether the run is ``milp-gsec`` on SCIP ending with status ``optimal``."""
    return (row.get("formulation"), row.get("backend"), row.get("status")) == (
        "gsec",
        "scip",
        "optimal",
    )


def find_candidates(best_known: dict[str, BestKnown], max_time: float) -> list[Candidate]:
    """Per instance, the re-run of its best recorded objective above the best known value.

    A proven-optimal ``milp-gsec``/SCIP run is preferred; else the best seeded grasp run
    (lowest seed on ties); else the best exact run.
    """
    by_inst: dict[str, list[tuple[float, str, dict[str, str]]]] = {}
    for source, row in recorded_rows():
        bk = best_known.get(row["instance"])
        obj = _float(row["objective"])
        if bk is None or obj is None or row.get("valid", "True") != "True":
            continue
        if obj > bk.best_known + 1e-9:
            by_inst.setdefault(row["instance"], []).append((obj, source, row))
    out: list[Candidate] = []
    for inst, runs in by_inst.items():
        top = max(obj for obj, _, _ in runs)
        best = [(s, r) for obj, s, r in runs if obj == top]
        exact = [(s, r) for s, r in best if "formulation" in r]
        proven = [(s, r) for s, r in exact if _gsec_scip_optimal(r)]
        heur = sorted(((s, r) for s, r in best if "seed" in r), key=lambda x: int(x[1]["seed"]))
        bk = best_known[inst]
        if proven:
            s, r = proven[0]
            limit = min(float(r["time_limit"]), max_time)
            out.append(Candidate(inst, bk, top, "milp-gsec", s, None, {"backend": "scip"}, limit))
        elif heur:
            s, r = heur[0]
            opts = {"iterations": int(r["iterations"])}
            out.append(Candidate(inst, bk, top, "grasp", s, int(r["seed"]), opts))
        elif exact:
            s, r = exact[0]
            limit = min(float(r["time_limit"]), max_time)
            solver = f"milp-{r['formulation']}"
            out.append(Candidate(inst, bk, top, solver, s, None, {"backend": r["backend"]}, limit))
    # proven values first, then the small instances
    out.sort(key=lambda c: (c.solver == "grasp", c.best.n_nodes, c.instance))
    return out


@dataclass
class RecordedRoute:
    """A run of ``op_scale.csv`` above the best known, with the route it recorded."""

    cand: Candidate
    route: list[int]
    cpu_s: float


def _scale_rows() -> list[tuple[str, dict[str, str]]]:
    """The rows of the large-instance sweep CSVs present, each with its file name."""
    out: list[tuple[str, dict[str, str]]] = []
    for path in SCALE_CSVS:
        if path.is_file():
            with path.open(newline="", encoding="utf-8") as fh:
                out += [(path.name, row) for row in csv.DictReader(fh)]
    return out


def scale_candidates(best_known: dict[str, BestKnown]) -> list[RecordedRoute]:
    """The valid runs of the large-instance sweeps above the best known that recorded a route
    (best run per instance over all limits, the first recorded on ties)."""
    by_stem = {Path(k).stem: k for k in best_known if k.startswith(f"{LARGE_OPLIB}/")}
    best: dict[str, RecordedRoute] = {}
    for source, row in _scale_rows():
        key = by_stem.get(row.get("instance", ""))
        obj = _float(row.get("objective"))
        if key is None or obj is None or row.get("valid") != "True" or not row.get("route"):
            continue
        bk = best_known[key]
        if obj <= bk.best_known + 1e-9:
            continue
        cand = Candidate(
            key, bk, obj, "grasp", source, int(row["seed"]),
            {"iterations": int(row["iterations"])},
        )  # fmt: skip
        ids = [int(t) for t in row["route"].split("-")]
        old = best.get(key)
        if old is None or obj > old.cand.objective:
            best[key] = RecordedRoute(cand, ids, float(row["cpu_s"]))
    return sorted(best.values(), key=lambda r: (r.cand.best.n_nodes, r.cand.instance))


def _row_head(cand: Candidate, objective: float) -> dict[str, Any]:
    """The CSV columns that name the instance, its best known value, our validated
    ``objective`` and the run (the budget with every digit: large ones have more than 6)."""
    bk = cand.best.best_known
    return {
        "instance": cand.instance,
        "set": cand.best.set,
        "n_nodes": cand.best.n_nodes,
        "budget": f"{cand.best.budget:.15g}",
        "best_known": f"{bk:g}",
        "best_known_proven": cand.best.proven_optimal,
        "our_objective": f"{objective:g}",
        "improvement": f"{objective - bk:g}",
        "improvement_pct": f"{100.0 * (objective - bk) / bk:.2f}",
        "solver": cand.solver,
        "seed": "" if cand.seed is None else cand.seed,
        "options": cand.options_text(),
    }


def check_recorded(root: Path, rec: RecordedRoute) -> dict[str, Any] | None:
    """The CSV row of a recorded route that holds on the instance file and scores its recorded
    objective above the best known; None (with the reason printed) otherwise."""
    cand = rec.cand
    instance = read_instance(root / cand.instance)
    try:
        route = route_from_ids(instance, rec.route)
    except Exception as exc:  # a corrupted record: report it, keep going
        print(f"  not kept: route unreadable ({exc})")
        return None
    report = validate(instance, route)
    bk = cand.best.best_known
    validated = report.ok and report.objective == cand.objective
    if not validated or report.objective <= bk:
        print(f"  not kept: validated={validated}, objective {report.objective:g} vs {bk:g}")
        return None
    return {
        **_row_head(cand, report.objective),
        "status": "feasible",
        "bound": "",
        "proven_optimal": False,
        "length": f"{report.length:.6g}",
        "validated": True,
        "recorded_objective": f"{cand.objective:g}",
        "recorded_in": cand.source,
        "solve_s": f"{rec.cpu_s:.1f}",
        "load_before": "",
        "load_after": "",
        "route": _route_text(rec.route),
    }


def recorded_proofs() -> dict[str, tuple[float, str]]:
    """Per instance, the optimum a committed ``milp-gsec``/SCIP run proved (bound equal to its
    validated objective), with the CSV it is recorded in."""
    out: dict[str, tuple[float, str]] = {}
    for source, row in recorded_rows():
        obj, bound = _float(row.get("objective")), _float(row.get("bound"))
        if (
            _gsec_scip_optimal(row)
            and row.get("valid") == "True"
            and obj is not None
            and bound is not None
            and bound == obj
        ):
            out.setdefault(row["instance"], (obj, source))
    return out


def attach_proofs(rows: list[dict[str, Any]], proofs: dict[str, tuple[float, str]]) -> int:
    """Mark the rows whose validated objective a committed run proved optimal; how many."""
    count = 0
    for row in rows:
        proof = proofs.get(str(row["instance"]))
        if str(row["proven_optimal"]) == "True" or proof is None:
            continue
        if proof[0] == float(row["our_objective"]):
            row.update(proven_optimal=True, bound=f"{proof[0]:g}", proof_in=proof[1])
            count += 1
    return count


def read_done() -> list[dict[str, str]]:
    """Rows already in the improvements CSV (empty when absent)."""
    if not CSV_PATH.exists():
        return []
    with CSV_PATH.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _route_text(route_ids: list[Any]) -> str:
    return "-".join(str(i) for i in route_ids)


def resolve(root: Path, cand: Candidate, max_time: float) -> dict[str, Any] | None:
    """Re-solve ``cand`` through the CLI, validate it; the CSV row, or None when not better."""
    inst_path = root / cand.instance
    with tempfile.TemporaryDirectory(prefix="best-known-") as tmp:
        out_dir = Path(tmp) / "solutions"
        cmd = [*EACE, "solve", str(inst_path), *cand.cli_args(), "--output", str(out_dir)]
        cmd += ["--format", "json"]
        load0, t0 = os.getloadavg()[0], time.perf_counter()
        proc = subprocess.run(
            cmd, capture_output=True, text=True, timeout=max_time + 120, check=False
        )
        seconds, load1 = time.perf_counter() - t0, os.getloadavg()[0]
        if proc.returncode != 0:
            print(f"  solve failed (exit {proc.returncode}): {proc.stderr.strip()[-300:]}")
            return None
        sols = sorted(out_dir.glob("*.solution.json"))
        if len(sols) != 1:
            print(f"  expected one solution file, found {len(sols)}")
            return None
        sol = sols[0]
        check = subprocess.run(
            [*EACE, "validate", str(inst_path), str(sol)],
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
        )
        data = read_solution(sol)
    print(f"  eace validate: exit {check.returncode}: {check.stdout.strip()}")
    instance = read_instance(inst_path)
    claim = result_from_dict(data, instance)
    report = validate(instance, claim)
    m = re.search(r"feasible: objective ([0-9.eE+-]+)", check.stdout)
    cli_obj = float(m.group(1)) if m else None
    bk = cand.best.best_known
    validated = check.returncode == 0 and report.ok and cli_obj == report.objective
    if not validated or report.objective <= bk:
        print(f"  not kept: validated={validated}, objective {report.objective:g} vs {bk:g}")
        return None
    bound = data.get("bound")
    status = str(data.get("status", ""))
    proven = status == "optimal" and bound is not None and float(bound) <= report.objective
    ids = data.get("route_ids") or [int(i) + 1 for i in data["route"]]
    return {
        **_row_head(cand, report.objective),
        "status": status,
        "bound": "" if bound is None else f"{float(bound):g}",
        "proven_optimal": proven,
        "length": f"{report.length:.6g}",
        "validated": validated,
        "recorded_objective": f"{cand.objective:g}",
        "recorded_in": cand.source,
        "solve_s": f"{seconds:.1f}",
        "load_before": f"{load0:.2f}",
        "load_after": f"{load1:.2f}",
        "route": _route_text(ids),
    }


def _sort_key(row: dict[str, Any]) -> tuple[str, int, str]:
    return (str(row["set"]), int(row["n_nodes"]), str(row["instance"]))


def write_csv(rows: list[dict[str, Any]]) -> None:
    """Rewrite the improvements CSV atomically."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in sorted(rows, key=_sort_key):
        writer.writerow({k: row.get(k, "") for k in COLUMNS})
    atomic_write_text(CSV_PATH, buf.getvalue())


def _machine_line(rows: list[dict[str, Any]]) -> str:
    """The machine and the 1-min load averages around the re-solves (``solve_s`` grows with
    load; objectives, routes and proofs under a time limit that was not reached do not)."""
    loads = [
        float(r[k])
        for r in rows
        for k in ("load_before", "load_after")
        if r.get(k) not in ("", None)
    ]
    sweeps = {p.name for p in SCALE_CSVS}
    recorded = sum(r.get("recorded_in") in sweeps for r in rows)
    unknown = sum(r.get("load_before") in ("", None) for r in rows) - recorded
    text = (
        f"Machine: {os.cpu_count()} cores, {platform.machine()}, "
        f"Python {platform.python_version()}."
    )
    if loads:
        text += f" 1-min load average {min(loads):.2f}-{max(loads):.2f} around the re-solves."
    if unknown:
        text += f" {unknown} rows were solved before the script recorded the load."
    if recorded:
        text += (
            f" {recorded} rows (`recorded_in` = "
            f"{' or '.join(f'`{name}`' for name in sorted(sweeps))}) are routes recorded by "
            "the large-instance sweeps, recounted here, not re-solved; their `solve_s` is the "
            "run's CPU time."
        )
    return text


def write_md(
    rows: list[dict[str, Any]],
    pending: list[Candidate],
    best_known: dict[str, BestKnown],
    notes: list[str] | None = None,
) -> None:
    """Rewrite the Markdown table atomically."""
    rows = sorted(rows, key=_sort_key)
    proven = sum(str(r["proven_optimal"]) == "True" for r in rows)
    lines = [
        "# Objectives above the published best known values",
        "",
        f"{len(rows)} benchmark instances where a route of ours scores above `best_known` of "
        f"the benchmark folder's `best_known.csv` ({proven} of them proven optimal by "
        "`milp-gsec` on SCIP, in the re-run or in the committed run named in `proof_in`). "
        "Every route up to 400 nodes was re-solved with the run that found it "
        "(seeded `grasp` replayed with the same iteration count, or `milp-gsec` on SCIP "
        "under the time limit in `run`), checked by `eace validate` and recounted with "
        "`eace_opt.validation.validate`; `tests/test_best_known_improvements.py` re-checks "
        "the committed routes. Routes and all columns are in `best_known_improvements.csv` "
        "(OPLib node ids, depot first and last). Written by `benchmarks/best_known.py`.",
        "",
        _machine_line(rows),
        *(line for note in notes or [] for line in ("", note)),
        "",
        "| instance | n | budget | best known | proven | ours | + | + % | solver | run | optimal |",
        "| --- | ---: | ---: | ---: | :---: | ---: | ---: | ---: | --- | --- | :---: |",
    ]
    for r in rows:
        run = f"seed {r['seed']}, {r['options']}" if r["seed"] != "" else r["options"]
        lines.append(
            f"| {Path(str(r['instance'])).stem} | {r['n_nodes']} | {r['budget']} "
            f"| {r['best_known']} | {'yes' if str(r['best_known_proven']) == 'True' else 'no'} "
            f"| {r['our_objective']} | {r['improvement']} | {r['improvement_pct']} "
            f"| {r['solver']} | {run} "
            f"| {'yes' if str(r['proven_optimal']) == 'True' else 'no'} |"
        )
    rescored = [
        Path(str(r["instance"])).stem
        for r in rows
        if "rescored" in best_known[str(r["instance"])].source
    ]
    lines += [
        "",
        "Notes.",
        "",
        "* `best known` is the value of the benchmark folder (EA4OP routes of the OPLib "
        "repository, improved where a 120-900 s branch-and-cut found better), a lower "
        "bound where `proven` = no: the literature (Kobeaga et al. 2024) may hold higher "
        "values, so such a row beats the folder's value, not necessarily the best published "
        "one.",
        "* `optimal` = yes only where `milp-gsec` closed the gap (bound = objective) in the "
        "re-run, or in a committed run (`proof_in` in the CSV) whose proven optimum equals "
        "the route's validated objective; the other `grasp` rows are feasible routes "
        "without a proof.",
    ]
    if rescored:
        lines.append(
            f"* {', '.join(rescored)}: the best known is the 2017 EA4OP route rescored with "
            "the gen3 scores regenerated upstream in 2020 (EA4OP optimised the old scores), "
            "so the margin is not a like-for-like comparison with EA4OP."
        )
    if pending:
        names = ", ".join(Path(c.instance).stem for c in pending)
        lines += ["", f"Recorded above the best known but not reproduced: {names}."]
    atomic_write_text(MD_PATH, "\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Find, re-solve and record the improvements; exit 1 when the benchmark folder is absent."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=None, help="only instances whose path contains this")
    ap.add_argument("--max-time", type=float, default=600.0, help="cap per exact re-solve (s)")
    ap.add_argument("--list", action="store_true", help="print the candidates and stop")
    ap.add_argument(
        "--report-only", action="store_true", help="rewrite the Markdown table from the CSV"
    )
    ap.add_argument("--note", action="append", default=[], help="extra line for the report")
    ap.add_argument(
        "--attach-proofs",
        action="store_true",
        help="mark rows proven by a committed milp-gsec/SCIP optimum equal to their objective",
    )
    ap.add_argument(
        "--prove",
        default=None,
        metavar="SUBSTRING",
        help="re-solve the instances whose path contains this with milp-gsec on SCIP for "
        "--max-time s; its row replaces the recorded one when it scores more, or as much "
        "with a proof",
    )
    args = ap.parse_args(argv)
    root = benchmark_dir()
    if root is None:
        print("benchmark folder not found (set EACE_BENCHMARKS)", file=sys.stderr)
        return 1
    best_known = load_all_best_known(root)
    cands = find_candidates(best_known, args.max_time)
    recorded = scale_candidates(best_known)
    if args.only:
        cands = [c for c in cands if args.only in c.instance]
        recorded = [r for r in recorded if args.only in r.cand.instance]
    print(f"{len(cands)} instances with a recorded objective above the best known")
    if args.list:
        for c in cands:
            print(
                f"  {c.instance}: {c.objective:g} > {c.best.best_known:g} ({c.source}, "
                f"{c.solver} {' '.join(c.cli_args()[2:])})"
            )
        return 0
    rows: list[dict[str, Any]] = read_done()
    done = {r["instance"] for r in rows}

    def pending() -> list[Candidate]:
        return [c for c in [*cands, *(r.cand for r in recorded)] if c.instance not in done]

    if args.attach_proofs:
        count = attach_proofs(rows, recorded_proofs())
        write_csv(rows)
        write_md(rows, pending(), best_known, args.note)
        print(f"{count} rows proven by a committed milp-gsec/SCIP run")
        return 0
    if args.report_only:
        write_md(rows, pending(), best_known, args.note)
        return 0
    failed: list[Candidate] = []
    for k, rec in enumerate(recorded, 1):
        old = next((r for r in rows if r["instance"] == rec.cand.instance), None)
        if old is not None and float(old["our_objective"]) >= rec.cand.objective:
            continue
        print(f"[{k}/{len(recorded)}] {rec.cand.instance}: recorded route {rec.cand.objective:g}")
        row = check_recorded(root, rec)
        if row is None:
            failed.append(rec.cand)
            continue
        if old is not None:
            rows.remove(old)
        rows.append(row)
        done.add(rec.cand.instance)
    if recorded:
        write_csv(rows)
    for k, cand in enumerate(cands, 1):
        old = next((r for r in rows if r["instance"] == cand.instance), None)
        prove = bool(args.prove) and args.prove in cand.instance
        if prove:
            cand = replace(
                cand,
                solver="milp-gsec",
                seed=None,
                options={"backend": "scip"},
                time_limit=args.max_time,
            )
        elif cand.instance in done:
            print(f"[{k}/{len(cands)}] {cand.instance}: already recorded, skipped")
            continue
        print(
            f"[{k}/{len(cands)}] {cand.instance}: recorded {cand.objective:g} > "
            f"{cand.best.best_known:g}; {cand.solver} {' '.join(cand.cli_args()[2:])}",
            flush=True,
        )
        try:
            row = resolve(root, cand, args.max_time)
        except subprocess.TimeoutExpired:
            print("  timed out")
            row = None
        if row is None:
            failed.append(cand)
            continue
        if old is not None:
            gain = float(row["our_objective"]) - float(old["our_objective"])
            if gain < 0 or (gain == 0 and not row["proven_optimal"]):
                print(f"  recorded row kept: {old['our_objective']} ({old['solver']})")
                continue
            rows.remove(old)
        print(
            f"  kept: {row['our_objective']} (+{row['improvement']}), status {row['status']}, "
            f"{row['solve_s']} s",
            flush=True,
        )
        rows.append(row)
        done.add(cand.instance)
        write_csv(rows)
        write_md(rows, pending(), best_known, args.note)
    write_csv(rows)
    write_md(rows, pending(), best_known, args.note)
    print(f"{len(rows)} improvements recorded; {len(failed)} not reproduced")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
