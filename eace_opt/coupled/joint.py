"""The joint exact coupled solver: the model of ``formulations.coupled_joint`` in a cut loop.

Subtours are excluded by directed GSECs ``x(δ⁻(S)) >= y_k``, found with the pure separators of
:mod:`eace_opt.formulations.separation` on each layer's support graph closed into a cycle by
dummy edges ``(end, start)`` of value ``t_end`` (the standard path-to-cycle transform: there
``x(δ(S)) = 2·x(δ⁻(S))``, so the undirected GSEC ``x(δ(S)) >= 2 y_k`` is exactly the directed
one). Root rounds solve the LP relaxation and add max-flow cuts until the bound stalls (the
engine of :mod:`eace_opt.solvers.cutengine`, stall limit three rounds). Then, on ``scip``
(the default when PySCIPOpt is installed), one branch-and-cut solve separates the GSECs on
the fractional point of every tree node and on every integer point
(:mod:`eace_opt.coupled.joint_branch_and_cut`); on any other backend MILP rounds separate
the subtours of integer solutions by connected components until a solution has none (on
``highs`` a round stops at the first incumbent with a subtour). Each dual bound is a valid
upper bound, and each integer point yields a feasible tour (both layers' start-to-end paths,
cycles dropped), so a time-limited run returns a feasible tour, its bound and status
``time_limit``.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import itertools
import math
import time
from collections.abc import Hashable, Sequence
from typing import Any

import numpy as np

from eace_opt.coupled.fallback import Reach, feasible_candidates
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.joint_branch_and_cut import JOINT_SCIP_FLAGS, branch_and_cut
from eace_opt.coupled.layers import MultiEndClosure
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.team import team_result
from eace_opt.coupled.utility import fallback_result
from eace_opt.coupled.value import solve_value
from eace_opt.formulations.coupled_candidate_bounds import (
    candidate_bound_row,
    dominated_candidates,
)
from eace_opt.formulations.coupled_joint import (
    JointLayer,
    LayerData,
    build_coupled_joint,
    decode_layer_path,
    gsec_rows,
)
from eace_opt.formulations.coupled_pair_covers import PairCovers
from eace_opt.formulations.model import RowBuilder
from eace_opt.formulations.separation import component_gsecs, separate_gsecs
from eace_opt.instance import OPInstance
from eace_opt.pair import Pair
from eace_opt.result import Status
from eace_opt.solvers.cutengine import (
    CutLoop,
    CutLoopSettings,
    add_rows,
    integer_valued,
    safe_bound,
    time_limit_from,
)
from eace_opt.solvers.greedy import greedy_route
from eace_opt.solvers.milp.highs_backend import HighsSession
from eace_opt.solvers.registry import available_solvers
from eace_opt.solvers.registry import solve as solve_op
from eace_opt.tolerance import fits_budget

__all__ = [
    "JOINT_ROOT_ROUNDS",
    "JOINT_STALL_ROUNDS",
    "PROBED_ROOT_ROUNDS",
    "JointSeparator",
    "default_joint_backend",
    "encode",
    "solve_joint",
]

JOINT_STALL_ROUNDS = 3
"""Root LP rounds of the joint model end after this many rounds without bound progress."""

JOINT_ROOT_ROUNDS = 50
"""Root LP rounds of the joint model at most, without candidate bounds."""

PROBED_ROOT_ROUNDS = 10
"""Root LP rounds at most before the candidate bounds, whose LPs add cuts of their own
(n200-s0 with two UAVs: proven in 26 s with 10, time limit at 30 s with 50, under load)."""


def default_joint_backend() -> str:
    """``scip`` (branch-and-cut) when PySCIPOpt is installed, else ``highs`` (the cut loop).

    Measured on ``generate_coupled(n, seed)``, n in 50, 100, 200, seeds 0-3 (CPU seconds,
    60 s wall limit): SCIP's branch-and-cut proved all 12 optimal, in at most 14 s
    (n200-s2); the HiGHS cut loop proved 11, n200-s0 in 26.6 s, and left n200-s2 at a 7 %
    gap after 31 s.
    """
    return "scip" if importlib.util.find_spec("pyscipopt") is not None else "highs"


class JointSeparator:
    """Directed GSEC separation for both layers of the joint model (a ``LazyRows``); on
    fractional points also the violated pair covers ``covers`` (:class:`PairCovers`)."""

    def __init__(
        self,
        maps: list[JointLayer],
        z: np.ndarray,
        num_vars: int,
        covers: Sequence[PairCovers] = (),
    ) -> None:
        self.maps, self.z, self.num_vars = maps, z, num_vars
        self.covers = tuple(covers)
        self.calls = 0
        self.found = {"gsec": 0, "pair_cover": 0}
        """Rows separated on fractional points, per family."""

    def cuts(
        self, x: np.ndarray, *, integral: bool, tol: float, max_cuts: int | None
    ) -> RowBuilder:
        """Rows of the violated GSECs at ``x`` (all layers)."""
        self.calls += 1
        out = RowBuilder(self.num_vars)
        for jl in self.maps:
            n = jl.num_nodes
            xa = np.asarray(x)[jl.arc_vars]
            y = np.zeros(n)
            y[0] = 1.0
            has_y = jl.y_var >= 0
            y[has_y] = np.asarray(x)[jl.y_var[has_y]]
            t_end = np.zeros(n)
            np.add.at(t_end, jl.end_of, np.asarray(x)[self.z])
            dummy = np.flatnonzero(t_end > 0)
            tails = np.concatenate([jl.tails, dummy])
            heads = np.concatenate([jl.heads, np.zeros(dummy.size, dtype=int)])
            vals = np.concatenate([xa, t_end[dummy]])
            if integral:
                found = component_gsecs(n, tails, heads, np.rint(vals), np.rint(y), 0, tol=1e-6)
            else:
                found = separate_gsecs(n, tails, heads, vals, y, 0, tol=tol, max_cuts=max_cuts)
            rows = [(c.nodes, c.k) for c in found if has_y[c.k]]
            if not rows:
                continue
            A, lb, ub = gsec_rows(jl, self.num_vars, rows)
            viol = lb - A @ np.asarray(x)
            for r in np.flatnonzero(viol > (1e-6 if integral else tol)):
                lo, hi = A.indptr[r], A.indptr[r + 1]
                out.add(A.indices[lo:hi], A.data[lo:hi], lb[r], ub[r])
        if integral:
            return out
        self.found["gsec"] += len(out)
        for cover in self.covers:
            self.found["pair_cover"] += cover.rows(x, tol=tol, max_cuts=max_cuts, rows=out)
        return out

    def __call__(self, x: np.ndarray, *, integral: bool) -> RowBuilder:
        """``LazyRows`` protocol: violated rows at ``x``."""
        if integral:
            return self.cuts(np.rint(x), integral=True, tol=1e-6, max_cuts=None)
        return self.cuts(x, integral=False, tol=1e-3, max_cuts=100)


def encode(
    maps: list[JointLayer], z: np.ndarray, num_vars: int, routes: list[list[int]], choice: int
) -> np.ndarray | None:
    """The 0/1 point of a tour given as closure routes per layer and the candidate index."""
    x = np.zeros(num_vars)
    x[z[choice]] = 1.0
    for jl, route in zip(maps, routes, strict=True):
        model_of = {int(u): p for p, u in enumerate(jl.nodes[: jl.num_nodes - jl.has_copy])}
        arcs = {
            (int(t), int(h)): jl.arc0 + a
            for a, (t, h) in enumerate(zip(jl.tails, jl.heads, strict=False))
        }
        seq = [model_of.get(int(u)) for u in route]
        if len(seq) == 1:
            seq = [0, jl.copy] if jl.has_copy else seq
        elif seq[-1] == 0:
            seq[-1] = jl.copy
        for a, b in itertools.pairwise(seq):
            if a is None or b is None or (a, b) not in arcs:
                return None
            x[arcs[(a, b)]] = 1.0
        for p in seq[1:]:
            if jl.y_var[p] >= 0:
                x[jl.y_var[p]] = 1.0
    return x


class _Incumbent:
    """Best feasible tour so far, from integer points (start-to-end paths, cycles dropped);
    the cut engine's ``Incumbent``. ``groups[i]`` names the layer of model block ``i``
    (vehicle copies of one layer share its rewards: their union counts)."""

    def __init__(
        self,
        layers: list[LayerData],
        maps: list[JointLayer],
        z: np.ndarray,
        groups: Sequence[int] | None = None,
    ) -> None:
        self.layers, self.maps, self.z = layers, maps, z
        self.groups = list(range(len(layers))) if groups is None else list(groups)
        self.objective = -math.inf
        self.routes: list[list[int]] | None = None
        self.choice = -1
        self.x: np.ndarray | None = None

    def offer_point(self, x: np.ndarray) -> None:
        """Keep the tour of integer point ``x`` when every path fits and it improves."""
        x = np.rint(np.asarray(x))
        routes = [decode_layer_path(jl, x) for jl in self.maps]
        choice = int(np.argmax(x[self.z]))
        visited: dict[int, set[int]] = {}
        for data, route, group in zip(self.layers, routes, self.groups, strict=True):
            end = data.ends[choice]
            if route[-1] != end:
                return
            length = float(sum(data.dist[a, b] for a, b in itertools.pairwise(route)))
            if not fits_budget(length, data.budget):
                return
            visited.setdefault(group, set()).update(int(u) for u in route)
        obj = 0.0
        for group, nodes in visited.items():
            data = self.layers[self.groups.index(group)]
            obj += float(np.asarray(data.rewards)[sorted(nodes)].sum())
        if obj > self.objective + 1e-9:
            self.objective, self.routes, self.choice = obj, routes, choice
            self.x = encode(self.maps, self.z, x.size, routes, choice)


START_GRASP_ITERATIONS = 10
"""GRASP iterations per candidate OP for the joint model's start solution (when registered)."""


