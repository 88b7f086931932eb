"""Gaze control of the UAV camera between roadmap nodes (``MissionConfig(uav_gaze="gain")``).

The paper's UAV looks along its direction of travel between nodes (``"heading"``, the
default). A quadrotor can yaw independently of its path, so with ``"gain"`` each reading
turns the camera to the yaw bin that sees the most unknown voxels in the map as it is at that
moment (the map the previous readings updated, not the map the tour was planned on): between
nodes limited to the yaw the UAV can turn since its previous reading at ``yaw_rate_dps``, at
a node freely (the paper's timing already lets the UAV turn to a node's best yaw there).
A tour that follows one in which the UGV stayed put (and the first tour) keeps the heading:
looking along the flight maps the floor ahead, which the UGV's roadmap edges need (with
side views only, a UGV boxed in by unknown floor never moves again). The choice runs on
board during the flight; its CPU time is charged to the mission's
computation clock like planning.
"""

from __future__ import annotations

import math

import numpy as np

from eace_opt.mapping.gain import GainModel
from eace_opt.mapping.occupancy import OccupancyMap

__all__ = ["GAZES", "choose_yaw", "turn_limit"]

GAZES = ("heading", "gain")
"""Camera yaw between nodes: along the direction of travel (the paper's), or by gain."""


def turn_limit(dt_s: float, yaw_rate_dps: float) -> float:
    """The largest yaw change (radians) in ``dt_s`` seconds at ``yaw_rate_dps``."""
    return min(math.pi, math.radians(yaw_rate_dps) * max(dt_s, 0.0))


def _angle(a: float, b: float) -> float:
    """Absolute angular difference in [0, π]."""
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def choose_yaw(
    model: GainModel,
    occ: OccupancyMap,
    position: tuple[float, float, float],
    previous_yaw: float,
    max_turn: float,
    heading: float,
) -> float:
    """The yaw bin within ``max_turn`` of ``previous_yaw`` that sees the most unknown voxels.

    Ties keep the yaw closest to ``heading``. When no reachable bin sees anything new, the
    UAV turns (at most ``max_turn``) towards the best bin, or back to ``heading`` when no
    bin sees anything.
    """
    gains = model.uav_gain_bins(occ, np.asarray([position], dtype=float))[0]
    yaws = model.yaws
    reach = [b for b, y in enumerate(yaws) if _angle(float(y), previous_yaw) <= max_turn + 1e-9]
    top = max((gains[b] for b in reach), default=0.0)
    if top <= 0:
        target = heading if gains.max() <= 0 else float(yaws[int(np.argmax(gains))])
        return _towards(previous_yaw, target, max_turn)
    tied = [b for b in reach if gains[b] == top]
    return float(min((yaws[b] for b in tied), key=lambda y: _angle(float(y), heading)))


def _towards(yaw: float, target: float, max_turn: float) -> float:
    """``target`` when it is within ``max_turn`` of ``yaw``, else ``max_turn`` towards it."""
    if _angle(target, yaw) <= max_turn + 1e-9:
        return target
    delta = (target - yaw + math.pi) % (2 * math.pi) - math.pi
    return yaw + math.copysign(max_turn, delta)
