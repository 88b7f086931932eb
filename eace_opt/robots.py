"""Robot and mission parameters (paper Table I), shared by mapping, roadmap and exploration.

Geometry the paper leaves open is fixed here and documented: the UAV flies between
``min_flight_z_m`` and ``max_flight_z_m`` with a box body of half-extent ``body_half_m``; the
UGV is a box footprint of half-extent ``footprint_half_m`` and ``height_m`` tall, its LiDAR
at ``sensor_z_m`` above the floor. A tunnel lower than ``min_flight_z_m + body_half_m`` is
closed to the UAV; anything above ``UGVParams.max_reach_z_m`` is out of the UGV's reach.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["MissionParams", "UAVParams", "UGVParams"]


@dataclass(frozen=True)
class UAVParams:
    """UAV: RGB-D camera, flight-time limit, average speed."""

    max_flight_time_s: float = 120.0
    speed_mps: float = 0.25
    sensor_range_m: float = 2.0
    hfov_deg: float = 90.0
    vfov_deg: float = 90.0
    min_flight_z_m: float = 1.0
    max_flight_z_m: float = 3.4
    body_half_m: float = 0.2
    num_yaw_bins: int = 16

    def __post_init__(self) -> None:
        if self.max_flight_time_s <= 0 or self.speed_mps <= 0:
            raise ValueError("max_flight_time_s and speed_mps must be > 0")
        if not 0 <= self.min_flight_z_m < self.max_flight_z_m:
            raise ValueError("need 0 <= min_flight_z_m < max_flight_z_m")

    @property
    def budget_m(self) -> float:
        """Distance budget τ̄·v_uav."""
        return self.max_flight_time_s * self.speed_mps


@dataclass(frozen=True)
class UGVParams:
    """UGV: 3-D LiDAR, footprint, average speed."""

    speed_mps: float = 0.17
    sensor_range_m: float = 5.0
    vfov_deg: float = 30.0
    sensor_z_m: float = 0.4
    footprint_half_m: float = 0.3
    height_m: float = 0.5
    max_reach_z_m: float = 0.6

    def __post_init__(self) -> None:
        if self.speed_mps <= 0:
            raise ValueError("speed_mps must be > 0")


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
