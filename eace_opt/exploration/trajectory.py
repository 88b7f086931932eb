"""The trajectory log: what the robots physically did, written by the execution model.

A :class:`TourLog` holds, for one tour (or the initial scan), timestamped poses of each
robot sampled along the executed motion, in mission time (seconds since the mission start):

- the UGV track: its sensor-head position (roadmap ground-node convention) every
  ``spacing`` metres along each driven edge, and at every node; a UGV that waits logs a
  second sample at the same place later;
- the UAV track, each sample with a mode: ``docked`` (riding on the carrier, at landing
  height), ``column`` (the vertical climb between the carrier and the first air pose, or
  back: instantaneous in the paper's cost model, logged for the collision check) or ``air``
  (flying or hovering);
- take-off and landing events with their time and the UAV's airborne pose at that moment;
- the carrier: ``ugv`` (the UAV takes off from and lands on the UGV) or ``charger`` (the
  UAV-only ablation's static pad, with its position);
- with several UAVs, the other UAVs' tracks (``extra_uavs``, same modes; written only when
  there are any, so a one-UAV log is unchanged).

The log is plain data (JSON through :meth:`TourLog.to_dict` / :meth:`TourLog.from_dict`);
:mod:`eace_opt.exploration.invariants` checks it against the ground truth without looking
at any planner data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MODES", "Event", "TourLog", "Track", "sample_segment"]

MODES = ("docked", "column", "air", "ground")
"""Pose modes: UAV ``docked``/``column``/``air``; every UGV sample is ``ground``."""


@dataclass
class Track:
    """Timestamped poses of one robot: ``t`` (n,), ``xyz`` (n, 3), ``mode`` (n,)."""

    t: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    xyz: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    mode: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=np.float64).reshape(-1)
        self.xyz = np.asarray(self.xyz, dtype=np.float64).reshape(-1, 3)
        self.mode = [str(m) for m in self.mode]
        if not (len(self.t) == len(self.xyz) == len(self.mode)):
            raise ValueError("a track needs as many times, poses and modes")

    def __len__(self) -> int:
        return len(self.t)

    @classmethod
    def of(cls, samples: Sequence[tuple[float, Sequence[float], str]]) -> Track:
        """A track from ``(t, (x, y, z), mode)`` samples."""
        if not samples:
            return cls()
        return cls(
            np.array([s[0] for s in samples]),
            np.array([s[1] for s in samples], dtype=float),
            [s[2] for s in samples],
        )

    def position_at(self, t_s: float) -> NDArray[np.float64]:
        """Pose at time ``t_s``: linear between samples, held before the first / after the
        last; at a time logged several times (a column) the last sample at that time."""
        if len(self.t) == 0:
            raise ValueError("empty track")
        i = int(np.searchsorted(self.t, t_s, side="right"))
        if i == 0:
            return self.xyz[0].copy()
        if i >= len(self.t):
            return self.xyz[-1].copy()
        t0, t1 = self.t[i - 1], self.t[i]
        f = 0.0 if t1 <= t0 else (t_s - t0) / (t1 - t0)
        return self.xyz[i - 1] + f * (self.xyz[i] - self.xyz[i - 1])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (times exact, positions to 0.1 mm)."""
        return {
            "t": [float(v) for v in self.t],
            "xyz": [[round(float(c), 4) for c in p] for p in self.xyz],
            "mode": list(self.mode),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Track:
        """Inverse of :meth:`to_dict`."""
        return cls(np.array(d["t"], float), np.array(d["xyz"], float), list(d["mode"]))


@dataclass(frozen=True)
class Event:
    """A take-off or landing at time ``t_s``; ``uav_xyz`` is the UAV's airborne pose then
    (the top of the column), which must lie above the carrier's pose at that time."""

    kind: str
    t_s: float
    uav_xyz: tuple[float, float, float]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"kind": self.kind, "t_s": self.t_s, "uav_xyz": list(self.uav_xyz)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Event:
        """Inverse of :meth:`to_dict`."""
        x, y, z = (float(v) for v in d["uav_xyz"])
        return cls(str(d["kind"]), float(d["t_s"]), (x, y, z))


@dataclass
class TourLog:
    """The executed motion of one tour (``index`` -1 is the initial scan)."""

    index: int
    start_s: float
    end_s: float
    uav: Track
    ugv: Track | None
    events: list[Event] = field(default_factory=list)
    carrier: str = "ugv"
    charger_xyz: tuple[float, float, float] | None = None
    truncated: bool = False
    extra_uavs: list[Track] = field(default_factory=list)

    @property
    def uav_tracks(self) -> list[Track]:
        """Every UAV's track, the first one's first."""
        return [self.uav, *self.extra_uavs]

    def carrier_at(self, t_s: float) -> NDArray[np.float64]:
        """Position of the carrier (the UGV's logged pose, or the charger) at ``t_s``."""
        if self.carrier == "charger":
            if self.charger_xyz is None:
                raise ValueError("a charger log needs charger_xyz")
            return np.asarray(self.charger_xyz, dtype=np.float64)
        if self.ugv is None or len(self.ugv) == 0:
            raise ValueError("a UGV-carried log needs a UGV track")
        return self.ugv.position_at(t_s)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "index": self.index,
            "start_s": self.start_s,
            "end_s": self.end_s,
            "uav": self.uav.to_dict(),
            "ugv": None if self.ugv is None else self.ugv.to_dict(),
            "events": [e.to_dict() for e in self.events],
            "carrier": self.carrier,
            "charger_xyz": None if self.charger_xyz is None else list(self.charger_xyz),
            "truncated": self.truncated,
        } | ({"extra_uavs": [t.to_dict() for t in self.extra_uavs]} if self.extra_uavs else {})

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TourLog:
        """Inverse of :meth:`to_dict`."""
        charger = d.get("charger_xyz")
        return cls(
            index=int(d["index"]),
            start_s=float(d["start_s"]),
            end_s=float(d["end_s"]),
            uav=Track.from_dict(d["uav"]),
            ugv=None if d.get("ugv") is None else Track.from_dict(d["ugv"]),
            events=[Event.from_dict(e) for e in d.get("events", [])],
            carrier=str(d.get("carrier", "ugv")),
            charger_xyz=None if charger is None else tuple(float(v) for v in charger),  # type: ignore[arg-type]
            truncated=bool(d.get("truncated", False)),
            extra_uavs=[Track.from_dict(t) for t in d.get("extra_uavs", [])],
        )


def sample_segment(
    a: ArrayLike, b: ArrayLike, t_a: float, t_b: float, spacing_m: float
) -> list[tuple[float, tuple[float, float, float]]]:
    """Poses from ``a`` (excluded) to ``b`` (included), at most ``spacing_m`` apart, with
    times interpolated linearly between ``t_a`` and ``t_b``."""
    pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = max(1, int(np.ceil(float(np.linalg.norm(pb - pa)) / spacing_m - 1e-9)))
    out = []
    for j in range(1, n + 1):
        f = j / n
        p = pa + f * (pb - pa)
        out.append((t_a + f * (t_b - t_a), (float(p[0]), float(p[1]), float(p[2]))))
    return out