def _start_route(op: OPInstance, use_grasp: bool) -> list[int]:
    """The better of greedy insertion and (``use_grasp``) a short GRASP run (seed 0)."""
    route = greedy_route(op)
    if use_grasp and "grasp" in available_solvers() and not op.is_trivially_infeasible:
        res = solve_op(op, "grasp", seed=0, iterations=START_GRASP_ITERATIONS)
        if res.is_feasible and res.objective > op.route_objective(route) + 1e-9:
            route = list(res.route)
    return route


def _screen(
    instance: CoupledInstance, reach: Reach, air: list[Hashable], grasp_until: float
) -> tuple[list[float], list[float], list[list[tuple[Hashable, ...]]]]:
    """Per candidate: an upper bound (reward of both pruned OP closures), the start OPs'
    reward sum (:func:`_start_route`; GRASP only before ``grasp_until``) and their routes as
    layer node ids (UGV-OPs cached by end)."""
    cache: dict[tuple[int, Hashable], tuple[float, float, tuple[Hashable, ...]]] = {}
    ubs, lbs, routes = [], [], []
    for a in air:
        ub = lb = 0.0
        pair = []
        for li, end in enumerate((a, instance.projection[a])):
            if (li, end) not in cache:
                lg = reach.uav if li == 0 else reach.ugv
                start = lg.index[instance.release[1 - li]]
                op = lg.op_instance(
                    start,
                    lg.index[end],
                    instance.uav_budget_m if li == 0 else instance.ugv_budget_m,
                    d_start=reach.d_uav if li == 0 else reach.d_ugv,
                )
                route = _start_route(op, time.perf_counter() < grasp_until)
                ids = op.node_ids or ()
                cache[(li, end)] = (
                    float(op.rewards.sum()),
                    op.route_objective(route),
                    tuple(ids[i] for i in route),
                )
            u, g, r = cache[(li, end)]
            ub, lb = ub + u, lb + g
            pair.append(r)
        ubs.append(ub)
        lbs.append(lb)
        routes.append(pair)
    return ubs, lbs, routes


