"""Collect by value: the collect pair whose two heuristic OPs give the largest S^uav + S^ugv.

Algorithm 2 ranks the feasible candidates by eq. (1) and keeps the first. Here Algorithm 2's
choice and the ``top_k`` first candidates in ``rank`` order (all of them when ``top_k`` is
None, the default) are evaluated with the OP solver, and the pair with the largest recounted
reward of both walks is kept:

1. Algorithm 2's own choice is solved first, exactly as :func:`solve_utility` solves it (same
   seed, same options, the UGV-OP then the UAV-OP), so the result is never worse than
   ``utility`` on the same instance and seed.
2. The other candidates follow in order of decreasing *closure bound*: the reward of every
   rewarded node ``i`` with ``d*(s, i) + d*(i, t) <= B`` on each layer (no walk within the
   budget can collect more). A candidate whose bound cannot beat the incumbent is skipped, and
   so is its UAV-OP when the UGV walk plus the UAV closure bound cannot.
3. Each layer gets one shared closure (one Dijkstra run per closure node for all candidates);
   a candidate's OP is read from it. UGV-OPs are cached by their collect ground node (air
   nodes sharing a projection share it). These screening OPs get a short GRASP budget
   (``screen_iterations``): GRASP has no warm start, so the short budget is what makes the
   scan cheap.
4. When the winner is not Algorithm 2's pair, its two OPs are solved again with the full
   options and the better walks are kept.

With ``lookahead`` > 0 a pair is scored by S^uav + S^ugv plus ``lookahead`` times the
*potential* of its collect pair for the next tour (which starts there): the rewards this tour's
walks leave, each discounted by ``exp(-d / lookahead_m)`` with ``d`` its shortest-path
distance from the collect node on its layer. The potential never exceeds the same sum over
all rewards, so the closure-bound pruning stays exact for the score. The pick may then
collect less this tour than Algorithm 2's (it trades this tour's reward for the next one's).
"""

from __future__ import annotations

import time
from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from eace_opt.coupled.fallback import Reach
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.layers import LayerGraph, MultiEndClosure
from eace_opt.coupled.result import CoupledResult, walk_reward
from eace_opt.coupled.team import solve_air_team, solve_team_op, team_result
from eace_opt.coupled.utility import fallback_result, online_options, select, solve_layer_op
from eace_opt.pair import Pair
from eace_opt.result import Result, Status
from eace_opt.solvers.registry import solve as solve_op
from eace_opt.tolerance import budget_slack

__all__ = [
    "LOOKAHEAD_M",
    "RANKS",
    "SCREEN_ITERATIONS",
    "VALUE_RANK",
    "VALUE_TOP_K",
    "closure_bounds",
    "solve_value",
]

VALUE_TOP_K: int | None = None
"""Candidates evaluated per tour besides Algorithm 2's (None: every feasible one). Chosen on
the saved coupled instances (``benchmarks/results/coupled-value.md``): with k <= 10 the loss
against the joint optimum stays at 2-10 % for 200-500 nodes per layer, with every candidate
at 0-2.5 %, for under 0.5 s median CPU per call at 500 nodes; exploration tours have at most
``num_candidates`` (30) candidates."""

RANKS = ("utility", "bound")
"""Orders of the candidates before the cut at ``top_k``: eq. (1), or the closure bound."""

VALUE_RANK = "utility"
"""The default order (no effect with every candidate); neither order wins at k <= 10."""

SCREEN_ITERATIONS = 10
"""GRASP iterations per OP of a candidate other than Algorithm 2's (the screening budget)."""

LOOKAHEAD_M = 4.0
"""Default decay length (m) of the next-tour potential (``lookahead`` > 0 only)."""

Walk = tuple[Hashable, ...]


def closure_bounds(
    cl: MultiEndClosure, ends: list[Hashable], budget: float
) -> dict[Hashable, float]:
    """Per end node: the reward of every rewarded node within the layer's budget ellipse.

    A node ``i`` counts when ``d*(s, i) + d*(i, t) <= B`` (``s`` the closure's start, ``t``
    the end); every walk ``s -> t`` of length at most ``B`` visits only such nodes.
    """
    rewards = np.maximum(cl.layer.rewards[cl.closure], 0.0)
    out = {}
    for e in dict.fromkeys(ends):
        row = cl.dist[cl.position(cl.layer.index[e])]
        out[e] = float(rewards[cl.dist[0] + row <= budget_slack(budget)].sum())
    return out


