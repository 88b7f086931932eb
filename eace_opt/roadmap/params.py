"""Tunables of the dual-layer PRM that Table I leaves open.

Table I fixes ``d_min``, ``d_max`` and the failure limits ``N_max`` (they live in
:class:`~eace_opt.robots.MissionParams`); the values here follow the incremental PRM of
Xu et al. that Algorithm 1 extends (k = 15 neighbours, a ±5 m local box) and bound the
rejection loops that the reference code leaves unbounded.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PRMParams"]


@dataclass(frozen=True)
class PRMParams:
    """Sampling and connection parameters of :class:`~eace_opt.roadmap.prm.DualLayerPRM`.

    Parameters
    ----------
    k_frontier
        Neighbours extended towards a frontier target per pick (Algorithm 1, line 5).
    k_connect
        Neighbours tried when connecting a node (lines 16 and 35).
    max_frontier_picks
        Bound on frontier picks per layer and update; Algorithm 1 counts only spacing
        failures, so without this bound a frontier surrounded by unknown space never ends.
    frontier_batch
        Frontier picks validated together in one vectorised map query.
    local_half_xy_m, local_half_z_m
        Half-size of the local sampling box around a robot (line 14 / 33).
    max_failures_local, max_failures_global
        Spacing failures that end the local / global stage; ``None`` uses ``N_max`` of
        the layer.
    max_region_draws
        Bound on uniform draws per local or global stage (valid or not).
    batch_size
        Uniform draws validated together in one vectorised map query.
    projection_radius_m, projection_step_m
        π searches ground positions in rings of this step up to this horizontal distance
        from the point below an air node; the nearest valid one wins.
    merge_radius_m
        A projection this close to an existing ground node reuses that node (so stacked air
        nodes share one ground node).
    """

    k_frontier: int = 15
    k_connect: int = 15
    max_frontier_picks: int = 200
    frontier_batch: int = 8
    local_half_xy_m: float = 5.0
    local_half_z_m: float = 2.0
    max_failures_local: int | None = None
    max_failures_global: int | None = None
    max_region_draws: int = 4000
    batch_size: int = 128
    projection_radius_m: float = 0.6
    projection_step_m: float = 0.2
    merge_radius_m: float = 0.3

    def __post_init__(self) -> None:
        names = (
            "k_frontier",
            "k_connect",
            "max_frontier_picks",
            "frontier_batch",
            "max_region_draws",
        )
        for name in names:
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {self.batch_size}")
        for name in ("local_half_xy_m", "local_half_z_m", "projection_step_m"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("projection_radius_m", "merge_radius_m"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("max_failures_local", "max_failures_global"):
            v = getattr(self, name)
            if v is not None and v < 1:
                raise ValueError(f"{name} must be >= 1 or None, got {v}")
