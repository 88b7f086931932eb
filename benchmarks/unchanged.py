"""Re-run a few rows of every committed benchmark and check the objectives are unchanged.

A restructuring must not move a result: same instances, same seeds, same objectives. For each
committed table this script picks a handful of rows whose value does not depend on the
machine's speed (proven optima, heuristic runs that reached their target, seeded coupled
tours, seeded exploration tours up to a fixed count), re-computes them with today's code and
prints one line per row, then a summary; it exits 1 when any value moved::

    python benchmarks/unchanged.py --out benchmarks/results/unchanged.md
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
BENCH = Path(os.environ.get("EACE_BENCHMARKS", ROOT.parent / "shared" / "benchmarks" / "op"))
sys.path.insert(0, str(ROOT / "benchmarks"))


def _rows(name: str) -> list[dict[str, str]]:
    with (RESULTS / name).open() as fh:
        return list(csv.DictReader(fh))


def _pick(rows: list[dict[str, str]], k: int, key: str = "set") -> list[dict[str, str]]:
    """The first ``k`` rows of each group, in file order (a spread over the sets)."""
    seen: dict[str, int] = {}
    out = []
    for r in rows:
        g = r.get(key, "")
        if seen.get(g, 0) < k:
            seen[g] = seen.get(g, 0) + 1
            out.append(r)
    return out


def exact_rows() -> Iterator[tuple[str, str, float, float]]:
    """Proven optima of the exact benchmark (gsec/scip): per set the slowest solved in 10 s."""
    import exact

    for table, k in (("exact_classic.csv", 1), ("exact_oplib.csv", 2)):
        rows = [
            r
            for r in _rows(table)
            if r["status"] == "optimal"
            and r["formulation"] == "gsec"
            and r["backend"] == "scip"
            and float(r["seconds"]) <= 10
        ]
        rows.sort(key=lambda r: -float(r["seconds"]))
        for r in _pick(rows, k):
            task = {**r, "path": str(BENCH / r["instance"]), "time_limit": float(r["time_limit"])}
            task["best_known"] = float(r["best_known"])
            got = exact.run_one(task)
            yield table, r["instance"], float(r["objective"]), float(got["objective"])


def heuristic_rows() -> Iterator[tuple[str, str, float, float]]:
    """GRASP runs that reached a proven target (value independent of speed), largest n per set."""
    import heuristic

    from eace_opt.io import read_instance

    heuristic.warm_up()
    for table, k in (("heuristic_classic.csv", 1), ("heuristic_oplib.csv", 1)):
        rows = [
            r
            for r in _rows(table)
            if r["proven_optimal"] == "True" and float(r["objective"]) >= float(r["best_known"])
        ]
        rows.sort(key=lambda r: -int(r["n"]))
        for r in _pick(rows, k):
            inst = read_instance(BENCH / r["instance"])
            got = heuristic.run_one(
                inst,
                float(r["best_known"]),
                True,
                int(r["seed"]),
                float(r["time_limit"]),
                r["clock"],
            )
            yield (
                table,
                f"{r['instance']} seed {r['seed']}",
                float(r["objective"]),
                got["objective"],
            )


def coupled_rows() -> Iterator[tuple[str, str, float, float]]:
    """Algorithm 2 + GRASP (5 seeds, median) and the joint optimum on the small instances."""
    from eace_opt.coupled import solve_coupled
    from eace_opt.io import read_instance

    for r in _rows("coupled.csv"):
        if not r["instance"].startswith(("coupled-n50-", "coupled-n100-s0")):
            continue
        inst = read_instance(ROOT / "instances" / "coupled" / f"{r['instance']}.json")
        objs = [solve_coupled(inst, solver="grasp", seed=s).objective for s in range(5)]
        yield (
            "coupled.csv",
            f"{r['instance']} Alg. 2 + GRASP",
            float(r["grasp_objective_median"]),
            statistics.median(objs),
        )
        if r["joint_status"] == "optimal":
            joint = solve_coupled(inst, coupling="joint", time_limit=120)
            yield (
                "coupled.csv",
                f"{r['instance']} joint",
                float(r["joint_objective"]),
                float(joint.objective),
            )


def exploration_rows() -> Iterator[tuple[str, str, float, float]]:
    """Env 3, ours and TERRA, seed 0: per tour the new voxels, planned gains, path lengths.

    The expected values (``unchanged-exploration.json``) were recorded with the code of the
    committed exploration figures; these quantities do not depend on the denominator or the
    clocks, only on the planner, the roadmap and the sensors.
    """
    from eace_opt.cli import main

    expected = json.loads((RESULTS / "unchanged-exploration.json").read_text())
    for key, tours in expected.items():
        method, seed = key.split("/")
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "run"
            args = ["explore", "--env", "3", "--method", method, "--seed", seed]
            main([*args, "--max-tours", str(len(tours)), "--out", str(out)])
            got = json.loads((out / "tours.json").read_text())["tours"]
        for i, (want, have) in enumerate(zip(tours, got, strict=False)):
            for field, value in want.items():
                yield "exploration (Env 3)", f"{key} tour {i} {field}", value, float(have[field])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="Markdown report")
    ap.add_argument("--only", default=None, help="exact, heuristic, coupled or exploration")
    a = ap.parse_args()
    groups = {
        "exact": exact_rows,
        "heuristic": heuristic_rows,
        "coupled": coupled_rows,
        "exploration": exploration_rows,
    }
    lines = ["| table | row | committed | re-run | same |", "|---|---|---|---|---|"]
    moved = total = 0
    for name, fn in groups.items():
        if a.only and a.only != name:
            continue
        for table, row, want, have in fn():
            same = abs(want - have) <= 1e-6 * max(1.0, abs(want))
            total += 1
            moved += not same
            print(f"{'same ' if same else 'MOVED'} {table:<24} {row:<60} {want:g} -> {have:g}")
            lines.append(f"| {table} | {row} | {want:g} | {have:g} | {'yes' if same else 'NO'} |")
    summary = f"{total - moved}/{total} re-run values equal to the committed ones"
    print(summary)
    if a.out:
        a.out.write_text(
            "# Committed figures re-run after the restructuring\n\n"
            "Rows re-computed by `python benchmarks/unchanged.py` with the same instances, seeds "
            "and limits as the committed tables; only values that do not depend on the machine's "
            "speed are compared (proven optima, GRASP runs that reached a proven target, seeded "
            "coupled tours, seeded Env 3 tours).\n\n"
            f"**{summary}.**\n\n" + "\n".join(lines) + "\n"
        )
    return 1 if moved else 0


if __name__ == "__main__":
    raise SystemExit(main())
