"""Will an exact model fit? Its size, set-up time and memory, estimated before it is built.

The MILP models of the exact solvers grow with the square of the instance (one variable per
edge or arc between the nodes a route within the budget can reach); the GSEC model's
reductions also need all-pairs shortest paths, which grow with the cube. On thousands of
nodes the set-up alone takes longer than any reasonable limit, or more memory than the
machine has. :func:`estimate_model` predicts the variables, the set-up seconds and the bytes
from the reachable nodes (two shortest-path trees, ``O(n^2)``), and :func:`model_verdict`
says whether that fits the time left and the memory, and if not, why and what would fit.

The rates below were measured on a shared 2-core machine (OPLib rd400, 80,200 GSEC and
319,601 flow variables) and rounded up; they only have to be right within a factor of two,
since a model near the edge is a model that leaves no time to search.
"""

from __future__ import annotations

import math
import resource
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eace_opt.deadline import WRITE_RESERVE_S, Deadline
from eace_opt.errors import EaceError
from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.solvers.cutengine import integer_valued, safe_bound
from eace_opt.solvers.greedy import LARGE_INSTANCE_NODES, fast_insertion_route, greedy_route
from eace_opt.tolerance import budget_slack

__all__ = [
    "SETUP_SHARE",
    "SMALL_SETUP_S",
    "ModelEstimate",
    "ModelTooLargeError",
    "available_memory",
    "estimate_model",
    "expired_result",
    "fallback_result",
    "model_verdict",
    "no_route",
    "reachable_nodes",
]

BUILD_S_PER_VAR = {"gsec": 4e-6, "flow": 12e-6, "mtz": 14e-6, "top": 8e-6}
"""Seconds per variable to build each formulation in Python (rd400: 0.28 s for 80,200 GSEC
variables, 3.7 s for 319,601 flow ones)."""

LOAD_S_PER_VAR = {"scip": 35e-6, "highs": 5e-6, "scipy": 6e-6, "cvxpy": 25e-6}
"""Seconds per variable for a backend to take the model in (rd400 GSEC: SCIP 2.7 s,
HiGHS 0.24 s)."""

APSP_S_PER_CUBE = 2e-9
"""Seconds per ``n^3`` of the all-pairs shortest paths of the GSEC reductions (0.1 s at 400
nodes)."""

BYTES_PER_VAR = {"scip": 2500, "highs": 700, "scipy": 900, "cvxpy": 2000}
"""Resident bytes per model variable: the model (bounds, names, rows) plus the backend's copy."""

BUILD_BYTES_PER_PAIR = 64
"""Bytes per node pair of the temporary arrays the formulations build (pair indices, masks)."""

SETUP_SHARE = 0.5
"""Largest share of the time left that the model's set-up may take; the rest is the search's."""


SMALL_SETUP_S = 0.25
"""A model that sets up in fewer seconds is always built (the overrun is at most this)."""


class ModelTooLargeError(EaceError):
    """An exact model that cannot fit in memory (raised only without a time limit; with one
    the solver returns its heuristic route with status ``time_limit`` instead)."""


@dataclass(frozen=True)
class ModelEstimate:
    """The predicted size and cost of one exact model."""

    formulation: str
    backend: str
    nodes: int
    """Nodes a route within the budget can visit (start and end included)."""
    variables: int
    setup_s: float
    """Seconds to compute the reductions, build the model and load it into the backend."""
    bytes: int

    def describe(self) -> str:
        """``"~N variables, ~S s to set up, ~G GB"``."""
        return (
            f"~{self.variables:,} variables, ~{self.setup_s:.3g} s to set up, "
            f"~{self.bytes / 1e9:.3g} GB"
        )


def reachable_nodes(instance: OPInstance) -> np.ndarray:
    """Indices of the nodes some route within the budget can visit (start and end included),
    by two shortest-path trees."""
    slack = budget_slack(instance.budget)
    keep = np.asarray(instance.from_start) + np.asarray(instance.to_end) <= slack
    keep[[instance.start, instance.end]] = True
    return np.flatnonzero(keep)


def estimate_model(instance: OPInstance, formulation: str, backend: str) -> ModelEstimate:
    """The size and set-up cost of ``formulation`` (``gsec``, ``flow``, ``mtz``, ``top``) on
    ``backend`` for ``instance``; an upper bound on the variables (every pair of reachable
    nodes), so the estimate errs on the large side."""
    q = int(reachable_nodes(instance).size)
    pairs = q * (q - 1) // 2
    if formulation == "gsec":
        variables = pairs + q
    elif formulation == "top":
        variables = max(1, instance.vehicles) * (pairs + q)
    elif formulation == "flow":  # an arc and a flow variable per direction, a visit per node
        variables = 4 * pairs + q + 1
    else:
        variables = 2 * pairs + 2 * q
    seconds = variables * (
        BUILD_S_PER_VAR.get(formulation, 14e-6) + LOAD_S_PER_VAR.get(backend, 35e-6)
    )
    if formulation in ("gsec", "top") and "_closure" not in instance.__dict__:
        seconds += APSP_S_PER_CUBE * float(instance.num_nodes) ** 3
    size = variables * BYTES_PER_VAR.get(backend, 2500) + BUILD_BYTES_PER_PAIR * q * q
    return ModelEstimate(formulation, backend, q, variables, seconds, int(size))


