"""What a per-tour planner may read of the mission: the narrow :class:`PlanningContext`.

Planners (:mod:`.planners`, :mod:`.baselines`) see the roadmap with fresh gains (and the gain
caches), the release pair, the configuration and the mission's generator, and nothing else;
they never move the robots. :class:`~eace_opt.exploration.mission.Mission` satisfies this protocol.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import Protocol

from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.gains import GainState
from eace_opt.pair import Pair
from eace_opt.roadmap.prm import DualLayerPRM

__all__ = ["PlanningContext"]


class PlanningContext(Protocol):
    """Read access to one mission's state, plus the two calls a planner needs."""

    @property
    def cfg(self) -> MissionConfig:
        """The mission configuration."""

    @property
    def prm(self) -> DualLayerPRM:
        """The dual-layer roadmap, with gains written as node rewards."""

    @property
    def gains(self) -> GainState:
        """The layers' gain caches (coverage sets with ``rewards="coverage"``)."""

    @property
    def ugv_node(self) -> Hashable | None:
        """Ground node of the release pair (None before the roadmap has one)."""

    @property
    def uav_node(self) -> Hashable | None:
        """Air node of the release pair (None when no air node is above the UGV)."""

    @property
    def depot(self) -> Pair | None:
        """The UAV-only ablation's static charger (None for the other methods)."""

    @property
    def world_name(self) -> str:
        """Name of the world, used to name saved instances."""

    @property
    def tour_index(self) -> int:
        """Index of the tour being planned."""

    def next_seed(self) -> int:
        """A fresh solver seed drawn from the mission's generator."""

    def candidates(self) -> tuple[Hashable, ...]:
        """GetCandidates: the release candidates (air nodes) of this tour."""

    def refresh_ground_gains(self) -> None:
        """Bring the ground layer's gains up to date (TERRA's fallback reads them)."""
