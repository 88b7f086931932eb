"""One cutting-plane engine for every model whose lazy rows are separated between solves.

Both the OP GSEC loop (:mod:`eace_opt.solvers.cutloop`) and the joint coupled model
(:mod:`eace_opt.coupled.joint`) run it; they differ only in their
:class:`CutLoopSettings` (stall limit, bound tolerance) and in their incumbent, which follows
the :class:`Incumbent` protocol.

* Root rounds solve the LP relaxation in a live HiGHS session and add the rows separated at
  the fractional point, until no row is violated, the incumbent meets the bound, the round or
  time budget runs out, or the bound stalls (:class:`StallRule`).
* MILP rounds solve the model, separate the integer solution, add its violated rows and solve
  again until a solution violates none. A backend with a live session (see
  :func:`~eace_opt.solvers.milp.base.supports_session`) keeps its rows between rounds and may
  stop a round at the first incumbent that violates a lazy row; other backends re-solve the
  grown model.

Every round solves a relaxation, so every dual bound is an upper bound; the engine keeps the
smallest, made safe against floating-point error by :func:`safe_bound`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from eace_opt.formulations.model import MILPModel, RowBuilder
from eace_opt.result import Status
from eace_opt.solvers.milp.base import (
    LazyRows,
    MILPSolution,
    Session,
    get_backend,
    open_session,
    supports_session,
)

__all__ = [
    "LP_BACKEND",
    "CutLoop",
    "CutLoopSettings",
    "Incumbent",
    "StallRule",
    "add_rows",
    "integer_valued",
    "safe_bound",
    "time_limit_from",
]

LP_BACKEND = "highs"
"""The backend whose live LP session runs the root rounds."""

PROOF_TOL = 1e-9
"""The incumbent proves optimality once ``objective >= bound - PROOF_TOL``."""


def integer_valued(values: Any) -> bool:
    """Whether every value is an integer (then every objective, and any bound, is one too)."""
    arr = np.asarray(values, dtype=float)
    return bool(np.all(np.abs(arr - np.rint(arr)) < 1e-12))


def safe_bound(value: float, *, integer: bool, rel: float = 1e-7, pad: float = 1e-9) -> float:
    """A floating-point upper bound made safe: raised by ``rel`` (relative) plus ``pad``, then
    floored to an integer when every objective is an integer (``integer``)."""
    raised = value + rel * max(1.0, abs(value)) + pad
    return float(math.floor(raised)) if integer else float(raised)


def time_limit_from(left: float) -> float | None:
    """A backend time limit from the seconds left (None when unlimited, at least 1 ms)."""
    return None if math.isinf(left) else max(left, 1e-3)


def add_rows(model: MILPModel, rows: RowBuilder, session: Session | None = None) -> None:
    """Append ``rows`` to ``model`` and, when given, to the live ``session``."""
    A = rows.matrix()
    model.add_rows(A, rows.lb, rows.ub)
    if session is not None:
        session.add_rows(A, np.asarray(rows.lb), np.asarray(rows.ub))


class Incumbent(Protocol):
    """The best feasible solution a cut loop has seen, as the engine needs it."""

    @property
    def objective(self) -> float:
        """Objective of the incumbent (``-inf`` without one)."""
        ...

    @property
    def x(self) -> np.ndarray | None:
        """The incumbent as a model point (a start solution), None when it has none."""
        ...

    def offer_point(self, x: np.ndarray) -> None:
        """Consider the solution the integer point ``x`` yields; keep it when it improves."""
        ...


@dataclass
class StallRule:
    """The bound stalls after ``limit`` consecutive rounds improving it by less than ``tol``
    (relative to ``max(1, |objective|)``)."""

    limit: int
    tol: float = 1e-4
    prev: float = math.inf
    count: int = 0

    def stalled(self, objective: float) -> bool:
        """Record one round's LP objective; True once the bound has stalled."""
        small = self.prev - objective < self.tol * max(1.0, abs(objective))
        self.count = self.count + 1 if small else 0
        if self.count >= self.limit:
            return True
        self.prev = objective
        return False


@dataclass(frozen=True)
class CutLoopSettings:
    """A caller's numeric choices: the stall limit, the safe-bound tolerances (root LP bounds
    and MILP bounds, plus an absolute pad), whether objectives are integers, and the time a
    MILP round needs to be started."""

    stall_rounds: int
    integer: bool
    root_rel: float = 1e-7
    milp_rel: float = 1e-6
    pad: float = 1e-9
    min_round_s: float = 0.05


