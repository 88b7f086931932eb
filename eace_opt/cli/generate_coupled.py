"""``python -m eace_opt.cli.generate_coupled --out instances/coupled``: the saved coupled set.

Generates one instance per size and seed (:func:`eace_opt.coupled.generate.generate_coupled`),
writes it as coupled JSON, solves it with the joint exact model, checks the result with the
coupled validator and writes ``optima.csv``; a progress bar shows the way.

``--uavs K`` (K > 1) writes the same instances with K UAVs (``coupled-n<size>-s<seed>-u<K>``,
``--charging`` naming the charging model) and solves them with the joint model's
vehicle-indexed air routes; the default, one UAV, writes exactly the files it always did.
"""

from __future__ import annotations

import argparse
import csv
from collections.abc import Sequence
from pathlib import Path

from rich.progress import Progress

from eace_opt.atomic import atomic_open
from eace_opt.coupled.generate import OPTIMA_FIELDS, generate_coupled, optima_row
from eace_opt.coupled.instance import CHARGING
from eace_opt.coupled.registry import solve_coupled
from eace_opt.coupled.validation import validate_coupled
from eace_opt.errors import OutputExistsError
from eace_opt.io.coupled_json import write_coupled_json

__all__ = ["main", "write_instance_set"]


def write_instance_set(
    out: str | Path,
    sizes: Sequence[int],
    seeds: Sequence[int],
    *,
    time_limit: float = 600.0,
    force: bool = False,
    uavs: int = 1,
    charging: str = "sequential",
) -> list[dict[str, object]]:
    """Generate, save and solve (joint exact) one instance per size and seed.

    With ``uavs`` > 1 every instance carries that many UAVs and the ``charging`` model, and
    its name ends in ``-u<uavs>``.

    Writes ``coupled-n<size>-s<seed>.json`` files and ``optima.csv`` into ``out``; each joint
    result is checked by the coupled validator first (a failure raises). Returns the rows.
    """
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    csv_path = folder / "optima.csv"
    if csv_path.exists() and not force:
        raise OutputExistsError(csv_path)
    rows: list[dict[str, object]] = []
    jobs = [(n, s) for n in sizes for s in seeds]
    with Progress() as progress:
        task = progress.add_task("coupled instances", total=len(jobs))
        for n, s in jobs:
            inst = generate_coupled(n, seed=s)
            if uavs > 1:
                inst = inst.replace(uavs=uavs, charging=charging, name=f"{inst.name}-u{uavs}")
            path = write_coupled_json(inst, folder / f"{inst.name}.json", force=force)
            res = solve_coupled(inst, coupling="joint", time_limit=time_limit)
            report = validate_coupled(inst, res)
            if not report.ok:
                raise RuntimeError(f"{inst.name}: joint result invalid: {report.violations}")
            rows.append(optima_row(inst, res, path.name, s))
            progress.advance(task)
    with atomic_open(csv_path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=OPTIMA_FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Generate the saved coupled instance set with its joint-exact optima."""
    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("--out", default="instances/coupled")
    p.add_argument("--sizes", type=int, nargs="+", default=[20, 50, 100, 200, 500])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    p.add_argument("--time-limit", type=float, default=600.0)
    p.add_argument("--force", action="store_true")
    p.add_argument("--uavs", type=int, default=1, help="UAVs carried by the UGV (default 1)")
    p.add_argument("--charging", choices=CHARGING, default="sequential")
    args = p.parse_args(argv)
    if args.uavs < 1:
        p.error("--uavs must be >= 1")
    rows = write_instance_set(
        args.out,
        args.sizes,
        args.seeds,
        time_limit=args.time_limit,
        force=args.force,
        uavs=args.uavs,
        charging=args.charging,
    )
    for r in rows:
        print(f"{r['name']:<18} {r['status']:<10} optimum {r['optimum']:<8g} {r['runtime_s']:>8} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