def _closures(
    instance: CoupledInstance, reach: Reach, air: list[Hashable]
) -> tuple[list[MultiEndClosure], list[LayerData]]:
    """Both layers' multi-end closures for the kept candidates ``air`` and their model data."""
    v_rel, va_rel = instance.release
    closures = [
        MultiEndClosure.build(
            reach.uav,
            reach.uav.index[va_rel],
            [reach.uav.index[a] for a in air],
            instance.uav_budget_m,
            reach.d_uav,
        ),
        MultiEndClosure.build(
            reach.ugv,
            reach.ugv.index[v_rel],
            [reach.ugv.index[instance.projection[a]] for a in air],
            instance.ugv_budget_m,
            reach.d_ugv,
        ),
    ]
    layers = []
    for label, cl, ends in (
        ("uav", closures[0], air),
        ("ugv", closures[1], [instance.projection[a] for a in air]),
    ):
        lg = cl.layer
        layers.append(
            LayerData(
                label,
                cl.dist,
                lg.rewards[cl.closure],
                instance.uav_budget_m if label == "uav" else instance.ugv_budget_m,
                [cl.position(lg.index[e]) for e in ends],
            )
        )
    return closures, layers


def solve_joint(
    instance: CoupledInstance,
    *,
    solver: str = "",
    time_limit: float | None = None,
    seed: int | None = None,
    backend: str | None = None,
    mip_rel_gap: float = 1e-6,
    root_rounds: int | None = None,
    initial: CoupledResult | None = None,
    generic_cuts: bool = JOINT_SCIP_FLAGS["generic_cuts"],
    branch_on_z: bool = JOINT_SCIP_FLAGS["branch_on_z"],
    reduced_cost_fixing: bool = JOINT_SCIP_FLAGS["reduced_cost_fixing"],
    root_converge: bool = JOINT_SCIP_FLAGS["root_converge"],
    restarts: bool = JOINT_SCIP_FLAGS["restarts"],
    costly_heuristics: bool = JOINT_SCIP_FLAGS["costly_heuristics"],
    probing: bool = JOINT_SCIP_FLAGS["probing"],
    pair_covers: bool = False,
    candidate_bounds: bool = True,
    **options: Any,
) -> CoupledResult:
    """Solve the joint coupled MILP to proven optimality (or until ``time_limit``).

    ``backend`` names a MILP backend (default :func:`default_joint_backend`): ``scip`` runs
    branch-and-cut; one with live sessions, ``highs``, keeps its model between rounds and
    stops a round at the first subtour incumbent; others re-solve the grown model.
    ``generic_cuts``, ``branch_on_z``, ``reduced_cost_fixing``, ``root_converge``,
    ``restarts``, ``costly_heuristics`` and ``probing`` switch the SCIP components of
    :mod:`eace_opt.coupled.joint_branch_and_cut` (ignored on the other backends);
    ``pair_covers`` separates the pair covers of
    :mod:`eace_opt.formulations.coupled_pair_covers` on fractional points (every backend and
    every vehicle copy: each vehicle's path ends at the chosen candidate's node; off
    by default: they lower the root bound, by 2 % on n200-s2, but the SCIP solves got slower
    with the extra rows, n200-s1 6.0 against 4.0 CPU s).
    ``candidate_bounds`` bounds every collect candidate by its own LP after the root rounds
    (:func:`_bound_candidates`, n200-s0 with two UAVs: the bound from 1987 to 1915, 33 of 43
    candidates fixed out, about 4 s): the row ``objective <= Σ_c U_c z_c`` of
    :mod:`eace_opt.formulations.coupled_candidate_bounds`, and candidates that cannot beat
    the incumbent fixed out. ``root_rounds`` caps the root LP rounds (default
    :data:`PROBED_ROOT_ROUNDS` with ``candidate_bounds``, else :data:`JOINT_ROOT_ROUNDS`).
    ``solver`` and ``seed`` are ignored: the model is solved exactly.
    ``initial`` (e.g. Algorithm 2's tour) is offered as a start incumbent and its collect
    candidate is never screened out.
    """
    options.pop("solver_options", None)
    backend = backend or default_joint_backend()
    flags = {
        "generic_cuts": generic_cuts, "branch_on_z": branch_on_z,
        "reduced_cost_fixing": reduced_cost_fixing, "root_converge": root_converge,
        "restarts": restarts, "costly_heuristics": costly_heuristics, "probing": probing,
    }  # fmt: skip
    t0 = time.perf_counter()
    deadline = math.inf if time_limit is None else t0 + float(time_limit)
    reach = Reach.compute(instance)
    feas = feasible_candidates(instance, reach)
    name = f"joint/{backend}"
    stats: dict[str, Any] = {
        "candidates": len(instance.candidates or ()),
        "feasible_candidates": len(feas),
    }
    if not feas:
        return fallback_result(instance, reach, coupling="joint", solver=name, t0=t0, stats=stats)
    air = [a for a, _, _ in feas]
    # GRASP start routes only within the first 20 % of the time limit (greedy afterwards)
    grasp_until = math.inf if time_limit is None else t0 + 0.2 * float(time_limit)
    ubs, lbs, id_routes = _screen(instance, reach, air, grasp_until)
    # no tour collects more than its candidate's two closures hold: a bound before any LP
    screen_bound = max(ubs)
    best = int(np.argmax(lbs))
    if initial is None and instance.is_team:
        # the team start: the value coupling's tour (air TOP by grasp-top per candidate,
        # the online iteration budget, not the time limit: GRASP would spend all of it)
        initial = solve_value(instance, seed=0)
    given = None if initial is None or initial.collect is None else initial.collect.air
    floor = max(lbs[best], -math.inf if initial is None else initial.objective)
    keep = [c for c in range(len(air)) if c == best or air[c] == given or ubs[c] > floor + 1e-9]
    stats["screened_out"] = len(air) - len(keep)
    air = [air[c] for c in keep]
    closures, layers = _closures(instance, reach, air)
    k = instance.uavs
    if k > 1:
        layers = [dataclasses.replace(layers[0], name=f"uav{v}") for v in range(k)] + [layers[1]]
        closures = [closures[0]] * k + [closures[1]]
    groups = [0] * k + [1]
    model, maps, z = build_coupled_joint(layers, len(air), groups=groups)
    stats.update(
        uav_closure=len(closures[0].closure),
        ugv_closure=len(closures[1].closure),
        vars=model.num_vars,
        rows=model.num_rows,
    )
    covers = (
        [PairCovers.build(d, jl, z, model.num_vars) for d, jl in zip(layers, maps, strict=True)]
        if pair_covers
        else []
    )
    sep = JointSeparator(maps, z, model.num_vars, covers)
    inc = _Incumbent(layers, maps, z, groups)
    first = [
        [cl.position(cl.layer.index[u]) for u in r]
        for cl, r in zip((closures[0], closures[-1]), id_routes[best], strict=True)
    ]
    direct = _direct(layers[0].ends[keep.index(best)])
    start = encode(
        maps, z, model.num_vars, [first[0]] + [direct] * (k - 1) + [first[1]], keep.index(best)
    )
    if start is not None:
        inc.offer_point(start)
    if given is not None and initial is not None:
        choice = air.index(given)
        air_walks = list(initial.uav_walks) if initial.is_team else [initial.uav_walk]
        air_walks = (air_walks + [()] * k)[:k]
        walks = [*air_walks, tuple(initial.ugv_walk)]
        routes = [
            _closure_route(cl, w) if w else _direct(layers[0].ends[choice])
            for cl, w in zip(closures, walks, strict=True)
        ]
        if k > 1:
            routes = _team_routes(routes[:k], layers[0]) + routes[k:]
        point = encode(maps, z, model.num_vars, routes, choice)
        if point is not None:
            inc.offer_point(point)
    stats["start_objective"] = inc.objective
    integer = all(integer_valued(d.rewards) for d in layers)
    loop = CutLoop(
        model, sep, inc, deadline=deadline, stats=stats,
        settings=CutLoopSettings(
            stall_rounds=JOINT_STALL_ROUNDS, integer=integer, root_rel=1e-6, pad=0.0,
            min_round_s=0.01,
        ),
    )  # fmt: skip
    if root_rounds is None:
        root_rounds = PROBED_ROOT_ROUNDS if candidate_bounds else JOINT_ROOT_ROUNDS
    loop.root(root_rounds)
    if candidate_bounds and not loop.closed():
        every = [
            PairCovers.build(d, jl, z, model.num_vars) for d, jl in zip(layers, maps, strict=True)
        ]
        probe_sep = JointSeparator(maps, z, model.num_vars, every)
        _bound_candidates(loop, inc, z, [ubs[c] for c in keep], integer, stats, probe_sep)
    if loop.closed():
        proven = True
    elif backend == "scip":
        stats["components"] = flags
        proven = branch_and_cut(loop, z, mip_rel_gap=mip_rel_gap, flags=flags, **options)
    else:
        proven = loop.milp(backend, mip_rel_gap=mip_rel_gap, options=options)
    stats.update(cuts=model.num_cuts, separations=sep.calls, separated=dict(sep.found))
    bound = min(loop.bound, screen_bound)
    return _joint_result(instance, reach, closures, air, inc, bound, proven, name, t0, stats)


