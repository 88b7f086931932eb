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

    With several UAVs, ``uav_walks`` holds one walk per UAV (``()``: stays on the UGV),
    ``takeoff_s`` their take-off times and ``dwell_s`` their holds at each walk node (seconds
    from the tour start, :mod:`eace_opt.coupled.schedule`); ``uav_walk`` is the first walk.
    A one-UAV plan leaves them empty.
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
    uav_walks: tuple[tuple[Any, ...], ...] = ()
    takeoff_s: tuple[float, ...] = ()
    dwell_s: tuple[tuple[float, ...], ...] = ()