def available_memory() -> int | None:
    """Bytes this process may still allocate: the smaller of the machine's available memory
    and what the address-space limit (``ulimit -v``) leaves; None when unknown."""
    limits: list[int] = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                limits.append(int(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        try:
            used = int(Path("/proc/self/statm").read_text().split()[0]) * resource.getpagesize()
        except (OSError, ValueError, IndexError):
            used = 0
        limits.append(max(0, soft - used))
    return min(limits) if limits else None


def model_verdict(
    estimate: ModelEstimate,
    deadline: Deadline,
    solver: str,
    *,
    memory: int | None = None,
    alternative: str = "grasp",
) -> str | None:
    """None when the model fits the memory and :data:`SETUP_SHARE` of the time left (or sets up
    within :data:`SMALL_SETUP_S` anyway); else one line saying why not and what would fit
    (another solver, a larger limit, fewer nodes).

    ``memory`` is the bytes available (default :func:`available_memory`); ``alternative`` the
    heuristic to suggest."""
    memory = available_memory() if memory is None else memory
    what = f"{solver} on {estimate.nodes:,} reachable nodes needs {estimate.describe()}"
    if memory is not None and estimate.bytes > memory:
        fit = _nodes_for(estimate, lambda e: e.bytes <= memory)
        return (
            f"{what}, more than the {memory / 1e9:.3g} GB available; use --solver {alternative} or "
            f"an instance of at most ~{fit:,} reachable nodes"
        )
    left = deadline.remaining()
    if estimate.setup_s > max(SETUP_SHARE * left, SMALL_SETUP_S):
        need = math.ceil(estimate.setup_s / SETUP_SHARE) + math.ceil(deadline.elapsed())
        fit = _nodes_for(estimate, lambda e: e.setup_s <= SETUP_SHARE * left)
        return (
            f"{what}, more than {SETUP_SHARE:.0%} of the {left:.3g} s left; "
            f"use --solver {alternative}, "
            f"a time limit of at least ~{need:,} s, or an instance of at most ~{fit:,} "
            "reachable nodes"
        )
    return None


def _nodes_for(estimate: ModelEstimate, ok: Callable[[ModelEstimate], bool]) -> int:
    """The largest node count whose model (same formulation and backend, same per-variable
    rates, no shortest-path cost) still passes ``ok``."""
    lo, hi = 2, max(2, estimate.nodes)
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if ok(_scaled(estimate, mid)):
            lo = mid
        else:
            hi = mid - 1
    return lo


def _scaled(estimate: ModelEstimate, q: int) -> ModelEstimate:
    """``estimate`` for ``q`` reachable nodes (the set-up cost scaled by the variables)."""
    ratio = (q * (q - 1) // 2 + q) / max(
        1, estimate.nodes * (estimate.nodes - 1) // 2 + estimate.nodes
    )
    return ModelEstimate(
        estimate.formulation,
        estimate.backend,
        q,
        int(estimate.variables * ratio),
        estimate.setup_s * ratio,
        int(estimate.bytes * ratio),
    )


def fallback_result(
    instance: OPInstance,
    solver: str,
    deadline: Deadline,
    reason: str,
    *,
    started: float,
    stats: dict[str, object] | None = None,
) -> Result:
    """The answer of an exact solver whose model does not fit: the greedy route grown until
    the deadline less the write reserve (:func:`~eace_opt.solvers.greedy.fast_insertion_route`
    from :data:`~eace_opt.solvers.greedy.LARGE_INSTANCE_NODES` nodes), status ``time_limit``,
    the bound of every reachable node's reward, and ``reason`` as the message. ``started`` is
    the solver's ``time.perf_counter()`` at its start (``runtime_s`` is the time charged to
    the deadline)."""
    grow = fast_insertion_route if instance.num_nodes >= LARGE_INSTANCE_NODES else greedy_route
    route = grow(instance, deadline.early(WRITE_RESERVE_S))
    reach = reachable_nodes(instance)
    bound = safe_bound(
        float(instance.rewards[reach].sum()), integer=integer_valued(instance.rewards)
    )
    return Result.from_route(
        instance,
        route,
        status=Status.TIME_LIMIT,
        solver=solver,
        runtime_s=deadline.elapsed(),
        bound=bound,
        stats=dict(stats or {}, message=f"{reason}; returned the greedy route", fallback="greedy"),
    )


def expired_result(instance: OPInstance, solver: str, deadline: Deadline) -> Result | None:
    """When ``deadline`` is already spent (less than the write reserve left) as a solver
    starts, its answer at once: the start->end route (:meth:`OPInstance.base_route`), status
    ``time_limit``, the bound of every reward and a message saying how much was spent before
    and what would leave time to solve; None while there is time. Nothing of size ``n^2`` is
    computed (not even the shortest-path trees)."""
    if deadline.unlimited or not deadline.expired(WRITE_RESERVE_S):
        return None
    spent = deadline.elapsed()
    bound = safe_bound(
        float(np.clip(instance.rewards, 0, None).sum()), integer=integer_valued(instance.rewards)
    )
    message = (
        f"no time left: the {deadline.limit:g} s limit was used up before {solver} started "
        f"({spent:.3g} s "
        f"charged: start-up, reading, set-up); the start->end route is the answer; a limit of "
        f"at least ~{math.ceil(2 * spent) + 1:,} s leaves time to solve"
    )
    return Result.from_route(
        instance,
        instance.base_route(),
        status=Status.TIME_LIMIT,
        solver=solver,
        runtime_s=spent,
        bound=bound,
        stats={"message": message, "fallback": "none", "rounds": 0},
    )


def no_route(instance: OPInstance) -> bool:
    """:attr:`OPInstance.is_trivially_infeasible`, without the shortest-path tree when the
    direct start->end move already fits (then the shortest path fits too)."""
    direct = float(instance.dist[instance.start, instance.end])
    return not instance.fits(direct) and instance.is_trivially_infeasible
