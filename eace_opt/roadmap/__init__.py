"""Dual-layer (air / ground) probabilistic roadmap of the exploration pipeline (§III-A)."""

from eace_opt.roadmap.geometry import RobotGeometry as RobotGeometry
from eace_opt.roadmap.params import PRMParams as PRMParams
from eace_opt.roadmap.prm import DualLayerPRM as DualLayerPRM
from eace_opt.roadmap.prm import PRMStats as PRMStats

__all__ = ["DualLayerPRM", "PRMParams", "PRMStats", "RobotGeometry"]