@dataclass(frozen=True)
class _Potential:
    """Next-tour potential of each candidate's collect pair (see the module docstring).

    ``weights[layer][end]`` holds ``exp(-d(end, i) / length)`` for every node ``i`` of the
    layer (0 where unreachable); the potential of a pair is the weighted reward its walks
    leave, summed over both layers and scaled by ``factor``.
    """

    factor: float
    weights: dict[str, dict[Hashable, np.ndarray]]
    rewards: dict[str, np.ndarray]
    index: dict[str, Any]

    @classmethod
    def build(
        cls,
        instance: CoupledInstance,
        reach: Reach,
        air: list[Hashable],
        factor: float,
        length: float,
    ) -> _Potential:
        """Distances from every candidate end on both layers (one Dijkstra per end)."""
        weights: dict[str, dict[Hashable, np.ndarray]] = {}
        for layer, g, ends in (
            ("uav", reach.uav, list(dict.fromkeys(air))),
            ("ugv", reach.ugv, list(dict.fromkeys(instance.projection[a] for a in air))),
        ):
            d, _ = g.dijkstra([g.index[e] for e in ends])
            w = np.exp(-np.where(np.isfinite(d), d, np.inf) / length)
            weights[layer] = {e: w[k] for k, e in enumerate(ends)}
        return cls(
            factor,
            weights,
            {"uav": np.maximum(reach.uav.rewards, 0.0), "ugv": np.maximum(reach.ugv.rewards, 0.0)},
            {"uav": reach.uav.index, "ugv": reach.ugv.index},
        )

    def most(self, layer: str, end: Hashable) -> float:
        """The potential of ``end`` if no walk took anything (an upper bound)."""
        return self.factor * float(self.weights[layer][end] @ self.rewards[layer])

    def left(self, layer: str, end: Hashable, walk: Walk) -> float:
        """The potential of ``end`` after ``walk`` took its nodes' rewards."""
        w, r = self.weights[layer][end], self.rewards[layer]
        taken = [self.index[layer][u] for u in dict.fromkeys(walk)]
        return self.factor * float(w @ r - w[taken] @ r[taken])


@dataclass
class _Scan:
    """Per-layer walks solved so far, the layers' shared closures and the best pair."""

    instance: CoupledInstance
    reach: Reach
    solver: str
    seed: int | None
    closures: dict[str, MultiEndClosure]
    walks: dict[tuple[str, Hashable], tuple[Walk, float]] = field(default_factory=dict)
    best: tuple[float, Hashable] | None = None
    evaluated: int = 0
    pruned: int = 0
    uav_pruned: int = 0
    solver_name: str | None = None
    potential: _Potential | None = None
    team_walks: dict[Hashable, tuple[Walk, ...]] = field(default_factory=dict)

    def score(self, air: Hashable) -> float:
        """This tour's reward of the pair at ``air`` plus its next-tour potential, if any."""
        ground = self.instance.projection[air]
        (wa, ra), (wg, rg) = self.walks[("uav", air)], self.walks[("ugv", ground)]
        if self.potential is None:
            return ra + rg
        return (
            ra + rg + self.potential.left("uav", air, wa) + self.potential.left("ugv", ground, wg)
        )

    def most(self, air: Hashable) -> tuple[float, float]:
        """Upper bounds on the UAV and UGV potential of the pair at ``air`` (0 without)."""
        if self.potential is None:
            return 0.0, 0.0
        return self.potential.most("uav", air), self.potential.most(
            "ugv", self.instance.projection[air]
        )

    def walk(
        self,
        layer: str,
        end: Hashable,
        options: Mapping[str, Any],
        time_limit: float | None,
        *,
        shared: bool = True,
        rival: bool = True,
    ) -> tuple[Walk, float]:
        """The walk of ``layer`` ending at ``end`` and its recounted reward (solved once).

        ``shared`` builds the OP from the layer's shared closure; otherwise it is built and
        solved exactly as :func:`solve_utility` does (:func:`solve_layer_op`). ``rival`` off
        skips a team's one-UAV-at-a-time rival (:func:`~eace_opt.coupled.team.solve_team_op`).
        """
        key = (layer, end)
        if key in self.walks:
            return self.walks[key]
        inst = self.instance
        res: Result | None
        if layer == "uav" and inst.is_team:
            return self._team_walk(end, options, time_limit, shared=shared, rival=rival)
        if shared:
            cl = self.closures[layer]
            budget = inst.uav_budget_m if layer == "uav" else inst.ugv_budget_m
            op = cl.op_instance(cl.layer.index[end], budget, name=f"{inst.name}-{layer}")
            res = solve_op(op, self.solver, time_limit=time_limit, seed=self.seed, **options)
            if res.is_feasible and res.walk is not None:
                w: Walk = tuple(res.walk)
            elif layer == "uav":
                w = self.reach.uav_walk_to(inst, end)
            else:
                w = self.reach.ugv_walk_to(inst, end)
        else:
            w, res, _ = solve_layer_op(
                inst, layer, self.reach, end, self.solver,
                time_limit=time_limit, seed=self.seed, options=options,
            )  # fmt: skip
        if res is not None and self.solver_name is None:
            self.solver_name = res.solver
        graph = inst.uav_graph if layer == "uav" else inst.ugv_graph
        self.walks[key] = (w, walk_reward(graph, w))
        return self.walks[key]

    def _team_walk(
        self,
        end: Hashable,
        options: Mapping[str, Any],
        time_limit: float | None,
        *,
        shared: bool,
        rival: bool = True,
    ) -> tuple[Walk, float]:
        """The air TOP ending at ``end``: its walks are kept in ``team_walks``; the value is
        their concatenation (the union of their nodes) and its reward."""
        inst = self.instance
        res: Result | None
        if shared:
            cl = self.closures["uav"]
            op = cl.op_instance(cl.layer.index[end], inst.uav_budget_m, name=f"{inst.name}-uav")
            walks, res, _ = solve_team_op(
                inst, op, self.solver, time_limit=time_limit, seed=self.seed, options=options,
                rival=rival,
            )  # fmt: skip
            if not walks[0]:
                walks = (self.reach.uav_walk_to(inst, end), *walks[1:])
        else:
            walks, res, _ = solve_air_team(
                inst, self.reach, end, self.solver,
                time_limit=time_limit, seed=self.seed, options=options,
            )  # fmt: skip
        if res is not None and self.solver_name is None:
            self.solver_name = res.solver
        self.team_walks[end] = walks
        union: Walk = tuple(u for w in walks for u in w)
        self.walks[("uav", end)] = (union, walk_reward(inst.uav_graph, union))
        return self.walks[("uav", end)]

    def offer(self, air: Hashable) -> None:
        """Keep ``air`` when its pair's score beats the incumbent's (ties keep the earlier)."""
        self.evaluated += 1
        total = self.score(air)
        if self.best is None or total > self.best[0] + 1e-9:
            self.best = (total, air)