PROBE_ROUNDS = 1
"""LP cut rounds per candidate when :func:`_bound_candidates` bounds it."""

PROBE_SHARE = 0.7
"""Share of the time left that :func:`_bound_candidates` may spend."""

PROBE_LP: dict[str, Any] = {"presolve": "off", "simplex_strategy": 1}
"""HiGHS options of the probing LPs: dual simplex from the last basis (one bound changed)."""


def _bound_candidates(
    loop: CutLoop,
    inc: _Incumbent,
    z: np.ndarray,
    screen: Sequence[float],
    integer: bool,
    stats: dict[str, Any],
    sep: JointSeparator,
) -> None:
    """Bound each candidate by the LP with its ``z_c`` fixed to one (rounds of ``sep``: GSECs
    and every vehicle's pair covers, the cuts kept in the model: they are valid everywhere;
    with ``z_c`` fixed a cover is the conflict of two nodes no path to ``c``'s end holds),
    add ``objective <= Σ_c U_c z_c``, fix out the candidates that cannot beat the incumbent
    and tighten the loop's bound to ``max U_c``.

    Candidates go by decreasing screening bound; one already at most the incumbent needs
    no LP. A candidate not reached in the time share keeps its screening bound (the reward of its
    two pruned closures, valid for every vehicle count). The LP with ``z_c = 1`` relaxes
    the model restricted to ``z_c = 1``, so its value bounds every point choosing ``c``; an
    infeasible LP means no point chooses ``c``.
    """
    model = loop.model
    bounds = np.asarray(screen, dtype=float).copy()
    end = time.perf_counter() + PROBE_SHARE * loop.left()
    lp = HighsSession(model, relax=True)
    probed = 0
    for c in np.argsort(-bounds, kind="stable"):
        if time.perf_counter() >= end or bounds[c] <= inc.objective:
            break
        col = int(z[c])
        lp.h.changeColBounds(col, 1.0, 1.0)
        value: float | None = None
        for _ in range(PROBE_ROUNDS):
            sol = lp.run(time_limit=time_limit_from(end - time.perf_counter()), options=PROBE_LP)
            if sol.status is Status.INFEASIBLE:
                value = -math.inf
                break
            if sol.status is not Status.OPTIMAL or sol.objective is None or sol.x is None:
                break
            value = sol.objective
            rows = sep(sol.x, integral=False)
            if not len(rows):
                break
            add_rows(model, rows, lp)
        lp.h.changeColBounds(col, 0.0, 1.0)
        if value is not None:
            probed += 1
            safe = -math.inf if value == -math.inf else safe_bound(value, integer=integer, rel=1e-6)
            bounds[c] = min(bounds[c], safe)
    out = dominated_candidates(bounds, inc.objective, inc.choice)
    model.ub[z[out]] = 0.0
    live = np.setdiff1d(np.arange(z.size), out)
    if live.size:
        bounds[out] = bounds[live].min()
        add_rows(model, candidate_bound_row(model, z, bounds))
        loop.tighten(float(bounds[live].max()), 0.0)
    stats.update(probed_candidates=probed, fixed_out_candidates=int(out.size))


