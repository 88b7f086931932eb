"""A rendezvous pair: the UGV's ground node and the UAV's air node above it.

Release and collect points are always written ``Pair(ground, air)``, in that order, so the
two layers are never swapped by position.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import NamedTuple

__all__ = ["Pair"]


class Pair(NamedTuple):
    """Where the UAV is released or collected: ground node of the UGV, air node of the UAV."""

    ground: Hashable
    air: Hashable