def _options(
    solver: str, time_limit: float | None, merged: dict[str, Any], screen_iterations: int
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Full options (as ``utility`` uses them) and the screening options of the other pairs."""
    full = online_options(solver, time_limit, merged)
    screen = dict(full)
    if solver == "grasp" and "stop" not in screen:
        screen["iterations"] = min(
            int(screen.get("iterations", screen_iterations)), screen_iterations
        )
    return full, screen


def solve_value(
    instance: CoupledInstance,
    *,
    solver: str = "grasp",
    time_limit: float | None = None,
    seed: int | None = None,
    top_k: int | None = VALUE_TOP_K,
    rank: str = VALUE_RANK,
    screen_iterations: int = SCREEN_ITERATIONS,
    lookahead: float = 0.0,
    lookahead_m: float = LOOKAHEAD_M,
    solver_options: Mapping[str, Any] | None = None,
    **options: Any,
) -> CoupledResult:
    """Best pair by the OPs' value among Algorithm 2's and ``top_k`` others (None: all).

    ``rank`` orders the candidates before the cut at ``top_k``: ``"bound"`` (closure bound)
    or ``"utility"`` (eq. (1)). ``time_limit`` (seconds, wall clock): Algorithm 2's pair gets
    a quarter of it per OP, the scan stops once it is spent. ``solver_options`` and other
    keywords go to every OP solve. ``lookahead`` (weight >= 0) and ``lookahead_m`` (decay
    length, m) add the next-tour potential to the score (module docstring).
    """
    _check(top_k, rank, screen_iterations)
    if not (lookahead >= 0 and np.isfinite(lookahead)) or not lookahead_m > 0:
        raise ValueError(
            f"need lookahead >= 0 and lookahead_m > 0, got {lookahead!r} and {lookahead_m!r}"
        )
    t0 = time.perf_counter()
    reach, collect, scored, stats = select(instance)
    stats.update(top_k=top_k, rank=rank, lookahead=lookahead)
    if collect is None:
        return fallback_result(instance, reach, coupling="value", solver=solver, t0=t0, stats=stats)
    full, screen = _options(
        solver, time_limit, {**(solver_options or {}), **options}, screen_iterations
    )
    quarter = None if time_limit is None else time_limit / 4
    air = [c["air"] for c in scored]
    closures = _shared_closures(instance, reach, air)
    ub_a = closure_bounds(closures["uav"], air, instance.uav_budget_m)
    ub_g = closure_bounds(
        closures["ugv"], [instance.projection[a] for a in air], instance.ugv_budget_m
    )
    bound = {a: ub_a[a] + ub_g[instance.projection[a]] for a in air}
    by_u = {c["air"]: c["U"] for c in scored}
    order = sorted(air, key=lambda a: -(bound[a] if rank == "bound" else by_u[a]))
    kept = order[: top_k or len(order)]
    rest = sorted((a for a in kept if a != collect.air), key=lambda a: -bound[a])
    scan = _Scan(instance, reach, solver, seed, closures)
    if lookahead > 0:
        scan.potential = _Potential.build(instance, reach, air, lookahead, lookahead_m)
    _, r_g = scan.walk("ugv", collect.ground, full, quarter, shared=False)
    _, r_a = scan.walk("uav", collect.air, full, quarter, shared=False)
    scan.offer(collect.air)
    for a in rest:
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            break
        _screen_one(scan, a, ub_a[a], ub_g[instance.projection[a]], screen, quarter)
    polished = _polish(scan, collect.air, full, quarter)
    stats.update(
        utility_objective=r_a + r_g,
        closure_bound=max(bound.values()),
        pairs_evaluated=scan.evaluated,
        pairs_pruned=scan.pruned,
        uav_ops_pruned=scan.uav_pruned,
        ops_solved=len(scan.walks),
        polished=polished,
    )
    return _value_result(scan, solver, t0, stats)


def _check(top_k: int | None, rank: str, screen_iterations: int) -> None:
    """``ValueError`` for an option out of range."""
    if top_k is not None and top_k < 1:
        raise ValueError(f"top_k must be >= 1 or None, got {top_k}")
    if rank not in RANKS:
        raise ValueError(f"rank must be one of {', '.join(RANKS)}, got {rank!r}")
    if screen_iterations < 1:
        raise ValueError(f"screen_iterations must be >= 1, got {screen_iterations}")


def _shared_closures(
    instance: CoupledInstance, reach: Reach, air: list[Hashable]
) -> dict[str, MultiEndClosure]:
    """Each layer's closure for paths from its release node to any kept candidate's end."""
    v_rel, va_rel = instance.release
    ends = [instance.projection[a] for a in air]

    def build(
        g: LayerGraph, source: Hashable, targets: list[Hashable], budget: float, d: np.ndarray
    ) -> MultiEndClosure:
        return MultiEndClosure.build(g, g.index[source], [g.index[t] for t in targets], budget, d)

    return {
        "uav": build(reach.uav, va_rel, air, instance.uav_budget_m, reach.d_uav),
        "ugv": build(reach.ugv, v_rel, ends, instance.ugv_budget_m, reach.d_ugv),
    }


def _screen_one(
    scan: _Scan,
    air: Hashable,
    ub_uav: float,
    ub_ugv: float,
    options: Mapping[str, Any],
    time_limit: float | None,
) -> None:
    """Evaluate one candidate unless its closure bounds show it cannot beat the incumbent."""
    assert scan.best is not None
    pot_a, pot_g = scan.most(air)
    if ub_uav + ub_ugv + pot_a + pot_g <= scan.best[0] + 1e-9:
        scan.pruned += 1
        return
    _, r_g = scan.walk("ugv", scan.instance.projection[air], options, time_limit)
    if r_g + pot_g + ub_uav + pot_a <= scan.best[0] + 1e-9:
        scan.uav_pruned += 1
        return
    scan.walk("uav", air, options, time_limit, rival=False)
    scan.offer(air)


def _polish(
    scan: _Scan, utility_air: Hashable, full: Mapping[str, Any], time_limit: float | None
) -> bool:
    """Re-solve the winner's OPs with the full options when it came from the screening."""
    assert scan.best is not None
    air = scan.best[1]
    if air == utility_air:
        return False
    ground = scan.instance.projection[air]
    shared = ground == scan.instance.projection[utility_air]
    polished = False
    for layer, end in (("ugv", ground), ("uav", air)):
        if layer == "ugv" and shared:
            continue
        old = scan.walks.pop((layer, end))
        old_team = scan.team_walks.get(end) if layer == "uav" else None
        new = scan.walk(layer, end, full, time_limit)
        if new[1] < old[1]:
            scan.walks[(layer, end)] = old
            if old_team is not None:
                scan.team_walks[end] = old_team
        polished |= new[1] > old[1]
    scan.best = (scan.score(air), air)
    return polished


def _value_result(scan: _Scan, solver: str, t0: float, stats: dict[str, Any]) -> CoupledResult:
    """The coupled result of the best pair found."""
    assert scan.best is not None
    _, air = scan.best
    ground = scan.instance.projection[air]
    if scan.instance.is_team:
        return team_result(
            scan.instance,
            scan.team_walks[air],
            scan.walks[("ugv", ground)][0],
            Pair(ground, air),
            status=Status.FEASIBLE,
            coupling="value",
            solver=scan.solver_name or solver,
            t0=t0,
            stats=stats,
        )
    return CoupledResult.from_walks(
        scan.instance,
        scan.walks[("uav", air)][0],
        scan.walks[("ugv", ground)][0],
        collect=Pair(ground, air),
        status=Status.FEASIBLE,
        coupling="value",
        solver=scan.solver_name or solver,
        runtime_s=time.perf_counter() - t0,
        stats=stats,
    )
