"""The elite pool of the GRASP's path relinking."""

from __future__ import annotations

from typing import Generic, Protocol, TypeVar

import numpy as np

__all__ = ["ElitePool", "Poolable"]


class Poolable(Protocol):
    """What the pool needs of a solution: its node set and its lexicographic quality."""

    nodes: np.ndarray

    def key(self) -> tuple[float, float]: ...


S = TypeVar("S", bound=Poolable)


def _key(sol: Poolable) -> tuple[float, float]:
    return sol.key()


class ElitePool(Generic[S]):
    """Elite solutions admitted by quality and diversity (symmetric difference of node sets).

    Any solution with a boolean ``nodes`` array and a ``key()`` (more is better) can be
    pooled: the single-vehicle GRASP's solutions and the team GRASP's.

    A solution enters when it beats the best member, or beats the worst and lies at least
    ``min_distance`` nodes away from every member; it replaces the most similar worse member.
    """

    def __init__(self, size: int, min_distance: int = 2) -> None:
        self.size = size
        self.min_distance = min_distance
        self.members: list[S] = []

    def __len__(self) -> int:
        return len(self.members)

    def clear(self) -> None:
        """Drop every member (a restart: the next solutions fill the pool afresh)."""
        self.members.clear()

    def add(self, sol: S) -> bool:
        """Try to admit ``sol``; True when it entered the pool."""
        if self.size <= 0:
            return False
        dists = [int(np.count_nonzero(sol.nodes != e.nodes)) for e in self.members]
        for i, dd in enumerate(dists):
            if dd == 0:
                if sol.key() > self.members[i].key():
                    self.members[i] = sol
                    return True
                return False
        if len(self.members) < self.size:
            self.members.append(sol)
            return True
        worst = min(self.members, key=_key)
        if sol.key() <= worst.key():
            return False
        best = max(self.members, key=_key)
        if sol.key() <= best.key() and min(dists) < self.min_distance:
            return False
        worse = [i for i, e in enumerate(self.members) if e.key() < sol.key()]
        i = min(worse, key=lambda j: dists[j])
        self.members[i] = sol
        return True
