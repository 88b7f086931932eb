"""The solver registry: every solver is a function registered under a name.

A solver has the signature ``solve(instance, *, time_limit=None, seed=None, **options) ->
Result``. The CLI, the comparison harness and the coupled solvers only go through
:func:`solve` / :func:`get_solver`, never import a solver directly.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from eace_opt.instance import OPInstance
from eace_opt.result import Result

__all__ = ["SolverFunction", "SolverInfo", "available_solvers", "get_solver", "register", "solve"]


class SolverFunction(Protocol):
    """The one signature every registered OP solver has."""

    def __call__(
        self,
        instance: OPInstance,
        *,
        time_limit: float | None = None,
        seed: int | None = None,
        **options: Any,
    ) -> Result: ...


@dataclass(frozen=True)
class SolverInfo:
    """A registry entry: the function plus what it is (exact or heuristic) and its options."""

    name: str
    function: SolverFunction
    exact: bool
    description: str
    options: tuple[str, ...] = ()


_REGISTRY: dict[str, SolverInfo] = {}

_SOLVER_MODULES = (
    "eace_opt.solvers.greedy",
    "eace_opt.solvers.exact",
    "eace_opt.solvers.grasp",
)
"""Modules whose import registers solvers; loaded on first use of the registry."""

_loaded = False


def register(
    name: str, *, exact: bool, description: str, options: tuple[str, ...] = ()
) -> Callable[[SolverFunction], SolverFunction]:
    """Decorator registering ``function`` under ``name``."""

    def deco(function: SolverFunction) -> SolverFunction:
        if name in _REGISTRY and _REGISTRY[name].function is not function:
            raise ValueError(f"solver {name!r} is registered twice")
        _REGISTRY[name] = SolverInfo(name, function, exact, description, options)
        return function

    return deco


def _load() -> None:
    global _loaded
    if _loaded:
        return
    _loaded = True
    for module in _SOLVER_MODULES:
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise


def available_solvers() -> dict[str, SolverInfo]:
    """All registered solvers by name, sorted."""
    _load()
    return dict(sorted(_REGISTRY.items()))


def get_solver(name: str) -> SolverInfo:
    """The registry entry for ``name``; ``KeyError`` listing the known names otherwise."""
    solvers = available_solvers()
    if name not in solvers:
        raise KeyError(f"unknown solver {name!r}; known: {', '.join(solvers)}")
    return solvers[name]


def solve(
    instance: OPInstance,
    solver: str = "grasp",
    *,
    time_limit: float | None = None,
    seed: int | None = None,
    **options: Any,
) -> Result:
    """Solve ``instance`` with the solver registered as ``solver``.

    An instance whose direct start→end move already exceeds the budget gets an
    ``infeasible`` result without calling the solver.
    """
    info = get_solver(solver)
    if instance.is_trivially_infeasible:
        return Result.infeasible(instance, solver=solver)
    return info.function(instance, time_limit=time_limit, seed=seed, **options)
