"""The coupled UAV/UGV orienteering instance of one exploration tour (paper §III-C).

The UAV layer and the UGV layer are roadmap graphs (node attributes ``pos`` (x, y, z) in
metres and ``reward``; edge attribute ``length`` in metres). ``projection`` maps an air node
to its ground projection π (the rendezvous edges). ``release`` is the pair
``(v_rel, v'_rel)``: the ground node and the air node where the tour starts, with
``π(v'_rel) = v_rel``. The budgets are derived, never stored: ``τ̄·v_uav`` and ``τ̄·v_ugv``.

**Several UAVs** (``uavs`` = k > 1, one UGV): every UAV takes off at the release pair and
lands at the collect pair, each within τ̄; their paths are a team orienteering problem on the
UAV layer over one reward set. They take off one after another, ``takeoff_interval_s`` apart,
while the UGV waits at v_rel; the UGV's budget is therefore ``(τ̄ - (k-1)·Δ)·v_ugv``. Any two
airborne UAVs must stay ``separation_m`` apart (body size plus margin). ``charging`` names the
charging model between tours: ``"sequential"`` (one pad, k·τ_c) or ``"parallel"`` (k pads,
τ_c). At k = 1 none of these fields changes anything.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import networkx as nx

from eace_opt.errors import InvalidInstanceError
from eace_opt.instance import OPInstance
from eace_opt.pair import Pair
from eace_opt.robots import MissionParams, UAVParams, UGVParams

TABLE_I_UAV, TABLE_I_UGV, TABLE_I_MISSION = UAVParams(), UGVParams(), MissionParams()

__all__ = [
    "CHARGING",
    "SEPARATION_MARGIN_M",
    "TAKEOFF_INTERVAL_S",
    "TEAM_PARAMS",
    "CoupledInstance",
]

CHARGING = ("sequential", "parallel")
"""Charging models of a team: one pad charging the UAVs one after another, or one pad each."""

SEPARATION_MARGIN_M = 0.2
"""Margin (m) added to the body size (twice ``body_half_m``) for the default separation."""

TAKEOFF_INTERVAL_S = 3.0
"""Default time (s) between two take-offs: at 0.25 m/s the first UAV is 0.75 m away when the
next one leaves, more than the default separation of 0.6 m."""

TEAM_PARAMS = ("charging", "separation_m", "takeoff_interval_s")
"""The team fields besides ``uavs`` (written to files only when ``uavs > 1``)."""

LENGTH = "length"
REWARD = "reward"


@dataclass(frozen=True, eq=False)
class CoupledInstance:
    """Two roadmap layers, their rendezvous edges, the release pair and the robot limits.

    Parameters
    ----------
    uav_graph, ugv_graph
        Undirected graphs with node attributes ``pos`` and ``reward`` and edge attribute
        ``length``. Node ids of the two layers are independent.
    projection
        Air node -> ground node for every rendezvous edge.
    release
        ``(v_rel, v'_rel)``: ground node and air node of the release; ``π(v'_rel) = v_rel``.
        Any pair is accepted and stored as a :class:`~eace_opt.pair.Pair`.
    candidates
        Air nodes considered as collect points; default: every air node with a positive
        reward that has a projection.
    max_flight_time_s, v_uav, v_ugv, lambda_, charge_time_s
        τ̄ (s), average speeds (m/s), the utility weight λ (1/m) and τ_c (s), Table I defaults.
    uavs
        Number k of UAVs carried by the UGV (default 1: the paper's problem).
    charging
        ``"sequential"`` (one pad: k·τ_c between tours) or ``"parallel"`` (k pads: τ_c).
    separation_m
        Least distance (m) between two airborne UAVs: the body size (2·``body_half_m``) plus
        :data:`SEPARATION_MARGIN_M`.
    takeoff_interval_s
        Δ (s) between consecutive take-offs; the UGV leaves v_rel after the last one.
    """

    uav_graph: nx.Graph
    ugv_graph: nx.Graph
    projection: Mapping[Hashable, Hashable]
    release: tuple[Hashable, Hashable]
    candidates: tuple[Hashable, ...] | None = None
    max_flight_time_s: float = TABLE_I_UAV.max_flight_time_s
    v_uav: float = TABLE_I_UAV.speed_mps
    v_ugv: float = TABLE_I_UGV.speed_mps
    lambda_: float = TABLE_I_MISSION.lambda_
    charge_time_s: float = TABLE_I_MISSION.charge_time_s
    name: str = "coupled"
    metadata: Mapping[str, Any] = field(default_factory=dict)
    uavs: int = 1
    charging: str = "sequential"
    separation_m: float = 2 * TABLE_I_UAV.body_half_m + SEPARATION_MARGIN_M
    takeoff_interval_s: float = TAKEOFF_INTERVAL_S

    def __post_init__(self) -> None:
        for label, g in (("uav_graph", self.uav_graph), ("ugv_graph", self.ugv_graph)):
            if not isinstance(g, nx.Graph) or g.is_directed():
                raise InvalidInstanceError("must be an undirected networkx Graph", field=label)
            for u, d in g.nodes(data=True):
                r = d.get(REWARD, 0.0)
                if not isinstance(r, int | float) or not math.isfinite(r) or r < 0:
                    raise InvalidInstanceError(
                        f"node {u!r} has reward {r!r}; rewards must be finite and >= 0",
                        field=f"{label}.nodes.reward",
                    )
            for u, v, d in g.edges(data=True):
                w = d.get(LENGTH)
                if not isinstance(w, int | float) or not math.isfinite(w) or w < 0:
                    raise InvalidInstanceError(
                        f"edge ({u!r}, {v!r}) has length {w!r}; lengths must be finite and >= 0",
                        field=f"{label}.edges.length",
                    )
        proj = dict(self.projection)
        for a, g in proj.items():
            if a not in self.uav_graph:
                raise InvalidInstanceError(
                    f"air node {a!r} is not in the UAV layer", field="projection"
                )
            if g not in self.ugv_graph:
                raise InvalidInstanceError(
                    f"ground node {g!r} (projection of {a!r}) is not in the UGV layer",
                    field="projection",
                )
        if len(self.release) != 2:
            raise InvalidInstanceError("expected (ground node, air node)", field="release")
        v_rel, va_rel = self.release
        if v_rel not in self.ugv_graph:
            raise InvalidInstanceError(
                f"ground node {v_rel!r} is not in the UGV layer", field="release"
            )
        if va_rel not in self.uav_graph:
            raise InvalidInstanceError(
                f"air node {va_rel!r} is not in the UAV layer", field="release"
            )
        if proj.get(va_rel) != v_rel:
            raise InvalidInstanceError(
                f"air node {va_rel!r} does not project to ground node {v_rel!r}", field="release"
            )
        k = self.uavs
        if isinstance(k, bool) or not isinstance(k, int) or k < 1:
            raise InvalidInstanceError(f"must be an integer >= 1, got {k!r}", field="uavs")
        if self.charging not in CHARGING:
            raise InvalidInstanceError(
                f"{self.charging!r} is not one of {', '.join(CHARGING)}", field="charging"
            )
        for label in (
            "max_flight_time_s",
            "v_uav",
            "v_ugv",
            "lambda_",
            "charge_time_s",
            "separation_m",
            "takeoff_interval_s",
        ):
            x = getattr(self, label)
            if not isinstance(x, int | float) or not math.isfinite(x) or x < 0:
                raise InvalidInstanceError(f"{x!r} must be a finite number >= 0", field=label)
        if self.candidates is None:
            cands = tuple(a for a in self.uav_graph.nodes if a in proj and self.uav_reward(a) > 0)
        else:
            cands = tuple(self.candidates)
            for a in cands:
                if a not in proj:
                    raise InvalidInstanceError(
                        f"candidate {a!r} has no ground projection", field="candidates"
                    )
        object.__setattr__(self, "projection", proj)
        object.__setattr__(self, "release", Pair(v_rel, va_rel))
        object.__setattr__(self, "candidates", cands)
        object.__setattr__(self, "metadata", dict(self.metadata))

    # ------------------------------------------------------------------ derived data
    @property
    def uav_budget_m(self) -> float:
        """UAV distance budget τ̄·v_uav (m)."""
        return float(self.max_flight_time_s * self.v_uav)

    @property
    def ugv_budget_m(self) -> float:
        """UGV distance budget τ̄·v_ugv (m), the rendezvous window; with k UAVs the take-off
        window is reserved: ``(τ̄ - (k-1)·Δ)·v_ugv`` (never below 0)."""
        if self.uavs == 1:
            return float(self.max_flight_time_s * self.v_ugv)
        window = max(self.max_flight_time_s - self.takeoff_window_s, 0.0)
        return float(window * self.v_ugv)

    @property
    def is_team(self) -> bool:
        """True with several UAVs."""
        return self.uavs > 1

    @property
    def takeoff_window_s(self) -> float:
        """Time (s) the UGV waits at v_rel for the take-offs, ``(k-1)·Δ``."""
        return float((self.uavs - 1) * self.takeoff_interval_s)

    @property
    def charge_cycle_s(self) -> float:
        """Time (s) between landing and the next release: τ_c per UAV on one pad, or τ_c."""
        factor = self.uavs if self.charging == "sequential" else 1
        return float(factor * self.charge_time_s)

    def uav_reward(self, node: Hashable) -> float:
        """S^uav of an air node."""
        return float(self.uav_graph.nodes[node].get(REWARD, 0.0))

    def ugv_reward(self, node: Hashable) -> float:
        """S^ugv of a ground node."""
        return float(self.ugv_graph.nodes[node].get(REWARD, 0.0))

    @property
    def release_pair(self) -> Pair:
        """The release pair as ``Pair(ground, air)``."""
        return Pair(*self.release)

    def uav_op(self, collect_air: Hashable) -> OPInstance:
        """The UAV-OP: v'_rel -> ``collect_air`` on the UAV layer, budget τ̄·v_uav."""
        return self._layer_op("uav", collect_air)

    def ugv_op(self, collect_ground: Hashable) -> OPInstance:
        """The UGV-OP: v_rel -> ``collect_ground`` on the UGV layer, budget τ̄·v_ugv."""
        return self._layer_op("ugv", collect_ground)

    def _layer_op(self, layer: str, end: Hashable) -> OPInstance:
        """The OP of ``layer`` from its release node to ``end`` within the layer's budget."""
        uav = layer == "uav"
        return OPInstance.from_roadmap(
            self.uav_graph if uav else self.ugv_graph,
            REWARD,
            start=self.release[1] if uav else self.release[0],
            end=end,
            budget=self.uav_budget_m if uav else self.ugv_budget_m,
            weight=LENGTH,
            name=f"{self.name}-{layer}",
        )

    def path_length(self, layer: str, walk: Sequence[Hashable]) -> float:
        """Length of a walk on ``layer`` ("uav" or "ugv"); ``KeyError`` on a missing edge."""
        g = self.uav_graph if layer == "uav" else self.ugv_graph
        return float(sum(g.edges[u, v][LENGTH] for u, v in itertools.pairwise(walk)))

    def replace(self, **changes: Any) -> CoupledInstance:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def __repr__(self) -> str:
        return (
            f"CoupledInstance(name={self.name!r}, uav={self.uav_graph.number_of_nodes()} nodes, "
            f"ugv={self.ugv_graph.number_of_nodes()} nodes, rendezvous={len(self.projection)}, "
            f"budgets={self.uav_budget_m:g}/{self.ugv_budget_m:g} m"
            f"{f', uavs={self.uavs}' if self.is_team else ''})"
        )
