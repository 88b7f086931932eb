"""Voxel occupancy mapping, simulated sensors, information gain and heuristic frontiers."""

from eace_opt.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "OccupancyMap"]
