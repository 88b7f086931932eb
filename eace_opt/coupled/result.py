"""What the coupled solvers return: both robots' walks, the collect pair and recounted figures.

A :class:`CoupledResult` describes one exploration tour (paper §III-C): the UAV walk
σ_uav on the UAV layer from v'_rel to v'_col, the UGV walk σ_ugv on the UGV layer from
v_rel to v_col, and the collect pair ``Pair(v_col, v'_col)``. In the fallback of Algorithm 2
the UAV stays on the UGV (``uav_walk == ()``, ``collect is None``) and the UGV walk is a
free repositioning move. Always build results with :meth:`CoupledResult.from_walks`, which
recounts rewards, lengths and times from the instance.

With several UAVs (:meth:`CoupledResult.from_team_walks`) the result carries one walk per
UAV (``uav_walks``; ``()`` for a UAV that stays on the UGV), each UAV's take-off and landing
times (``takeoff_s``, ``landing_s``, s from the start of the tour) and the reward credited to
each UAV (``uav_route_rewards``: a node visited by several UAVs is credited to the first, so
the credits sum to ``uav_reward``, the reward of the union). ``uav_walk`` is then the first
UAV's walk, ``uav_length_m`` the sum of the walks' lengths and ``uav_time_s`` the longest
flight. A one-UAV result has none of these fields set and is written exactly as before.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from eace_opt.coupled.instance import CoupledInstance
from eace_opt.jsonable import to_jsonable
from eace_opt.pair import Pair
from eace_opt.result import Status, relative_gap, summary_text

__all__ = ["CoupledResult", "credited_rewards", "walk_reward"]


def walk_reward(graph: Any, walk: Sequence[Hashable]) -> float:
    """Reward of the distinct rewarded nodes a walk passes (each node counts once)."""
    nodes = graph.nodes
    return float(sum(float(nodes[u].get("reward", 0.0)) for u in set(walk)))


def credited_rewards(graph: Any, walks: Sequence[Sequence[Hashable]]) -> tuple[float, ...]:
    """Reward credited to each walk: a node counts once, for the first walk that visits it."""
    seen: set[Hashable] = set()
    out = []
    for walk in walks:
        fresh = set(walk) - seen
        seen |= fresh
        out.append(walk_reward(graph, list(fresh)))
    return tuple(out)


@dataclass(frozen=True)
class CoupledResult:
    """A coupled solver's answer for one :class:`~eace_opt.coupled.instance.CoupledInstance`.

    ``uav_walk`` lists air node ids (``()`` when the UAV stays on the UGV), ``ugv_walk`` ground
    node ids (at least the release node); both follow their layer's edges. ``collect`` is
    ``Pair(ground, air)`` or None on fallback. Rewards count each distinct node once per layer;
    ``objective = uav_reward + ugv_reward``. Times are lengths divided by the average speeds.
    ``bound`` is an upper bound on the coupled optimum when the solver proves one (joint,
    exhaustive), else None.
    """

    uav_walk: tuple[Hashable, ...]
    ugv_walk: tuple[Hashable, ...]
    collect: Pair | None
    fallback: bool
    uav_reward: float
    ugv_reward: float
    objective: float
    uav_length_m: float
    ugv_length_m: float
    uav_time_s: float
    ugv_time_s: float
    status: Status
    coupling: str
    solver: str
    runtime_s: float
    bound: float | None = None
    stats: Mapping[str, Any] = field(default_factory=dict)
    uavs: int = 1
    uav_walks: tuple[tuple[Hashable, ...], ...] = ()
    takeoff_s: tuple[float, ...] = ()
    landing_s: tuple[float, ...] = ()
    uav_route_rewards: tuple[float, ...] = ()
    dwell_s: tuple[tuple[float, ...], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "uav_walks", tuple(tuple(w) for w in self.uav_walks))
        object.__setattr__(self, "dwell_s", tuple(tuple(float(x) for x in d) for d in self.dwell_s))
        for name in ("takeoff_s", "landing_s", "uav_route_rewards"):
            object.__setattr__(self, name, tuple(float(x) for x in getattr(self, name)))
        object.__setattr__(self, "uavs", int(self.uavs))
        object.__setattr__(self, "uav_walk", tuple(self.uav_walk))
        object.__setattr__(self, "ugv_walk", tuple(self.ugv_walk))
        if self.collect is not None:
            object.__setattr__(self, "collect", Pair(self.collect[0], self.collect[1]))
        object.__setattr__(self, "status", Status(self.status))
        for name in (
            "uav_reward",
            "ugv_reward",
            "objective",
            "uav_length_m",
            "ugv_length_m",
            "uav_time_s",
            "ugv_time_s",
            "runtime_s",
        ):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.bound is not None:
            object.__setattr__(self, "bound", float(self.bound))
        object.__setattr__(self, "stats", dict(self.stats))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_walks(
        cls,
        instance: CoupledInstance,
        uav_walk: Sequence[Hashable],
        ugv_walk: Sequence[Hashable],
        *,
        collect: Pair | tuple[Hashable, Hashable] | None,
        status: Status,
        coupling: str,
        solver: str,
        runtime_s: float,
        bound: float | None = None,
        stats: Mapping[str, Any] | None = None,
    ) -> CoupledResult:
        """Build a result from two walks, recounting rewards, lengths and times.

        ``collect is None`` marks the fallback; the UAV walk must then be empty. Raises
        ``KeyError`` when a walk step is not an edge of its layer (a solver bug).
        """
        uav_walk = tuple(uav_walk)
        ugv_walk = tuple(ugv_walk)
        fallback = collect is None
        uav_len = instance.path_length("uav", uav_walk)
        ugv_len = instance.path_length("ugv", ugv_walk)
        uav_rew = walk_reward(instance.uav_graph, uav_walk)
        ugv_rew = walk_reward(instance.ugv_graph, ugv_walk)
        objective = uav_rew + ugv_rew
        if bound is not None and bound < objective:
            bound = objective
        return cls(
            uav_walk=uav_walk,
            ugv_walk=ugv_walk,
            collect=None if collect is None else Pair(collect[0], collect[1]),
            fallback=fallback,
            uav_reward=uav_rew,
            ugv_reward=ugv_rew,
            objective=objective,
            uav_length_m=uav_len,
            ugv_length_m=ugv_len,
            uav_time_s=_time(uav_len, instance.v_uav),
            ugv_time_s=_time(ugv_len, instance.v_ugv),
            status=status,
            coupling=coupling,
            solver=solver,
            runtime_s=runtime_s,
            bound=bound,
            stats=dict(stats or {}),
        )

    @classmethod
    def from_team_walks(
        cls,
        instance: CoupledInstance,
        uav_walks: Sequence[Sequence[Hashable]],
        ugv_walk: Sequence[Hashable],
        *,
        takeoff_s: Sequence[float],
        landing_s: Sequence[float],
        dwell_s: Sequence[Sequence[float]] = (),
        collect: Pair | tuple[Hashable, Hashable] | None,
        status: Status,
        coupling: str,
        solver: str,
        runtime_s: float,
        bound: float | None = None,
        stats: Mapping[str, Any] | None = None,
    ) -> CoupledResult:
        """Build a result with one walk per UAV (``()``: stays on the UGV), recounting.

        ``collect is None`` marks the fallback (every walk empty). ``dwell_s[i][j]`` is the
        hover of UAV ``i`` at the ``j``-th node of its walk (default: none). Rewards count each
        distinct node once over all UAVs; ``uav_length_m`` is the sum of the walks' lengths.
        """
        walks = tuple(tuple(w) for w in uav_walks)
        if len(walks) != instance.uavs:
            raise ValueError(f"expected {instance.uavs} UAV walks, got {len(walks)}")
        base = cls.from_walks(
            instance,
            walks[0],
            ugv_walk,
            collect=collect,
            status=status,
            coupling=coupling,
            solver=solver,
            runtime_s=runtime_s,
            bound=None,
            stats=stats,
        )
        lengths = [instance.path_length("uav", w) for w in walks]
        union = [u for w in walks for u in w]
        uav_rew = walk_reward(instance.uav_graph, union)
        objective = uav_rew + base.ugv_reward
        if bound is not None and bound < objective:
            bound = objective
        return dataclasses.replace(
            base,
            uav_reward=uav_rew,
            objective=objective,
            uav_length_m=float(sum(lengths)),
            uav_time_s=max((_time(x, instance.v_uav) for x in lengths), default=0.0),
            bound=bound,
            uavs=instance.uavs,
            uav_walks=walks,
            takeoff_s=tuple(takeoff_s),
            landing_s=tuple(landing_s),
            uav_route_rewards=credited_rewards(instance.uav_graph, walks),
            dwell_s=tuple(tuple(d) for d in dwell_s) or tuple((0.0,) * len(w) for w in walks),
        )

    # ------------------------------------------------------------------ views
    @property
    def is_team(self) -> bool:
        """True for a result with several UAVs."""
        return self.uavs > 1

    @property
    def flying(self) -> tuple[int, ...]:
        """Indices of the UAVs that fly this tour (one UAV: ``(0,)`` unless fallback)."""
        if not self.is_team:
            return () if not self.uav_walk else (0,)
        return tuple(i for i, w in enumerate(self.uav_walks) if w)

    @property
    def gap(self) -> float | None:
        """Relative gap between ``bound`` and ``objective``; None without a bound."""
        return relative_gap(self.objective, self.bound)

    @property
    def tour_time_s(self) -> float:
        """Duration of the tour: the slower robot's travel time (charging excluded); with
        several UAVs the last landing (the UGV's arrival when no UAV flies)."""
        if not self.is_team:
            return max(self.uav_time_s, self.ugv_time_s)
        depart = max((self.takeoff_s[i] for i in self.flying), default=0.0)
        return max([depart + self.ugv_time_s, *(self.landing_s[i] for i in self.flying)])

    def summary(self) -> str:
        """A few human-readable lines describing the result."""
        collect = (
            "-"
            if self.collect is None
            else f"ground {self.collect.ground!r} / air {self.collect.air!r}"
        )
        lines = [
            f"coupling  {self.coupling} ({self.solver})",
            f"status    {self.status}{'  [fallback]' if self.fallback else ''}",
            f"objective {self.objective:g}  (uav {self.uav_reward:g} + ugv {self.ugv_reward:g})",
            f"bound     {'-' if self.bound is None else f'{self.bound:g}'}",
            f"collect   {collect}",
            f"uav       {self.uav_length_m:.6g} m, {self.uav_time_s:.4g} s, "
            f"walk {' '.join(map(str, self.uav_walk)) or '(stays on the UGV)'}",
            f"ugv       {self.ugv_length_m:.6g} m, {self.ugv_time_s:.4g} s, "
            f"walk {' '.join(map(str, self.ugv_walk))}",
            f"runtime   {self.runtime_s:.3f} s",
        ]
        if self.is_team:
            lines[5:6] = [
                f"uav {i}     up {self.takeoff_s[i]:.4g} s, down {self.landing_s[i]:.4g} s, "
                f"walk {' '.join(map(str, w))}"
                if w
                else f"uav {i}     (stays on the UGV)"
                for i, w in enumerate(self.uav_walks)
            ]
        return summary_text(lines, self.stats)

    def __str__(self) -> str:
        return self.summary()

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (the body of a coupled solution file)."""
        return {
            "kind": "coupled",
            "coupling": self.coupling,
            "solver": self.solver,
            "status": self.status.value,
            "fallback": self.fallback,
            "objective": self.objective,
            "bound": self.bound,
            "uav_reward": self.uav_reward,
            "ugv_reward": self.ugv_reward,
            "uav_length_m": self.uav_length_m,
            "ugv_length_m": self.ugv_length_m,
            "uav_time_s": self.uav_time_s,
            "ugv_time_s": self.ugv_time_s,
            "runtime_s": self.runtime_s,
            "collect": None
            if self.collect is None
            else {"ground": to_jsonable(self.collect.ground), "air": to_jsonable(self.collect.air)},
            "uav_walk": [to_jsonable(u) for u in self.uav_walk],
            "ugv_walk": [to_jsonable(u) for u in self.ugv_walk],
            "stats": {k: to_jsonable(v) for k, v in self.stats.items()},
        } | (
            {
                "uavs": self.uavs,
                "uav_walks": [[to_jsonable(u) for u in w] for w in self.uav_walks],
                "takeoff_s": list(self.takeoff_s),
                "landing_s": list(self.landing_s),
                "uav_route_rewards": list(self.uav_route_rewards),
                "dwell_s": [list(d) for d in self.dwell_s],
            }
            if self.is_team
            else {}
        )

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> CoupledResult:
        """Inverse of :meth:`to_dict`; ``KeyError``/``ValueError`` name a missing or bad field."""
        try:
            collect_d = d["collect"]
            collect = None if collect_d is None else Pair(collect_d["ground"], collect_d["air"])
            return cls(
                uav_walk=tuple(d["uav_walk"]),
                ugv_walk=tuple(d["ugv_walk"]),
                collect=collect,
                fallback=bool(d.get("fallback", collect is None)),
                uav_reward=d["uav_reward"],
                ugv_reward=d["ugv_reward"],
                objective=d["objective"],
                uav_length_m=d["uav_length_m"],
                ugv_length_m=d["ugv_length_m"],
                uav_time_s=d["uav_time_s"],
                ugv_time_s=d["ugv_time_s"],
                status=Status(d["status"]),
                coupling=str(d.get("coupling", "utility")),
                solver=str(d.get("solver", "")),
                runtime_s=d.get("runtime_s", 0.0),
                bound=d.get("bound"),
                stats=dict(d.get("stats") or {}),
                uavs=int(d.get("uavs", 1)),
                uav_walks=tuple(tuple(w) for w in d.get("uav_walks", ())),
                takeoff_s=tuple(d.get("takeoff_s", ())),
                landing_s=tuple(d.get("landing_s", ())),
                uav_route_rewards=tuple(d.get("uav_route_rewards", ())),
                dwell_s=tuple(tuple(x) for x in d.get("dwell_s", ())),
            )
        except KeyError as exc:
            raise KeyError(f"coupled solution is missing field {exc.args[0]!r}") from None


def _time(length_m: float, speed_mps: float) -> float:
    if length_m == 0.0:
        return 0.0
    return length_m / speed_mps if speed_mps > 0 else float("inf")
