"""What a planner hands to execution: one :class:`TourPlan`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from eace_opt.pair import Pair

__all__ = ["TourPlan"]


@dataclass
class TourPlan:
    """A planned tour.

    ``kind`` is ``coupled`` (Algorithm 2 chose a collect pair), ``fallback`` (Algorithm 2's
    fallback: UAV stays on the UGV), ``reposition`` (UGV drives to a node with an aerial
    projection), ``terra`` (drive, then closed UAV tour), ``uav-only`` (closed tour from the
    static charger) or ``idle``. ``sequential`` tours run the UGV walk first, then the UAV
    walk (TERRA); otherwise both start together. ``uav_depot`` is the pair a closed baseline
    tour must start and end at: its air node, and the ground node below it (None when the
    charger has no ground node on the roadmap).
    """

    kind: str
    uav_walk: tuple[Any, ...] = ()
    ugv_walk: tuple[Any, ...] = ()
    sequential: bool = False
    release: Pair | None = None
    collect: Pair | None = None
    uav_depot: Pair | None = None
    instance: Any = None
    result: Any = None
    planned_uav_gain: float = 0.0
    planned_ugv_gain: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)
