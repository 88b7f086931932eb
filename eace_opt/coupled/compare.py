"""Comparison of coupled methods on coupled instances: the paper's decomposition vs the optimum.

Default methods: Algorithm 2 with GRASP (``utility+grasp``), Algorithm 2 with exact OPs
(``utility+milp-gsec``, or ``milp-mtz`` when GSEC is not registered) and the joint exact MILP
(``joint``). Every result is checked by the coupled validator. The reference optimum of an
instance is the joint result when it is proven optimal, else the best bound is reported and
the loss is measured against the best objective found.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.registry import COUPLINGS, available_couplings, solve_coupled
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.validation import validate_coupled
from eace_opt.solvers.registry import available_solvers

__all__ = [
    "CoupledComparison",
    "CoupledRecord",
    "compare_coupled",
    "default_methods",
    "methods_from_solvers",
    "parse_method",
]


def default_methods() -> tuple[str, ...]:
    """``utility+grasp``, ``utility+<exact OP solver>``, ``joint``."""
    exact = "milp-gsec" if "milp-gsec" in available_solvers() else "milp-mtz"
    return ("utility+grasp", f"utility+{exact}", "joint")


def parse_method(method: str) -> tuple[str, str]:
    """``"utility+grasp"`` -> ``("utility", "grasp")``; ``"joint"`` -> ``("joint", "")``."""
    coupling, _, solver = method.partition("+")
    if coupling not in COUPLINGS:
        raise ValueError(
            f"unknown coupled method {method!r}: use utility+SOLVER, joint, exhaustive"
        )
    if coupling == "utility" and not solver:
        raise ValueError(f"method {method!r}: utility needs an OP solver, e.g. utility+grasp")
    if solver and solver not in available_solvers():
        raise ValueError(f"method {method!r}: unknown solver {solver!r}")
    return coupling, solver


@dataclass(frozen=True)
class CoupledRecord:
    """One run: method, objective, status, seconds, validity, and the result itself."""

    instance: str
    method: str
    seed: int | None
    objective: float
    status: str
    runtime_s: float
    valid: bool
    fallback: bool
    bound: float | None
    result: CoupledResult = field(repr=False)


@dataclass
class CoupledComparison:
    """All runs plus, per instance, the reference optimum and each method's loss."""

    methods: tuple[str, ...]
    records: list[CoupledRecord]
    optimum: dict[str, float]
    proven: dict[str, bool]

    def loss_pct(self, instance: str, method: str) -> float | None:
        """Median objective's loss against the reference, in % (None without runs)."""
        objs = [r.objective for r in self.records if r.instance == instance and r.method == method]
        if not objs:
            return None
        opt = self.optimum[instance]
        return 0.0 if opt <= 0 else 100.0 * (opt - statistics.median(objs)) / opt

    def seconds(self, instance: str, method: str) -> float | None:
        """Median runtime of ``method`` on ``instance``."""
        ts = [r.runtime_s for r in self.records if r.instance == instance and r.method == method]
        return statistics.median(ts) if ts else None

    def rows(self) -> list[dict[str, Any]]:
        """Table rows: instance, optimum (and whether proven), per method objective/loss/seconds."""
        out = []
        for name in self.optimum:
            row: dict[str, Any] = {
                "instance": name,
                "optimum": self.optimum[name],
                "proven": self.proven[name],
            }
            for m in self.methods:
                objs = [r.objective for r in self.records if r.instance == name and r.method == m]
                row[f"{m}:objective"] = statistics.median(objs) if objs else None
                row[f"{m}:loss_pct"] = self.loss_pct(name, m)
                row[f"{m}:seconds"] = self.seconds(name, m)
            out.append(row)
        return out


def compare_coupled(
    instances: Sequence[CoupledInstance],
    methods: Sequence[str] | None = None,
    *,
    time_limit: float | None = None,
    seeds: int = 1,
    options: dict[str, dict[str, Any]] | None = None,
    progress: Callable[[CoupledRecord], None] | None = None,
) -> CoupledComparison:
    """Run every method on every instance (heuristic OP solvers once per seed) and validate.

    ``options`` maps a method name to keyword options of :func:`solve_coupled`.
    """
    methods = tuple(methods or default_methods())
    parsed = {m: parse_method(m) for m in methods}
    solvers = available_solvers()
    records: list[CoupledRecord] = []
    optimum: dict[str, float] = {}
    proven: dict[str, bool] = {}
    for inst in instances:
        for m in methods:
            coupling, solver = parsed[m]
            heuristic = coupling == "utility" and not solvers[solver].exact
            for seed in range(seeds) if heuristic else [None]:
                t0 = time.perf_counter()
                res = solve_coupled(
                    inst,
                    coupling=coupling,
                    solver=solver or "grasp",
                    time_limit=time_limit,
                    seed=seed,
                    **dict((options or {}).get(m, {})),
                )
                rec = CoupledRecord(
                    inst.name,
                    m,
                    seed,
                    res.objective,
                    res.status.value,
                    time.perf_counter() - t0,
                    validate_coupled(inst, res).ok,
                    res.fallback,
                    res.bound,
                    res,
                )
                records.append(rec)
                if progress is not None:
                    progress(rec)
        mine = [r for r in records if r.instance == inst.name and r.valid]
        exact = [r for r in mine if r.status == "optimal" and r.method.split("+")[0] != "utility"]
        proven[inst.name] = bool(exact)
        optimum[inst.name] = (
            exact[0].objective if exact else max((r.objective for r in mine), default=0.0)
        )
    return CoupledComparison(methods, records, optimum, proven)


def methods_from_solvers(spec: str | None) -> tuple[str, ...]:
    """``eace compare --solvers`` for coupled files: ``grasp,milp-gsec`` -> ``utility+grasp``,
    ``utility+milp-gsec`` (+ ``joint``, the reference, always); names with ``+``, ``joint``
    and ``exhaustive`` are kept as they are. The OP default ``milp-gsec,grasp`` or ``None``
    gives :func:`default_methods`."""
    if spec is None or spec.replace(" ", "") in ("milp-gsec,grasp", "grasp,milp-gsec"):
        return default_methods()
    exact = {name for name, info in available_couplings().items() if info.exact}
    out = []
    for name in (s.strip() for s in spec.split(",")):
        if not name:
            continue
        out.append(name if "+" in name or name in exact else f"utility+{name}")
    if "joint" not in out:
        out.append("joint")
    for m in out:
        parse_method(m)
    return tuple(dict.fromkeys(out))
