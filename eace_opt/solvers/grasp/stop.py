"""Stopping criteria for iterative heuristics, as small immutable objects.

A criterion looks at a :class:`SearchState` (iterations done, elapsed wall-clock and process
CPU seconds, best objective, iteration of the last improvement) and says whether to stop.
Criteria hold no state of their own, so one object can be reused for any number of runs:
every run starts fresh.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "MaxIterations",
    "MaxRuntime",
    "MultipleCriteria",
    "NoImprovement",
    "SearchState",
    "StoppingCriterion",
    "TargetObjective",
]


@dataclass(frozen=True)
class SearchState:
    """What a criterion may look at, after ``iteration`` completed iterations."""

    iteration: int
    elapsed_s: float
    best_objective: float
    last_improvement: int
    cpu_s: float = 0.0


class StoppingCriterion:
    """Base class: ``should_stop(state)`` is True when the search must end."""

    def should_stop(self, state: SearchState) -> bool:
        """Whether to stop after the iterations counted in ``state``."""
        raise NotImplementedError

    def __or__(self, other: StoppingCriterion) -> MultipleCriteria:
        return MultipleCriteria((self, other))


def _positive(value: float, field: str) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{field} must be a finite number >= 0, got {value!r}")


@dataclass(frozen=True)
class _IterationCount(StoppingCriterion):
    """A criterion on a number of ``iterations`` (an integer >= 0)."""

    iterations: int

    def __post_init__(self) -> None:
        if isinstance(self.iterations, bool) or not isinstance(self.iterations, int):
            raise ValueError(f"iterations must be an integer, got {self.iterations!r}")
        _positive(self.iterations, "iterations")


@dataclass(frozen=True)
class MaxIterations(_IterationCount):
    """Stop after ``iterations`` iterations."""

    def should_stop(self, state: SearchState) -> bool:
        return state.iteration >= self.iterations


@dataclass(frozen=True)
class MaxRuntime(StoppingCriterion):
    """Stop once ``seconds`` have elapsed on ``clock``.

    ``clock="wall"`` (default) is wall-clock time; ``"cpu"`` is the CPU time of this process,
    which stays meaningful on a machine shared with other jobs (benchmarks).
    """

    seconds: float
    clock: str = "wall"

    def __post_init__(self) -> None:
        _positive(self.seconds, "seconds")
        if self.clock not in ("wall", "cpu"):
            raise ValueError(f"clock must be 'wall' or 'cpu', got {self.clock!r}")

    def should_stop(self, state: SearchState) -> bool:
        used = state.elapsed_s if self.clock == "wall" else state.cpu_s
        return used >= self.seconds


@dataclass(frozen=True)
class TargetObjective(StoppingCriterion):
    """Stop once the best objective reaches ``target`` (e.g. a known optimum or bound)."""

    target: float

    def should_stop(self, state: SearchState) -> bool:
        return state.best_objective >= self.target - 1e-9 * max(1.0, abs(self.target))


@dataclass(frozen=True)
class NoImprovement(_IterationCount):
    """Stop after ``iterations`` consecutive iterations without a new best solution."""

    def should_stop(self, state: SearchState) -> bool:
        return state.iteration - state.last_improvement >= self.iterations


@dataclass(frozen=True)
class MultipleCriteria(StoppingCriterion):
    """Stop as soon as any of ``criteria`` says so."""

    criteria: tuple[StoppingCriterion, ...]

    def __post_init__(self) -> None:
        flat: list[StoppingCriterion] = []
        for c in self.criteria:
            if not isinstance(c, StoppingCriterion):
                raise ValueError(f"not a stopping criterion: {c!r}")
            flat.extend(c.criteria if isinstance(c, MultipleCriteria) else (c,))
        object.__setattr__(self, "criteria", tuple(flat))

    def should_stop(self, state: SearchState) -> bool:
        return any(c.should_stop(state) for c in self.criteria)
