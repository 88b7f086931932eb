"""Validation of coupled results: everything re-derived from the instance, never the solver.

:func:`validate_coupled` checks a :class:`~eace_opt.coupled.result.CoupledResult` against its
:class:`~eace_opt.coupled.instance.CoupledInstance`:

- σ_uav uses only UAV-layer edges and σ_ugv only UGV-layer edges (nodes of the right layer);
- both walks start at the release pair and σ_ugv starts at π(start of σ_uav) and ends at
  π(end of σ_uav); the collect pair is a candidate joined by a rendezvous edge;
- flight time length/v_uav <= τ̄ and drive time <= τ̄, with the OP validator's tolerance
  (relative 1e-9, absolute 1e-7 on the lengths);
- rewards (each distinct node once per layer), objective, lengths and times recounted; a
  claimed number that is not finite (NaN, infinity) is a violation, never "close enough";
- a fallback has σ_uav = ∅, no collect pair, really has no feasible candidate, and its UGV
  walk drives to the target the fallback rule of Algorithm 2 names (no budget applies).

Reachability and the fallback target are recomputed here with networkx shortest paths on
the instance's layers; nothing is shared with the solvers' code, so a bug in their fallback
rule is not mirrored in its check.

With several UAVs (``instance.uavs`` = k > 1) the result must carry k walks, take-off and
landing times and per-node holds, and the timeline of
:mod:`eace_opt.coupled.schedule` is re-derived here from the instance alone (never with the
planner's code):

- every flying UAV's walk uses UAV-layer edges from v'_rel to v'_col and its flight length
  fits τ̄·v_uav; its airborne time (landing - take-off) fits τ̄; its landing equals take-off
  + length/v_uav + its holds, and is not before the UGV reaches the collect (the UGV leaves
  v_rel at the last take-off); a UAV with an empty walk stays on the UGV;
- rewards: S^uav counts each distinct air node once over all UAVs, and the per-UAV credits
  must add up to exactly that (no reward counted twice);
- separation: for every pair of flying UAVs, the least distance between their
  piecewise-linear flights while both are airborne is at least ``separation_m``, found
  exactly (the minimum of the squared distance on every common linear piece); and at each
  take-off and landing every other airborne UAV is at least ``separation_m`` from the
  column between that UAV's first or last air node and the carrier (the release or collect
  ground node): the climb and descent are instantaneous and run straight from the UAV docked
  on the carrier to the air node, so the whole vertical strip between the line under the air
  node and the line through the carrier counts, from the air node's height to the floor.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Hashable, Iterable, Mapping, Sequence

import networkx as nx

from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.result import CoupledResult, walk_reward
from eace_opt.result import Status
from eace_opt.tolerance import close, fits_budget
from eace_opt.validation import OBJECTIVE_TOL, ValidationReport, walk_length

__all__ = ["fallback_target", "first_feasible_candidate", "validate_coupled"]


def _walk_length(graph: nx.Graph, walk: Sequence[Hashable], layer: str, v: list[str]) -> float:
    def edge_length(a: Hashable, b: Hashable) -> float:
        return float(graph.edges[a, b]["length"])

    where = f"{layer.upper()} layer"
    length = walk_length(graph, walk, edge_length, v, walk_name=f"{layer} walk", where=where)
    return 0.0 if length is None else length


def validate_coupled(instance: CoupledInstance, result: CoupledResult) -> ValidationReport:
    """Check ``result`` against ``instance``; ``report.ok`` when no rule is broken.

    The report's ``objective`` is the recounted objective, ``length`` the UAV length and
    ``budget`` the UAV budget (τ̄·v_uav); ``notes`` carry the UGV figures.
    """
    v: list[str] = []
    if result.status is Status.ERROR:
        return ValidationReport(("solver reported an error",), 0.0, 0.0, instance.uav_budget_m)
    if instance.is_team or result.is_team:
        return _validate_team(instance, result)
    v_rel = instance.release[0]
    uav_walk, ugv_walk = list(result.uav_walk), list(result.ugv_walk)
    if not ugv_walk:
        v.append("UGV walk is empty (it must contain at least the release node)")
        return ValidationReport(tuple(v), 0.0, 0.0, instance.uav_budget_m)
    if ugv_walk[0] != v_rel:
        v.append(f"UGV walk starts at {ugv_walk[0]!r}, not at the release node {v_rel!r}")
    uav_len = _walk_length(instance.uav_graph, uav_walk, "uav", v)
    ugv_len = _walk_length(instance.ugv_graph, ugv_walk, "ugv", v)
    if result.fallback or result.collect is None:
        _check_fallback(instance, result, ugv_walk, v)
    else:
        _check_tour(instance, result, uav_walk, ugv_walk, uav_len, ugv_len, v)
    uav_rew = walk_reward(instance.uav_graph, [u for u in uav_walk if u in instance.uav_graph])
    ugv_rew = walk_reward(instance.ugv_graph, [u for u in ugv_walk if u in instance.ugv_graph])
    objective = uav_rew + ugv_rew
    tol = OBJECTIVE_TOL * max(1.0, abs(objective))
    for label, reported, actual in (
        ("uav_reward", result.uav_reward, uav_rew),
        ("ugv_reward", result.ugv_reward, ugv_rew),
        ("objective", result.objective, objective),
    ):
        if not math.isfinite(reported):
            v.append(f"reported {label} {reported} is not a finite number")
        elif abs(reported - actual) > tol:
            v.append(f"reported {label} {reported:g} != recomputed {actual:g}")
    for label, reported, actual in (
        ("uav_length_m", result.uav_length_m, uav_len),
        ("ugv_length_m", result.ugv_length_m, ugv_len),
    ):
        if not close(reported, actual):
            v.append(f"reported {label} {reported:.9g} != recomputed {actual:.9g}")
    for label, reported, length, speed in (
        ("uav_time_s", result.uav_time_s, uav_len, instance.v_uav),
        ("ugv_time_s", result.ugv_time_s, ugv_len, instance.v_ugv),
    ):
        expected = 0.0 if length == 0 else (length / speed if speed > 0 else float("inf"))
        if not (reported == expected or close(reported, expected)):
            v.append(f"reported {label} {reported:.9g} != length/speed {expected:.9g}")
    if result.bound is not None and not math.isfinite(result.bound):
        v.append(f"reported bound {result.bound} is not a finite number")
    elif result.bound is not None and result.bound < objective - tol:
        v.append(f"bound {result.bound:g} is below the objective {objective:g}")
    notes = (f"ugv length {ugv_len:.6g} (budget {instance.ugv_budget_m:g})",)
    return ValidationReport(tuple(v), objective, uav_len, instance.uav_budget_m, notes)


def _check_tour(
    instance: CoupledInstance,
    result: CoupledResult,
    uav_walk: list[Hashable],
    ugv_walk: list[Hashable],
    uav_len: float,
    ugv_len: float,
    v: list[str],
) -> None:
    va_rel = instance.release[1]
    assert result.collect is not None
    col_g, col_a = result.collect
    if not uav_walk:
        v.append("UAV walk is empty but a collect pair is given (not a fallback)")
        return
    if uav_walk[0] != va_rel:
        v.append(f"UAV walk starts at {uav_walk[0]!r}, not at the release air node {va_rel!r}")
    proj = instance.projection
    if proj.get(uav_walk[0]) != ugv_walk[0]:
        v.append(f"UGV walk starts at {ugv_walk[0]!r}, not at π({uav_walk[0]!r})")
    if proj.get(uav_walk[-1]) != ugv_walk[-1]:
        v.append(f"UGV walk ends at {ugv_walk[-1]!r}, not at π({uav_walk[-1]!r})")
    if uav_walk[-1] != col_a:
        v.append(f"UAV walk ends at {uav_walk[-1]!r}, not at the collect air node {col_a!r}")
    if ugv_walk[-1] != col_g:
        v.append(f"UGV walk ends at {ugv_walk[-1]!r}, not at the collect ground node {col_g!r}")
    if proj.get(col_a) != col_g:
        v.append(f"collect pair ({col_g!r}, {col_a!r}) has no rendezvous edge")
    if col_a not in (instance.candidates or ()):
        v.append(f"collect air node {col_a!r} is not a candidate")
    if not fits_budget(uav_len, instance.uav_budget_m):
        v.append(
            f"UAV flight time {uav_len / instance.v_uav:.6g} s exceeds τ̄ = "
            f"{instance.max_flight_time_s:g} s (length {uav_len:.9g} > {instance.uav_budget_m:.9g})"
        )
    if not fits_budget(ugv_len, instance.ugv_budget_m):
        v.append(
            f"UGV drive time {ugv_len / instance.v_ugv:.6g} s exceeds τ̄ = "
            f"{instance.max_flight_time_s:g} s (length {ugv_len:.9g} > {instance.ugv_budget_m:.9g})"
        )


def _check_fallback(
    instance: CoupledInstance, result: CoupledResult, ugv_walk: list[Hashable], v: list[str]
) -> None:
    if result.uav_walk:
        v.append("fallback result has a UAV walk; the UAV must stay on the UGV (σ_uav = ∅)")
    if result.collect is not None or not result.fallback:
        v.append("fallback must have collect = None and fallback = True")
    if any(u not in instance.ugv_graph for u in ugv_walk):
        return
    d_uav = _distances(instance.uav_graph, instance.release[1])
    d_ugv = _distances(instance.ugv_graph, instance.release[0])
    feasible = first_feasible_candidate(instance, d_uav, d_ugv)
    if feasible is not None:
        v.append(
            f"fallback taken but candidate {feasible!r} is reachable by both robots "
            "within the flight time"
        )
    target, reason, node = fallback_target(instance, d_ugv)
    if ugv_walk[-1] != target:
        v.append(
            f"fallback UGV walk ends at {ugv_walk[-1]!r}, not at {target!r} "
            f"({reason}{'' if node is None else f' node {node!r}'})"
        )


def _distances(graph: nx.Graph, source: Hashable) -> dict[Hashable, float]:
    """Shortest-path length (edge attribute ``length``) from ``source`` to every reachable node."""
    return dict(nx.single_source_dijkstra_path_length(graph, source, weight="length"))


def first_feasible_candidate(
    instance: CoupledInstance, d_uav: Mapping[Hashable, float], d_ugv: Mapping[Hashable, float]
) -> Hashable | None:
    """The first candidate both robots reach within their budgets (Algorithm 2, line 6).

    ``d_uav`` / ``d_ugv`` are the distances from v'_rel / v_rel on their layers.
    """
    for a in instance.candidates or ():
        da = d_uav.get(a, math.inf)
        dg = d_ugv.get(instance.projection[a], math.inf)
        if fits_budget(da, instance.uav_budget_m) and fits_budget(dg, instance.ugv_budget_m):
            return a
    return None


def fallback_target(
    instance: CoupledInstance, d_ugv: Mapping[Hashable, float]
) -> tuple[Hashable, str, Hashable | None]:
    """Where the fallback of Algorithm 2 sends the UGV: ``(target, reason, node)``.

    The node of maximum gain over V_uav ∪ V_ugv, counting only ground nodes the UGV reaches
    (``d_ugv``: distances from v_rel); ties prefer ground nodes, then layer order. A ground
    node is the target itself (``"ground"``); an air node sends the UGV to its projection
    when reachable, else to the reachable ground node horizontally nearest to it (ties: the
    nearer by path length, then layer order) (``"air"``). No positive gain: stay at v_rel
    (``"stay"``).
    """
    v_rel = instance.release[0]
    best_g, g_val = _first_max(
        (g, instance.ugv_reward(g)) for g in instance.ugv_graph.nodes if g in d_ugv
    )
    best_a, a_val = _first_max((a, instance.uav_reward(a)) for a in instance.uav_graph.nodes)
    if max(g_val, a_val) <= 0:
        return v_rel, "stay", None
    if g_val >= a_val:
        return best_g, "ground", best_g
    proj = instance.projection.get(best_a)
    if proj is not None and proj in d_ugv:
        return proj, "air", best_a
    pos = instance.uav_graph.nodes[best_a].get("pos", (0.0, 0.0, 0.0))
    ax, ay = float(pos[0]), float(pos[1])

    def key(item: tuple[int, Hashable]) -> tuple[float, float, int]:
        order, g = item
        gp = instance.ugv_graph.nodes[g].get("pos")
        horiz = math.inf if gp is None else math.hypot(float(gp[0]) - ax, float(gp[1]) - ay)
        return horiz, d_ugv[g], order

    reachable = [(i, g) for i, g in enumerate(instance.ugv_graph.nodes) if g in d_ugv]
    return min(reachable, key=key)[1], "air", best_a


def _first_max(items: Iterable[tuple[Hashable, float]]) -> tuple[Hashable | None, float]:
    """The first item of largest value (``(None, -inf)`` when there is none)."""
    best: Hashable | None = None
    val = -math.inf
    for node, value in items:
        if value > val:
            best, val = node, value
    return best, val


# ---------------------------------------------------------------------- several UAVs
SEPARATION_TOL = 1e-6
"""Distances this close to the separation are accepted (m)."""


def _validate_team(instance: CoupledInstance, result: CoupledResult) -> ValidationReport:
    """The rules of a tour with several UAVs (module docstring)."""
    v: list[str] = []
    k = instance.uavs
    budget = instance.uav_budget_m
    if result.uavs != k:
        v.append(f"result has {result.uavs} UAVs, the instance {k}")
        return ValidationReport(tuple(v), 0.0, 0.0, budget)
    walks = [list(w) for w in result.uav_walks]
    for label, seq in (
        ("uav_walks", walks),
        ("takeoff_s", result.takeoff_s),
        ("landing_s", result.landing_s),
        ("dwell_s", result.dwell_s),
    ):
        if len(seq) != k:
            v.append(f"{label} has {len(seq)} entries, expected one per UAV ({k})")
    if v:
        return ValidationReport(tuple(v), 0.0, 0.0, budget)
    ugv_walk = list(result.ugv_walk)
    if not ugv_walk:
        v.append("UGV walk is empty (it must contain at least the release node)")
        return ValidationReport(tuple(v), 0.0, 0.0, budget)
    if ugv_walk[0] != instance.release[0]:
        v.append(f"UGV walk starts at {ugv_walk[0]!r}, not at the release node")
    ugv_len = _walk_length(instance.ugv_graph, ugv_walk, "ugv", v)
    lengths = [
        _walk_length(instance.uav_graph, w, f"uav {i}", v) if w else 0.0
        for i, w in enumerate(walks)
    ]
    flying = [i for i, w in enumerate(walks) if w]
    if result.fallback or result.collect is None:
        if flying:
            v.append(f"fallback result has UAV walks (UAVs {flying}); every UAV stays on the UGV")
        _check_fallback(instance, _as_one_uav(result), ugv_walk, v)
    else:
        _check_team_tour(instance, result, walks, ugv_walk, lengths, ugv_len, v)
    union = [u for w in walks for u in w if u in instance.uav_graph]
    uav_rew = walk_reward(instance.uav_graph, union)
    ugv_rew = walk_reward(instance.ugv_graph, [u for u in ugv_walk if u in instance.ugv_graph])
    objective = uav_rew + ugv_rew
    tol = OBJECTIVE_TOL * max(1.0, abs(objective))
    credits = list(result.uav_route_rewards)
    if len(credits) != k:
        v.append(f"uav_route_rewards has {len(credits)} entries, expected {k}")
    elif not all(math.isfinite(c) for c in credits):
        v.append("a per-UAV reward is not a finite number")
    elif abs(sum(credits) - uav_rew) > tol:
        v.append(
            f"per-UAV rewards sum to {sum(credits):g}, the distinct nodes of all walks hold "
            f"{uav_rew:g} (a reward counted twice or not at all)"
        )
    for label, reported, actual in (
        ("uav_reward", result.uav_reward, uav_rew),
        ("ugv_reward", result.ugv_reward, ugv_rew),
        ("objective", result.objective, objective),
    ):
        if not math.isfinite(reported):
            v.append(f"reported {label} {reported} is not a finite number")
        elif abs(reported - actual) > tol:
            v.append(f"reported {label} {reported:g} != recomputed {actual:g}")
    if not close(result.uav_length_m, sum(lengths)):
        v.append(f"reported uav_length_m {result.uav_length_m:.9g} != sum {sum(lengths):.9g}")
    if not close(result.ugv_length_m, ugv_len):
        v.append(f"reported ugv_length_m {result.ugv_length_m:.9g} != recomputed {ugv_len:.9g}")
    if result.bound is not None and not math.isfinite(result.bound):
        v.append(f"reported bound {result.bound} is not a finite number")
    elif result.bound is not None and result.bound < objective - tol:
        v.append(f"bound {result.bound:g} is below the objective {objective:g}")
    longest = max(lengths, default=0.0)
    notes = (f"ugv length {ugv_len:.6g} (budget {instance.ugv_budget_m:g})",)
    return ValidationReport(tuple(v), objective, sum(lengths), budget, notes, longest=longest)


def _as_one_uav(result: CoupledResult) -> CoupledResult:
    """``result`` seen as a one-UAV fallback (its first walk), for the fallback rule."""
    first = result.uav_walks[0] if result.uav_walks else ()
    return CoupledResult(**{**result.__dict__, "uav_walk": tuple(first), "uavs": 1})


def _check_team_tour(
    instance: CoupledInstance,
    result: CoupledResult,
    walks: list[list[Hashable]],
    ugv_walk: list[Hashable],
    lengths: list[float],
    ugv_len: float,
    v: list[str],
) -> None:
    """Release, collect, budgets, timeline and separation of a tour with several UAVs."""
    assert result.collect is not None
    col_g, col_a = result.collect
    va_rel = instance.release[1]
    if instance.projection.get(col_a) != col_g:
        v.append(f"collect pair ({col_g!r}, {col_a!r}) has no rendezvous edge")
    if col_a not in (instance.candidates or ()):
        v.append(f"collect air node {col_a!r} is not a candidate")
    if ugv_walk[-1] != col_g:
        v.append(f"UGV walk ends at {ugv_walk[-1]!r}, not at the collect ground node {col_g!r}")
    if not fits_budget(ugv_len, instance.ugv_budget_m):
        v.append(
            f"UGV drive length {ugv_len:.9g} exceeds its budget {instance.ugv_budget_m:.9g} "
            "(τ̄ less the take-off window, times v_ugv)"
        )
    flying = [i for i, w in enumerate(walks) if w]
    if not flying:
        v.append("no UAV flies but a collect pair is given (not a fallback)")
        return
    times_ok = True
    for i in flying:
        w = walks[i]
        if w[0] != va_rel:
            v.append(f"UAV {i} walk starts at {w[0]!r}, not at the release air node {va_rel!r}")
        if w[-1] != col_a:
            v.append(f"UAV {i} walk ends at {w[-1]!r}, not at the collect air node {col_a!r}")
        if not fits_budget(lengths[i], instance.uav_budget_m):
            v.append(
                f"UAV {i} flight length {lengths[i]:.9g} exceeds τ̄·v_uav = "
                f"{instance.uav_budget_m:.9g}"
            )
        dwell = result.dwell_s[i]
        numbers = [result.takeoff_s[i], result.landing_s[i], *dwell]
        if len(dwell) != len(w):
            v.append(f"UAV {i} has {len(dwell)} holds for {len(w)} walk nodes")
            times_ok = False
        elif not all(math.isfinite(x) for x in numbers) or min(numbers) < 0:
            v.append(f"UAV {i} times must be finite and >= 0, got {numbers[:4]}...")
            times_ok = False
    if not times_ok:
        return
    depart = max(result.takeoff_s[i] for i in flying)
    ugv_arrival = depart + (ugv_len / instance.v_ugv if instance.v_ugv > 0 else math.inf)
    for i in flying:
        up, down = result.takeoff_s[i], result.landing_s[i]
        expected = up + lengths[i] / instance.v_uav + sum(result.dwell_s[i])
        if not close(down, expected):
            v.append(
                f"UAV {i} lands at {down:.9g} s, but take-off + flight + holds give "
                f"{expected:.9g} s"
            )
        if down < ugv_arrival - 1e-7:
            v.append(
                f"UAV {i} lands at {down:.6g} s, before the UGV reaches the collect "
                f"({ugv_arrival:.6g} s)"
            )
        if not fits_budget(down - up, instance.max_flight_time_s):
            v.append(
                f"UAV {i} is airborne {down - up:.6g} s, more than τ̄ = "
                f"{instance.max_flight_time_s:g} s"
            )
    tracks = {i: _track(instance, walks[i], result.takeoff_s[i], result.dwell_s[i]) for i in flying}
    if any(t is None for t in tracks.values()):
        v.append("a UAV walk passes a node without a position; separation cannot be checked")
        return
    for i, j in itertools.combinations(flying, 2):
        ti, tj = tracks[i], tracks[j]
        assert ti is not None and tj is not None
        dist, when = _closest(ti, tj)
        if dist < instance.separation_m - SEPARATION_TOL:
            v.append(
                f"UAVs {i} and {j} come {dist:.4g} m apart at t = {when:.4g} s, less than the "
                f"separation {instance.separation_m:g} m"
            )
    bases = (_ground_xy(instance, instance.release[0]), _ground_xy(instance, result.collect[0]))
    v += _column_violations({i: t for i, t in tracks.items() if t is not None}, instance, bases)


def _ground_xy(instance: CoupledInstance, node: Hashable) -> tuple[float, float] | None:
    """``x, y`` of a UGV-layer node (None when it has no position)."""
    pos = instance.ugv_graph.nodes[node].get("pos") if node in instance.ugv_graph else None
    return None if pos is None else (float(pos[0]), float(pos[1]))


def _to_segment_2d(p: Sequence[float], a: Sequence[float], b: Sequence[float] | None) -> float:
    """Plane distance from ``p`` to the segment ``a``-``b`` (to ``a`` when ``b`` is None)."""
    if b is None:
        return math.hypot(p[0] - a[0], p[1] - a[1])
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = dx * dx + dy * dy
    f = 0.0 if n == 0 else min(1.0, max(0.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / n))
    return math.hypot(p[0] - a[0] - f * dx, p[1] - a[1] - f * dy)


def _column_violations(
    tracks: Mapping[int, Track],
    instance: CoupledInstance,
    bases: tuple[tuple[float, float] | None, tuple[float, float] | None],
) -> list[str]:
    """At each take-off and landing (an instantaneous climb or descent between the carrier
    at ``bases`` (release, collect) and the first or last air node), every other airborne UAV
    clears the whole column."""
    out = []
    for i, ti in tracks.items():
        for what, (t, top), base in (("take-off", ti[0], bases[0]), ("landing", ti[-1], bases[1])):
            for j, tj in tracks.items():
                if j == i or not tj[0][0] < t < tj[-1][0]:
                    continue
                p = _position(tj, t)
                gap = math.hypot(_to_segment_2d(p, top, base), max(0.0, p[2] - top[2]))
                if gap < instance.separation_m - SEPARATION_TOL:
                    out.append(
                        f"UAV {j} is {gap:.4g} m from the column of UAV {i}'s {what} at "
                        f"t = {t:.4g} s, less than the separation {instance.separation_m:g} m"
                    )
    return out


Track = list[tuple[float, tuple[float, float, float]]]


def _track(
    instance: CoupledInstance, walk: list[Hashable], up: float, dwell: Sequence[float]
) -> Track | None:
    """(time, position) corners of one UAV's flight; None when a node has no position."""
    g = instance.uav_graph
    out: Track = []
    t = float(up)
    for j, u in enumerate(walk):
        pos = g.nodes[u].get("pos")
        if pos is None:
            return None
        p = (float(pos[0]), float(pos[1]), float(pos[2]))
        if j and walk[j - 1] != u:
            t += float(g.edges[walk[j - 1], u]["length"]) / instance.v_uav
        out.append((t, p))
        if dwell[j] > 0:
            t += float(dwell[j])
            out.append((t, p))
    return out


