"""Robot and mission parameters (paper Table I), shared by mapping, roadmap and exploration.

Geometry the paper leaves open is fixed here and documented: the UAV flies between
``min_flight_z_m`` and ``max_flight_z_m`` with a box body of half-extent ``body_half_m``; the
UGV is a box footprint of half-extent ``footprint_half_m`` and ``height_m`` tall, its LiDAR
at ``sensor_z_m`` above the floor. A tunnel lower than ``min_flight_z_m + body_half_m`` is
closed to the UAV; anything above ``UGVParams.max_reach_z_m`` is out of the UGV's reach.

A :class:`Scenario` bundles the three parameter sets of one experiment: :data:`SIMULATION`
(Table I, the simulated Env 1-3) and :data:`LAB` (the paper's hardware experiment: a
Crazyflie with a multi-ranger deck used as a planar LiDAR, a TurtleBot 4 with an RPLIDAR A1,
τ̄ = 45 s, budgets 3.6 m / 3.3 m, τ_c = 15 s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["LAB", "SCENARIOS", "SIMULATION", "MissionParams", "Scenario", "UAVParams", "UGVParams"]

UAV_SENSORS = ("camera", "planar")
"""The UAV's sensor: Table I's RGB-D camera, or a 360° planar range scanner (multi-ranger)."""


def _check_slab(slab: tuple[float, float]) -> None:
    if len(slab) != 2 or not all(math.isfinite(v) and v >= 0 for v in slab):
        raise ValueError(f"slab_m must be two finite distances >= 0, got {slab!r}")


@dataclass(frozen=True)
class UAVParams:
    """UAV: RGB-D camera (or a planar scanner, ``sensor="planar"``), flight-time limit, speed.

    With ``sensor="planar"`` the UAV scans ``planar_rays`` horizontal rays over 360° at its
    own height up to ``sensor_range_m``; the FOV fields are then unused. ``slab_m`` =
    ``(below, above)``: the layers each ray marks in a 2.5-D map (see :class:`Scenario`).
    """

    max_flight_time_s: float = 120.0
    speed_mps: float = 0.25
    sensor_range_m: float = 2.0
    hfov_deg: float = 90.0
    vfov_deg: float = 90.0
    min_flight_z_m: float = 1.0
    max_flight_z_m: float = 3.4
    body_half_m: float = 0.2
    num_yaw_bins: int = 16
    sensor: str = "camera"
    planar_rays: int = 360
    slab_m: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if self.max_flight_time_s <= 0 or self.speed_mps <= 0:
            raise ValueError("max_flight_time_s and speed_mps must be > 0")
        _check_slab(self.slab_m)
        if not 0 <= self.min_flight_z_m < self.max_flight_z_m:
            raise ValueError("need 0 <= min_flight_z_m < max_flight_z_m")
        if self.sensor not in UAV_SENSORS:
            raise ValueError(f"sensor must be one of {', '.join(UAV_SENSORS)}, got {self.sensor!r}")
        if self.planar_rays < 1:
            raise ValueError("planar_rays must be >= 1")

    @property
    def budget_m(self) -> float:
        """Distance budget τ̄·v_uav."""
        return self.max_flight_time_s * self.speed_mps


@dataclass(frozen=True)
class UGVParams:
    """UGV: spinning LiDAR (``lidar_channels`` rings over ``vfov_deg``; one ring at 0° is a
    planar scanner), footprint, average speed; ``slab_m`` as for :class:`UAVParams`.

    ``max_step_m`` and ``max_slope_deg`` bound the floor it drives on (the traversability map
    of :mod:`eace_opt.exploration.traversability`): a floor more than ``max_step_m`` off
    ``z = 0``, or steeper, is not driven (a wheeled base of the Table I size).
    """

    speed_mps: float = 0.17
    sensor_range_m: float = 5.0
    vfov_deg: float = 30.0
    sensor_z_m: float = 0.4
    footprint_half_m: float = 0.3
    height_m: float = 0.5
    max_reach_z_m: float = 0.6
    lidar_channels: int = 32
    lidar_azimuths: int = 360
    slab_m: tuple[float, float] = (0.0, 0.0)
    max_step_m: float = 0.05
    max_slope_deg: float = 20.0

    def __post_init__(self) -> None:
        if self.speed_mps <= 0:
            raise ValueError("speed_mps must be > 0")
        _check_slab(self.slab_m)
        if not (self.max_step_m >= 0 and 0 <= self.max_slope_deg < 90):
            raise ValueError("max_step_m must be >= 0 and max_slope_deg in [0, 90)")
        if self.lidar_channels < 1 or self.lidar_azimuths < 1:
            raise ValueError("lidar_channels and lidar_azimuths must be >= 1")

    @property
    def top_seen_z_m(self) -> float:
        """Highest point the LiDAR sees, ``sensor_z + range · tan(vfov / 2)`` (Table I: 1.74 m)."""
        return self.sensor_z_m + self.sensor_range_m * math.tan(math.radians(self.vfov_deg / 2))

    def budget_m(self, time_s: float) -> float:
        """Distance the UGV covers in ``time_s`` (its OP budget for ``time_s = τ̄``)."""
        return time_s * self.speed_mps


@dataclass(frozen=True)
class MissionParams:
    """Mission-level parameters of Table I and the stop criterion of §IV."""

    resolution_m: float = 0.1
    charge_time_s: float = 5.0
    lambda_: float = 0.001
    d_min_m: float = 1.2
    d_max_m: float = 3.0
    max_failures_uav: int = 100
    max_failures_ugv: int = 100
    target_explored: float = 0.95
    max_mission_time_s: float = 1800.0


@dataclass(frozen=True)
class Scenario:
    """The robot and mission parameters of one experiment, under a name."""

    name: str
    uav: UAVParams = field(default_factory=UAVParams)
    ugv: UGVParams = field(default_factory=UGVParams)
    mission: MissionParams = field(default_factory=MissionParams)

    @property
    def budgets_m(self) -> tuple[float, float]:
        """``(UAV, UGV)`` distance budgets ``τ̄ · v``."""
        return self.uav.budget_m, self.ugv.budget_m(self.uav.max_flight_time_s)


SIMULATION = Scenario("simulation")
"""Table I: the simulated environments 1-3."""

LAB = Scenario(
    "lab",
    uav=UAVParams(
        max_flight_time_s=45.0,
        speed_mps=0.08,
        sensor="planar",
        sensor_range_m=4.0,
        min_flight_z_m=1.01,
        max_flight_z_m=1.09,
        body_half_m=0.1,
        num_yaw_bins=1,
        slab_m=(0.4, 0.1),
    ),
    ugv=UGVParams(
        speed_mps=3.3 / 45.0,
        sensor_range_m=6.0,
        vfov_deg=0.0,
        sensor_z_m=0.25,
        footprint_half_m=0.2,
        height_m=0.3,
        max_reach_z_m=0.3,
        lidar_channels=1,
        slab_m=(0.2, 0.3),
    ),
    mission=MissionParams(charge_time_s=15.0, d_min_m=0.5, d_max_m=1.5),
)
"""The paper's hardware experiment (§V): τ̄ = 45 s, v_uav = 0.08 m/s, v_ugv = 3.3 m / 45 s,
τ_c = 15 s, both robots with planar range sensors. Ranges: multi-ranger 4 m, RPLIDAR A1 6 m.
The roadmap spacing (0.5-1.5 m) is ours, scaled to the 6 m room and the 3.6 m budget (the
paper does not state it).

The map is 2.5-D, two slabs of voxel layers: the UGV's RPLIDAR scans at 0.25 m and each of
its rays marks the column 0.0-0.6 m along its path (free, or occupied where it hits); the
UAV flies in one voxel layer (centre 1.01-1.09 m) and each multi-ranger ray marks 0.6-1.2 m.
A slab is taken as uniform in height, as a 2.5-D occupancy map does: an obstacle hit at the
scan plane fills the slab's column, free space at the plane frees it. The lab world is built
so that this never frees an occupied voxel (every obstacle that meets a slab spans its scan
plane). The floor is not mapped. Take-off and landing cross both slabs (0.3-1.2 m)."""

SCENARIOS: dict[str, Scenario] = {s.name: s for s in (SIMULATION, LAB)}
"""Scenario name -> parameters."""
