"""Voxel occupancy mapping, simulated sensors, information gain and heuristic frontiers.

Only the occupancy map is imported eagerly; sensors need Open3D (optional extra), so they,
the gain model and the frontier detector are imported from their modules.
"""

from eace_opt.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "OccupancyMap"]
