"""GRASP kernels as units: the length moves never lengthen a route and keep its node set; the
reward moves keep ``visited`` equal to the route's node set, stay within the budget and never
lose reward."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import op_instances

from eace_opt.instance import OPInstance
from eace_opt.solvers.grasp.arrays import Uniforms, route_length, route_reward
from eace_opt.solvers.grasp.construct import construct, fill, perturb
from eace_opt.solvers.grasp.improve import exchange, insert_drop, local_search, remove_refill, top3
from eace_opt.solvers.grasp.moves import or_opt, shorten, two_opt
from eace_opt.solvers.grasp.relink import relink
from eace_opt.solvers.grasp.workspace import Problem
from eace_opt.tolerance import close, fits_budget

SETTINGS = settings(max_examples=40, deadline=None)


class State:
    """A route buffer, its node flags and the random stream, as the workspace builds them."""

    def __init__(self, inst: OPInstance, route: list[int], seed: int) -> None:
        self.inst = inst
        self.prob = Problem.of(inst)
        n = self.prob.n
        self.route = np.zeros(n + 2, np.int64)
        self.route[: len(route)] = route
        self.m = len(route)
        self.visited = np.zeros(n, np.bool_)
        self.visited[route] = True
        rng = np.random.default_rng(seed)
        self.rs = Uniforms(rng.random(4 * n + 64), np.zeros(1, np.int64))
        self.order = rng.random(n)
        self.buf = np.zeros(n + 2, np.int64)
        self.work = np.zeros(n + 2, np.int64)

    def nodes(self) -> list[int]:
        return [int(v) for v in self.route[: self.m]]

    def length(self) -> float:
        return float(route_length(self.route, self.m, self.prob.arrays.d))

    def reward(self) -> float:
        return float(route_reward(self.route, self.m, self.prob.arrays.rewards, self.inst.is_tour))

    def check(self) -> None:
        """``visited`` is the node set, endpoints fixed, interior nodes distinct and allowed."""
        nodes = self.nodes()
        inst = self.inst
        assert nodes[0] == inst.start and nodes[-1] == inst.end
        inner = nodes[1:-1]
        assert len(set(inner)) == len(inner)
        assert all(self.prob.allowed[v] for v in inner)
        assert set(np.flatnonzero(self.visited)) == set(nodes)


@st.composite
def routes(draw: st.DrawFn, feasible: bool) -> tuple[OPInstance, list[int], int]:
    """An instance and a route through a random subset of its insertable nodes, in random
    order; with ``feasible`` the route is cut back until it fits the budget."""
    inst = draw(op_instances(max_n=12, min_n=3).filter(lambda i: not i.is_trivially_infeasible))
    allowed = Problem.of(inst).allowed
    pool = [int(v) for v in np.flatnonzero(allowed)]
    inner = draw(st.permutations(pool)) if pool else []
    inner = inner[: draw(st.integers(0, len(inner)))]
    route = [inst.start, *inner, inst.end]
    while feasible and not fits_budget(inst.route_length(route), inst.budget):
        route.pop(-2)
    return inst, route, draw(st.integers(0, 2**16))


@SETTINGS
@given(routes(feasible=False))
def test_length_moves_never_lengthen_and_keep_nodes(
    case: tuple[OPInstance, list[int], int],
) -> None:
    inst, route, seed = case
    for move in ("two_opt", "or_opt", "shorten"):
        s = State(inst, route, seed)
        before = s.length()
        arrays = s.prob.arrays
        if move == "two_opt":
            if not arrays.sym:
                continue
            two_opt(s.route, s.m, arrays.d)
        elif move == "or_opt":
            or_opt(s.route, s.m, arrays.d, arrays.sym, s.buf)
        else:
            returned = shorten(s.route, s.m, arrays.d, arrays.sym, s.buf)
            assert close(returned, s.length())
        assert s.length() <= before + 1e-9
        assert sorted(s.nodes()[1:-1]) == sorted(route[1:-1])
        s.check()


@SETTINGS
@given(routes(feasible=True))
def test_reward_moves_keep_visited_budget_and_reward(
    case: tuple[OPInstance, list[int], int],
) -> None:
    inst, route, seed = case
    for move in ("fill", "exchange", "insert_drop", "remove_refill", "local_search"):
        s = State(inst, route, seed)
        r0, len0 = s.reward(), s.length()
        a = s.prob.arrays
        if move == "fill":
            s.m, length = fill(s.route, s.m, len0, a, s.visited, s.prob.allowed, 0, 0.5, s.rs)
        elif move == "exchange":
            _, s.m, length = exchange(s.route, s.m, len0, a, s.visited, s.prob.allowed)
        elif move == "insert_drop":
            top = top3(s.route, s.m, a, s.visited, s.prob.allowed)
            _, s.m, length = insert_drop(
                s.route, s.m, len0, a, s.visited, s.prob.allowed, top, s.work
            )
        elif move == "remove_refill":
            _, s.m, length = remove_refill(
                s.route, s.m, len0, a, s.visited, s.prob.allowed, s.order, s.rs, s.buf, s.work
            )
        else:
            s.m, length = local_search(
                s.route, s.m, a, s.visited, s.prob.allowed, s.order, s.rs, s.buf, s.work
            )
        s.check()
        assert close(length, s.length())
        assert fits_budget(s.length(), inst.budget)
        assert s.reward() >= r0 - 1e-9


@SETTINGS
@given(routes(feasible=True), st.sampled_from([0, 1, 2, 3]), st.floats(0.0, 1.0))
def test_constructions_and_perturbation_are_feasible(
    case: tuple[OPInstance, list[int], int], mode: int, alpha: float
) -> None:
    inst, route, seed = case
    s = State(inst, [inst.start, inst.end], seed)
    s.m, length = construct(
        s.route, s.m, s.prob.arrays, s.visited, s.prob.allowed, mode, alpha, s.rs, s.buf
    )
    s.check()
    assert close(length, s.length()) and fits_budget(s.length(), inst.budget)
    p = State(inst, route, seed)
    if p.m > 2:
        p.m, length = perturb(
            p.route, p.m, p.prob.arrays, p.visited, p.prob.allowed, 1, 1, min(mode, 2), alpha,
            p.rs, p.buf,
        )  # fmt: skip
        p.check()
        assert route[1] not in p.nodes()[1:-1]
        assert close(length, p.length()) and fits_budget(p.length(), inst.budget)


@SETTINGS
@given(routes(feasible=True), routes(feasible=True))
def test_relink_best_intermediate_is_feasible(
    case: tuple[OPInstance, list[int], int], other: tuple[OPInstance, list[int], int]
) -> None:
    """Only the best intermediate is the kernel's answer; its working route is scratch."""
    inst, route, seed = case
    s = State(inst, route, seed)
    guide = np.zeros(s.prob.n, np.bool_)
    guide[[v for v in other[1] if v < s.prob.n]] = True
    best = np.zeros(s.prob.n + 2, np.int64)
    best_m, best_r = relink(
        s.route, s.m, s.prob.arrays, s.visited, s.prob.allowed, guide, s.buf, best
    )
    if best_m:
        nodes = [int(v) for v in best[:best_m]]
        assert nodes[0] == inst.start and nodes[-1] == inst.end
        assert len(set(nodes[1:-1])) == best_m - 2
        assert fits_budget(inst.route_length(nodes), inst.budget)
        assert close(best_r, float(inst.rewards[nodes[1:-1]].sum()))