def _team_routes(routes: list[list[int]], data: LayerData) -> list[list[int]]:
    """Vehicle routes made disjoint but for start and end (a node stays on its first route;
    on a metric closure dropping a node never lengthens a route), ordered as the model's
    symmetry rows ask: by lowest interior closure position, routes without one last."""
    seen: set[int] = set()
    out = []
    for r in routes:
        inner = [u for u in r[1:-1] if u not in seen]
        seen.update(inner)
        out.append([r[0], *inner, r[-1]] if len(r) > 1 else list(r))
    return sorted(out, key=lambda r: min(r[1:-1]) if len(r) > 2 else len(data.rewards) + 1)


def _direct(end: int) -> list[int]:
    """The direct route from the start to closure position ``end`` (``[0]``: a closed tour)."""
    return [0] if end == 0 else [0, int(end)]


def _closure_route(cl: MultiEndClosure, walk: tuple[Hashable, ...]) -> list[int]:
    """A walk as closure positions: start, the rewarded closure nodes in first-visit order,
    its end.

    Consecutive positions are joined by shortest paths, so the route is no longer than the
    walk and collects the same rewards (every rewarded node of a feasible walk is in the
    closure; the model leaves no arc out of an unrewarded node but the start).
    """
    lg = cl.layer
    where = {node: p for p, node in enumerate(cl.closure) if lg.rewards[node] > 0}
    end = cl.position(lg.index[walk[-1]])
    inner = (where.get(lg.index[u]) for u in walk[1:])
    seq = dict.fromkeys(p for p in inner if p is not None and p not in (0, end))
    return [0, *seq, end]


