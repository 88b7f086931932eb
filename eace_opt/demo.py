"""The main job of ``make demo``: solve the bundled instances, compare, couple, explore.

Four steps, each through the public CLI so the demo shows what a user would type:

1. ``eace solve`` with the exact GSEC solver on every bundled OP instance (``instances/op``),
   whose optima are recorded in ``instances/op/optima.csv``;
2. ``eace compare`` exact vs GRASP on the same instances, against those recorded optima, with
   certified gaps, writing CSV, JSON and a PNG;
3. ``eace solve`` on a bundled coupled UAV/UGV instance, with Algorithm 2 + GRASP and with the
   joint exact MILP;
4. ``eace explore``: a short mission of our method on Env 3, leaving its pictures.

Everything is written below ``--out`` (default ``demo-output``), which is created fresh: an
existing folder is kept and a numbered sibling is used instead, so nothing is overwritten.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Sequence
from pathlib import Path

from eace_opt.atomic import atomic_open
from eace_opt.cli import main as eace

__all__ = ["main"]

ROOT = Path(__file__).resolve().parents[1]


def _fresh_dir(path: Path) -> Path:
    """``path`` if it does not exist, else the first free ``path-N``."""
    if not path.exists():
        return path
    k = 2
    while path.with_name(f"{path.name}-{k}").exists():
        k += 1
    return path.with_name(f"{path.name}-{k}")


def _reference_csv(optima: Path, out: Path) -> Path:
    """Turn ``optima.csv`` (file, optimum) into the compare harness's reference format."""
    ref = out / "reference.csv"
    with optima.open(newline="", encoding="utf-8") as fh, atomic_open(ref, newline="") as dst:
        writer = csv.writer(dst)
        writer.writerow(["instance", "best_known", "proven_optimal", "source"])
        for row in csv.DictReader(fh):
            writer.writerow([row["file"], row["optimum"], "true", "instances/op/optima.csv"])
    return ref


def _step(title: str) -> None:
    print(f"\n=== {title} ===", flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the demo; returns the first non-zero exit code of a step, else 0."""
    parser = argparse.ArgumentParser(prog="python -m eace_opt.demo", description=__doc__)
    parser.add_argument("--out", default="demo-output", help="output folder (kept if present)")
    parser.add_argument("--skip-explore", action="store_true", help="skip the exploration run")
    args = parser.parse_args(argv)
    out = _fresh_dir(Path(args.out))
    out.mkdir(parents=True)
    op_dir = ROOT / "instances" / "op"
    op_files = sorted(str(p) for p in op_dir.iterdir() if p.suffix in {".txt", ".oplib", ".json"})
    coupled = ROOT / "instances" / "coupled" / "coupled-n20-s0.json"

    steps: list[tuple[str, list[str]]] = [
        (
            "1. exact OP solver (milp-gsec) on the bundled instances",
            [
                "solve",
                *op_files,
                "--solver",
                "milp-gsec",
                "--time-limit",
                "60",
                "--output",
                str(out / "solutions"),
            ],
        ),
        (
            "2. exact vs GRASP, against the recorded optima",
            [
                "compare",
                *op_files,
                "--solvers",
                "milp-gsec,grasp",
                "--time-limit",
                "1",
                "--seeds",
                "3",
                "--jobs",
                "2",
                "--reference",
                str(_reference_csv(op_dir / "optima.csv", out)),
                "--output",
                str(out / "compare"),
            ],
        ),
        (
            "3a. coupled UAV/UGV tour: Algorithm 2 with GRASP",
            ["solve", str(coupled), "--coupling", "utility", "--solver", "grasp", "--seed", "0"],
        ),
        (
            "3b. coupled UAV/UGV tour: joint exact MILP",
            ["solve", str(coupled), "--coupling", "joint", "--time-limit", "60"],
        ),
    ]
    if not args.skip_explore:
        steps.append(
            (
                "4. a short exploration mission (ours, Env 3, 4 tours)",
                [
                    "explore",
                    "--env",
                    "3",
                    "--method",
                    "ours",
                    "--seed",
                    "0",
                    "--max-tours",
                    "4",
                    "--out",
                    str(out / "explore-env3"),
                ],
            )
        )
    for title, cmd in steps:
        _step(title)
        print("$ eace " + " ".join(Path(c).name if c in op_files else c for c in cmd), flush=True)
        code = eace(cmd)
        if code:
            print(f"step failed with exit code {code}", file=sys.stderr)
            return code
    print(f"\nEverything the demo wrote is in {out}/", flush=True)
    if not args.skip_explore:
        print(f"Exploration pictures: {out / 'explore-env3'}/", flush=True)
        print(
            f"3-D viewer (opens offline in a browser): {out / 'explore-env3' / 'viewer.html'}",
            flush=True,
        )
    print(f"Comparison table, CSV, JSON and plot: {out / 'compare'}/", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
