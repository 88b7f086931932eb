"""Axis-aligned boxes: the one obstacle primitive of worlds and generated roadmaps.

Ground-truth worlds (exploration) and the coupled-instance generator both describe obstacles
as solid boxes ``[lo, hi]`` in metres; the vectorised segment and point tests live here so
both use the same geometry.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from eace_opt.errors import InvalidInstanceError

__all__ = ["Box", "points_in_boxes", "segments_hit_boxes"]


@dataclass(frozen=True)
class Box:
    """Axis-aligned solid box ``[lo, hi]`` in metres with a label used for colours."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    kind: str = "clutter"

    def __post_init__(self) -> None:
        lo = tuple(float(v) for v in self.lo)
        hi = tuple(float(v) for v in self.hi)
        if len(lo) != 3 or len(hi) != 3:
            raise InvalidInstanceError("lo and hi need three coordinates", field="box")
        if not all(h > l for l, h in zip(lo, hi, strict=True)):
            raise InvalidInstanceError(f"hi {hi} must exceed lo {lo} on every axis", field="box")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @classmethod
    def at(
        cls, x: float, y: float, sx: float, sy: float, h: float, kind: str = "clutter", z=0.0
    ) -> Box:
        """Box with footprint centred at ``(x, y)``, size ``sx × sy``, from ``z`` to ``z + h``."""
        return cls((x - sx / 2, y - sy / 2, z), (x + sx / 2, y + sy / 2, z + h), kind)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return {"lo": list(self.lo), "hi": list(self.hi), "kind": self.kind}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Box:
        """Inverse of :meth:`to_dict`."""
        return cls(tuple(d["lo"]), tuple(d["hi"]), str(d.get("kind", "clutter")))


def segments_hit_boxes(a: np.ndarray, b: np.ndarray, boxes: Sequence[Box]) -> np.ndarray:
    """Whether each segment ``a[i] -> b[i]`` intersects any box (slab test), shape ``(m,)``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    hit = np.zeros(a.shape[0], dtype=bool)
    d = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(d != 0, 1.0 / d, np.inf)
    parallel = d == 0
    for box in boxes:
        lo, hi = np.asarray(box.lo), np.asarray(box.hi)
        with np.errstate(invalid="ignore"):
            t1 = (lo - a) * inv
            t2 = (hi - a) * inv
        inside = (a >= lo) & (a <= hi)
        # a parallel axis allows every t when the segment lies within the slab, none otherwise
        t_in = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
        t_out = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
        tmin = t_in.max(axis=1)
        tmax = t_out.min(axis=1)
        hit |= (tmax >= np.maximum(tmin, 0.0)) & (tmin <= 1.0)
    return hit


def points_in_boxes(p: np.ndarray, boxes: Sequence[Box], margin: float = 0.0) -> np.ndarray:
    """Whether each point ``p[i]`` lies in any box grown by ``margin``, shape ``(m,)``."""
    out = np.zeros(p.shape[0], dtype=bool)
    for box in boxes:
        lo = np.asarray(box.lo) - margin
        hi = np.asarray(box.hi) + margin
        out |= np.all((p >= lo) & (p <= hi), axis=1)
    return out