def _position(track: Track, t: float) -> tuple[float, float, float]:
    """Position on ``track`` at time ``t`` (inside its time span)."""
    for (t0, p0), (t1, p1) in itertools.pairwise(track):
        if t0 <= t <= t1:
            if t1 == t0:
                return p1
            f = (t - t0) / (t1 - t0)
            return (
                p0[0] + f * (p1[0] - p0[0]),
                p0[1] + f * (p1[1] - p0[1]),
                p0[2] + f * (p1[2] - p0[2]),
            )
    return track[-1][1] if t >= track[-1][0] else track[0][1]


def _closest(a: Track, b: Track) -> tuple[float, float]:
    """Least distance between two tracks while both are airborne, and when."""
    lo, hi = max(a[0][0], b[0][0]), min(a[-1][0], b[-1][0])
    if lo > hi:
        return math.inf, math.nan
    cuts = sorted({lo, hi, *(t for t, _ in a if lo < t < hi), *(t for t, _ in b if lo < t < hi)})
    best, when = math.inf, math.nan
    for t0, t1 in itertools.pairwise(cuts) if len(cuts) > 1 else [(lo, hi)]:
        pa0, pa1 = _position(a, t0), _position(a, t1)
        pb0, pb1 = _position(b, t0), _position(b, t1)
        d0 = [pa0[c] - pb0[c] for c in range(3)]
        d1 = [pa1[c] - pb1[c] for c in range(3)]
        e = [d1[c] - d0[c] for c in range(3)]
        ee = sum(x * x for x in e)
        s = 0.0 if ee == 0 else min(max(-sum(d0[c] * e[c] for c in range(3)) / ee, 0.0), 1.0)
        for frac in (0.0, s, 1.0):
            dist = math.sqrt(sum((d0[c] + frac * e[c]) ** 2 for c in range(3)))
            if dist < best:
                best, when = dist, t0 + frac * (t1 - t0)
    return best, when