class CutLoop:
    """Root LP rounds, then MILP rounds, on ``model`` with the lazy rows ``lazy``.

    The loop owns the best bound (``bound``) and updates ``stats`` with ``root_rounds``,
    ``root_cuts``, ``root_bound``, ``rounds`` and ``cuts``; ``inc`` receives every integer
    point met on the way.
    """

    def __init__(
        self,
        model: MILPModel,
        lazy: LazyRows,
        inc: Incumbent,
        *,
        deadline: float,
        settings: CutLoopSettings,
        stats: dict[str, Any],
    ) -> None:
        self.model, self.lazy, self.inc = model, lazy, inc
        self.deadline = deadline
        self.settings = settings
        self.stats = stats
        self.bound = math.inf

    def left(self) -> float:
        """Seconds left before the deadline (``inf`` without one)."""
        return self.deadline - time.perf_counter()

    def tighten(self, value: float, rel: float) -> None:
        """Keep ``value`` (made safe with ``rel``) when it is below the current bound."""
        s = self.settings
        self.bound = min(self.bound, safe_bound(value, integer=s.integer, rel=rel, pad=s.pad))

    def closed(self) -> bool:
        """Whether the incumbent meets the bound (optimality proven)."""
        return self.inc.objective >= self.bound - PROOF_TOL

    def root(self, max_rounds: int, budget_s: float = math.inf) -> None:
        """LP cut rounds at the root, at most ``max_rounds`` and ``budget_s`` seconds."""
        end = time.perf_counter() + budget_s
        n = 0
        if max_rounds > 0:
            lp = open_session(LP_BACKEND, self.model, relax=True)
            stall = StallRule(self.settings.stall_rounds)
            while n < max_rounds and time.perf_counter() < end and self.left() > 0:
                sol = lp.run(time_limit=time_limit_from(self.left()))
                if sol.status is not Status.OPTIMAL or sol.x is None or sol.objective is None:
                    break
                n += 1
                self.tighten(sol.objective, self.settings.root_rel)
                if self.closed():
                    break
                rows = self.lazy(sol.x, integral=False)
                if not len(rows):
                    break
                add_rows(self.model, rows, lp)
                if stall.stalled(sol.objective):
                    break
        self.stats.update(
            root_rounds=n, root_cuts=self.model.num_cuts, root_bound=self.bound, rounds=0
        )

    def milp(
        self,
        backend: str,
        *,
        mip_rel_gap: float,
        early_stop: bool = True,
        options: dict[str, Any] | None = None,
    ) -> bool:
        """MILP rounds on ``backend`` until a solution violates no lazy row; True if proven.

        ``early_stop`` lets a live session stop a round at the first violating incumbent.
        """
        options = dict(options or {})
        session = open_session(backend, self.model) if supports_session(backend) else None
        solve_once = self._solver(backend, session, mip_rel_gap, early_stop, options)
        rounds = 0
        proven = False
        while self.left() > self.settings.min_round_s:
            rounds += 1
            sol = solve_once()
            if sol.bound is not None and sol.status is not Status.ERROR:
                self.tighten(sol.bound, self.settings.milp_rel)
            feasible_x = sol.stats.get("feasible_x")
            if feasible_x is not None:
                self.inc.offer_point(feasible_x)
            if sol.status is Status.INFEASIBLE or sol.x is None:
                break
            rows = self.lazy(sol.x, integral=True)
            self.inc.offer_point(sol.x)
            stopped = bool(sol.stats.get("stopped"))
            if not len(rows):
                if sol.status is Status.OPTIMAL and not stopped:
                    proven = True
                    value = sol.objective if sol.objective is not None else self.bound
                    self.tighten(value, self.settings.milp_rel)
                    break
                if not stopped:
                    break
                continue
            add_rows(self.model, rows, session)
            if self.closed():
                proven = True
                break
        self.stats.update(rounds=rounds, cuts=self.model.num_cuts)
        return proven

    def _solver(
        self,
        backend: str,
        session: Session | None,
        mip_rel_gap: float,
        early_stop: bool,
        options: dict[str, Any],
    ) -> Callable[[], MILPSolution]:
        """One MILP round: on the live session, or a fresh solve of the grown model."""
        if session is not None:
            live = session

            def run_session() -> MILPSolution:
                return live.run(
                    time_limit=time_limit_from(self.left()),
                    mip_rel_gap=mip_rel_gap,
                    initial=self.inc.x,
                    lazy=self.lazy if early_stop else None,
                    options=options,
                )

            return run_session
        solve_fn = get_backend(backend)

        def run_backend() -> MILPSolution:
            return solve_fn(
                self.model,
                time_limit=time_limit_from(self.left()),
                mip_rel_gap=mip_rel_gap,
                initial=self.inc.x,
                **options,
            )

        return run_backend