def _joint_result(
    instance: CoupledInstance,
    reach: Reach,
    closures: list[MultiEndClosure],
    air: list[Hashable],
    inc: _Incumbent,
    bound: float,
    proven: bool,
    name: str,
    t0: float,
    stats: dict[str, Any],
) -> CoupledResult:
    """The coupled result of the best tour found (shortest paths when there is none)."""
    if inc.routes is None and instance.is_team:
        a = air[0]
        shortest = (reach.uav_walk_to(instance, a),) + ((),) * (instance.uavs - 1)
        return team_result(
            instance,
            shortest,
            reach.ugv_walk_to(instance, instance.projection[a]),
            Pair(instance.projection[a], a),
            status=Status.TIME_LIMIT,
            coupling="joint",
            solver=name,
            t0=t0,
            stats=dict(stats, message="no integer solution in time; shortest paths kept"),
            bound=bound if math.isfinite(bound) else None,
        )
    if inc.routes is None:
        a = air[0]
        return CoupledResult.from_walks(
            instance,
            reach.uav_walk_to(instance, a),
            reach.ugv_walk_to(instance, instance.projection[a]),
            collect=Pair(instance.projection[a], a),
            status=Status.TIME_LIMIT,
            coupling="joint",
            solver=name,
            runtime_s=time.perf_counter() - t0,
            bound=bound if math.isfinite(bound) else None,
            stats=dict(stats, message="no integer solution in time; shortest paths kept"),
        )
    if inc.objective >= bound - 1e-9:
        proven = True
    a = air[inc.choice]
    walks: list[tuple[Hashable, ...]] = [
        cl.expand(route) for cl, route in zip(closures, inc.routes, strict=True)
    ]
    if instance.is_team:
        return team_result(
            instance,
            walks[:-1],
            walks[-1],
            Pair(instance.projection[a], a),
            status=Status.OPTIMAL if proven else Status.TIME_LIMIT,
            coupling="joint",
            solver=name,
            t0=t0,
            stats=stats,
            bound=inc.objective if proven else (bound if math.isfinite(bound) else None),
        )
    return CoupledResult.from_walks(
        instance,
        walks[0],
        walks[1],
        collect=Pair(instance.projection[a], a),
        status=Status.OPTIMAL if proven else Status.TIME_LIMIT,
        coupling="joint",
        solver=name,
        runtime_s=time.perf_counter() - t0,
        bound=inc.objective if proven else (bound if math.isfinite(bound) else None),
        stats=stats,
    )
