"""Exact against heuristic: run several solvers on several instances and compare them.

:func:`compare` runs every solver on every instance (a heuristic once per seed, an exact
solver once), validates every returned route with :func:`eace_opt.validation.validate`, and
summarises per instance and solver: median and best objective, gap to the best known value
(from ``best_known.csv`` of the benchmark folder, or a reference CSV), gap to the certified
bound (the smallest bound proved by an exact solver, or the LP relaxation bound of
``eace_opt.solvers.bounds.lp_bound`` when available), and seconds.

The work is a flat list of :class:`Task` objects run by :func:`run_task` on an executor of
:mod:`eace_opt.executors` (this process, ``jobs`` worker processes, or a Dask cluster); a
task that raises becomes a :class:`RunFailure` and the others are kept. A task dispatches on
the instance type, so coupled instances can get their own branch next to the OP one.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from eace_opt.atomic import atomic_open, atomic_write_text
from eace_opt.errors import InstanceFormatError, InvalidInstanceError
from eace_opt.executors import Executor, TaskFailure, make_executor
from eace_opt.instance import OPInstance
from eace_opt.result import Status
from eace_opt.solvers.registry import get_solver, solve
from eace_opt.validation import validate

__all__ = [
    "Comparison",
    "InstanceSummary",
    "Reference",
    "RunFailure",
    "RunRecord",
    "SolverSummary",
    "Task",
    "compare",
    "load_reference_csv",
    "reference_for",
    "run_task",
]


@dataclass(frozen=True)
class Reference:
    """A best known value and where it comes from."""

    value: float
    proven_optimal: bool = False
    source: str = ""


@dataclass(frozen=True)
class Task:
    """One solver run: instance ``index`` of the comparison, solver name, seed, limit."""

    index: int
    instance: OPInstance
    solver: str
    seed: int | None
    time_limit: float | None
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class RunRecord:
    """The validated outcome of one :class:`Task`."""

    index: int
    instance: str
    n: int
    solver: str
    exact: bool
    seed: int | None
    objective: float
    bound: float | None
    status: str
    runtime_s: float
    valid: bool
    violations: tuple[str, ...] = ()


@dataclass(frozen=True)
class RunFailure:
    """A :class:`Task` that did not return: instance, solver, seed and ``Type: message``."""

    index: int
    instance: str
    solver: str
    seed: int | None
    error: str


@dataclass(frozen=True)
class SolverSummary:
    """One solver on one instance, over its runs."""

    solver: str
    runs: int
    median: float
    best: float
    gap_best_known: float | None
    gap_bound: float | None
    seconds: float
    valid: bool
    optimal: bool


@dataclass(frozen=True)
class InstanceSummary:
    """One instance: reference values and a :class:`SolverSummary` per solver."""

    index: int
    instance: str
    n: int
    best_known: float | None
    reference_source: str
    bound: float | None
    bound_source: str
    solvers: dict[str, SolverSummary]


def _gap(value: float, ref: float | None) -> float | None:
    """Relative gap in percent of ``value`` below ``ref`` (``None`` without a reference)."""
    if ref is None or not math.isfinite(ref):
        return None
    if abs(ref) < 1e-12:
        return 0.0 if abs(value) < 1e-12 else None
    return 100.0 * (ref - value) / abs(ref)


def run_task(task: Task) -> RunRecord:
    """Solve and validate one task (the OP branch; coupled instances get a branch here)."""
    inst = task.instance
    if not isinstance(inst, OPInstance):
        raise InvalidInstanceError(
            f"compare handles OP instances, got {type(inst).__name__}", field="instance"
        )
    info = get_solver(task.solver)
    res = solve(inst, task.solver, time_limit=task.time_limit, seed=task.seed, **dict(task.options))
    report = validate(inst, res)
    bound = res.bound if res.bound is not None and math.isfinite(res.bound) else None
    if res.status is Status.OPTIMAL and bound is None:
        bound = res.objective
    return RunRecord(
        index=task.index,
        instance=inst.name,
        n=inst.num_nodes,
        solver=task.solver,
        exact=info.exact,
        seed=task.seed,
        objective=float(res.objective),
        bound=bound,
        status=res.status.value,
        runtime_s=float(res.runtime_s),
        valid=report.ok,
        violations=tuple(report.violations),
    )


def load_reference_csv(path: str | Path) -> dict[str, Reference]:
    """A reference CSV: columns ``instance`` and ``best_known`` (optional ``proven_optimal``,
    ``source``); ``instance`` is matched against the file path, file name, stem or the
    instance name."""
    path = Path(path)
    out: dict[str, Reference] = {}
    try:
        fh = path.open(newline="", encoding="utf-8")
    except OSError as exc:
        raise InstanceFormatError(f"cannot read reference CSV: {exc}", path=str(path)) from None
    with fh:
        reader = csv.DictReader(fh)
        names = set(reader.fieldnames or ())
        key = "instance" if "instance" in names else "instance_file"
        if key not in names or "best_known" not in names:
            raise InstanceFormatError(
                "reference CSV needs the columns 'instance' and 'best_known'", path=str(path)
            )
        for line, row in enumerate(reader, start=2):
            try:
                value = float(row["best_known"])
            except (TypeError, ValueError):
                raise InstanceFormatError(
                    f"best_known {row['best_known']!r} is not a number", path=str(path), line=line
                ) from None
            proven = str(row.get("proven_optimal", "")).strip().lower() == "true"
            out[row[key].strip()] = Reference(value, proven, row.get("source", "") or path.name)
    return out


def reference_for(
    path: Path | None,
    instance: OPInstance,
    references: Mapping[str, Reference],
    benchmark_root: Path | None,
    best_known: Mapping[str, Any],
) -> Reference | None:
    """The reference value of an instance: the reference CSV first, then ``best_known.csv``."""
    keys = [instance.name]
    if path is not None:
        keys = [str(path), path.name, path.stem, *keys]
        if benchmark_root is not None:
            with contextlib.suppress(ValueError):
                keys.insert(0, path.resolve().relative_to(benchmark_root.resolve()).as_posix())
    for k in keys:
        if k in references:
            return references[k]
    for k in keys:
        row = best_known.get(k)
        if row is not None:
            return Reference(float(row.best_known), bool(row.proven_optimal), "best_known.csv")
    return None


@dataclass
class Comparison:
    """All runs of a comparison and their per-instance summaries."""

    solvers: tuple[str, ...]
    instances: list[InstanceSummary]
    records: list[RunRecord]
    time_limit: float | None
    seeds: int
    failures: list[RunFailure] = field(default_factory=list)

    def solver_totals(self) -> dict[str, dict[str, Any]]:
        """Summary row per solver over all instances."""
        out: dict[str, dict[str, Any]] = {}
        for s in self.solvers:
            sums = [i.solvers[s] for i in self.instances if s in i.solvers]
            gbk = [x.gap_best_known for x in sums if x.gap_best_known is not None]
            gb = [x.gap_bound for x in sums if x.gap_bound is not None]
            out[s] = {
                "instances": len(sums),
                "reaches_best_known": sum(g <= 1e-9 for g in gbk),
                "with_best_known": len(gbk),
                "mean_gap_best_known": statistics.mean(gbk) if gbk else None,
                "max_gap_best_known": max(gbk) if gbk else None,
                "mean_gap_bound": statistics.mean(gb) if gb else None,
                "mean_seconds": statistics.mean(x.seconds for x in sums) if sums else 0.0,
                "invalid_runs": sum(not r.valid for r in self.records if r.solver == s),
                "optimal": sum(x.optimal for x in sums),
            }
        return out

    def to_json_dict(self) -> dict[str, Any]:
        """Everything as JSON-ready data."""
        return {
            "solvers": list(self.solvers),
            "time_limit": self.time_limit,
            "seeds": self.seeds,
            "instances": [
                {**asdict(i), "solvers": {k: asdict(v) for k, v in i.solvers.items()}}
                for i in self.instances
            ],
            "totals": self.solver_totals(),
            "runs": [{**asdict(r), "violations": list(r.violations)} for r in self.records],
            "failures": [asdict(f) for f in self.failures],
        }

    def write_json(self, path: Path) -> Path:
        """Write :meth:`to_json_dict` to ``path``."""
        atomic_write_text(path, json.dumps(self.to_json_dict(), indent=2) + "\n")
        return path

    def write_csv(self, path: Path) -> Path:
        """One row per instance and solver."""
        fields = [
            "instance", "n", "best_known", "reference_source", "bound", "bound_source", "solver",
            "runs", "median", "best", "gap_best_known_pct", "gap_bound_pct", "seconds",
            "valid", "optimal",
        ]  # fmt: skip
        with atomic_open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(fields)
            for i in self.instances:
                for s in self.solvers:
                    x = i.solvers.get(s)
                    if x is None:
                        continue
                    head = (i.instance, i.n, i.best_known, i.reference_source, i.bound)
                    body = (i.bound_source, s, x.runs, x.median, x.best, x.gap_best_known)
                    tail = (x.gap_bound, round(x.seconds, 4), x.valid, x.optimal)
                    w.writerow([*head, *body, *tail])
        return path


def _summarise(
    index: int,
    instance: OPInstance,
    records: Sequence[RunRecord],
    solvers: Sequence[str],
    reference: Reference | None,
    lp: float | None,
) -> InstanceSummary:
    bounds = [(r.bound, r.solver) for r in records if r.exact and r.valid and r.bound is not None]
    bound, bound_source = None, ""
    if bounds:
        bound, bound_source = min(bounds)
    if lp is not None and (bound is None or lp < bound):
        bound, bound_source = lp, "lp_bound"
    per: dict[str, SolverSummary] = {}
    for s in solvers:
        rs = [r for r in records if r.solver == s]
        if not rs:
            continue
        objs = [r.objective if r.valid else 0.0 for r in rs]
        med = float(statistics.median(objs))
        per[s] = SolverSummary(
            solver=s,
            runs=len(rs),
            median=med,
            best=max(objs),
            gap_best_known=_gap(med, None if reference is None else reference.value),
            gap_bound=_gap(med, bound),
            seconds=float(statistics.median(r.runtime_s for r in rs)),
            valid=all(r.valid for r in rs),
            optimal=all(r.status == Status.OPTIMAL.value for r in rs),
        )
    return InstanceSummary(
        index=index,
        instance=instance.name,
        n=instance.num_nodes,
        best_known=None if reference is None else reference.value,
        reference_source="" if reference is None else reference.source,
        bound=bound,
        bound_source=bound_source,
        solvers=per,
    )


def _lp_bound(instance: OPInstance, time_limit: float | None) -> float | None:
    """The LP relaxation bound when the exact side provides it (``None`` otherwise; none for
    a team instance, whose relaxation is not the single-vehicle one)."""
    if instance.is_team:
        return None
    try:
        from eace_opt.solvers.bounds import lp_bound
    except ImportError:
        return None
    try:
        value = float(lp_bound(instance, time_limit=time_limit))
    except Exception:  # a failing relaxation must not abort the comparison
        return None
    return value if math.isfinite(value) else None


def compare(
    instances: Sequence[OPInstance],
    solvers: Sequence[str],
    *,
    time_limit: float | None = None,
    seeds: int = 1,
    jobs: int = 1,
    references: Sequence[Reference | None] | None = None,
    lp_bounds: bool = True,
    options: Mapping[str, Mapping[str, Any]] | None = None,
    progress: Callable[[RunRecord | RunFailure], None] | None = None,
    executor: Executor | None = None,
) -> Comparison:
    """Run ``solvers`` on ``instances`` and summarise them.

    Parameters
    ----------
    instances
        The OP instances (names label the rows).
    solvers
        Registered solver names; exact solvers run once, heuristics once per seed.
    time_limit, seeds
        Per-run limit in seconds; heuristic seeds are ``0 .. seeds - 1``.
    jobs
        Worker processes (1 runs in this process), when no ``executor`` is given.
    references
        Best known value per instance (``None`` entries allowed).
    lp_bounds
        Also compute the LP relaxation bound of each instance when available.
    options
        Extra options per solver name.
    progress
        Called with each finished :class:`RunRecord` (or :class:`RunFailure`).
    executor
        Where the runs go (:mod:`eace_opt.executors`); a failed run is kept in ``failures``.
    """
    if seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    infos = {s: get_solver(s) for s in solvers}
    options = options or {}
    tasks = [
        Task(i, inst, s, seed, time_limit, dict(options.get(s, {})))
        for i, inst in enumerate(instances)
        for s in solvers
        for seed in ([None] if infos[s].exact else range(seeds))
    ]
    executor = executor or make_executor(jobs if len(tasks) > 1 else 1)
    records, failures = _run_all(tasks, executor, progress)
    records.sort(key=lambda r: (r.index, list(solvers).index(r.solver), r.seed or 0))
    refs = list(references) if references is not None else [None] * len(instances)
    summaries = []
    for i, inst in enumerate(instances):
        lp = _lp_bound(inst, time_limit) if lp_bounds else None
        rs = [r for r in records if r.index == i]
        summaries.append(_summarise(i, inst, rs, solvers, refs[i], lp))
    return Comparison(tuple(solvers), summaries, records, time_limit, seeds, failures)


def _failure(task: Task, failure: TaskFailure) -> RunFailure:
    return RunFailure(task.index, task.instance.name, task.solver, task.seed, failure.error)


def _run_all(
    tasks: Sequence[Task],
    executor: Executor,
    progress: Callable[[RunRecord | RunFailure], None] | None,
) -> tuple[list[RunRecord], list[RunFailure]]:
    """Run the tasks on ``executor``: the records and the failures, in task order."""

    def done(key: Any, value: Any, k: int, n: int) -> None:
        if progress is not None:
            progress(_failure(tasks[key], value) if isinstance(value, TaskFailure) else value)

    outcome = executor.run(run_task, list(enumerate(tasks)), done)
    failures = [_failure(tasks[f.key], f) for f in outcome.failures]
    return list(outcome.results.values()), failures
