"""The solver registry: every solver is a function registered under a name.

A solver has the signature ``solve(instance, *, time_limit=None, seed=None, **options) ->
Result``. The CLI, the comparison harness and the coupled solvers only go through
:func:`solve` / :func:`get_solver`, never import a solver directly.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from eace_opt.deadline import Deadline
from eace_opt.errors import InvalidParameterError, UnknownSolverError
from eace_opt.instance import OPInstance
from eace_opt.result import Result
from eace_opt.solvers.options import check_seed, check_time

__all__ = [
    "OptionCheck",
    "SolverFunction",
    "SolverInfo",
    "available_solvers",
    "check_arguments",
    "find_solver",
    "get_solver",
    "register",
    "solve",
]

OptionCheck = Callable[[Mapping[str, Any]], None]
"""A solver's check of its option values; raises ``InvalidParameterError`` naming the option."""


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
    check: OptionCheck | None = None
    team: bool = False
    """Whether it solves instances with several vehicles (the team OP)."""
    deadline: bool = False
    """Whether it takes a :class:`~eace_opt.deadline.Deadline` (``deadline=``) and counts
    all its work in it; the others get the seconds left as ``time_limit``."""


_REGISTRY: dict[str, SolverInfo] = {}

SOLVER_HOMES: dict[str, str] = {
    "greedy": "eace_opt.solvers.greedy",
    "milp-mtz": "eace_opt.solvers.exact",
    "milp-flow": "eace_opt.solvers.exact",
    "milp-gsec": "eace_opt.solvers.exact",
    "grasp": "eace_opt.solvers.grasp",
    "milp-top": "eace_opt.solvers.team_exact",
    "grasp-top": "eace_opt.solvers.team_grasp",
}
"""Built-in solver name -> the module whose import registers it. :func:`get_solver` imports
only the module of the solver asked for (so ``eace solve --solver greedy`` loads no MILP
backend); :func:`available_solvers` imports them all."""

_SOLVER_MODULES = tuple(dict.fromkeys(SOLVER_HOMES.values()))
"""Modules whose import registers solvers; loaded on first use of the registry."""

_loaded = False


def register(
    name: str,
    *,
    exact: bool,
    description: str,
    options: tuple[str, ...] = (),
    check: OptionCheck | None = None,
    team: bool = False,
    deadline: bool = False,
) -> Callable[[SolverFunction], SolverFunction]:
    """Decorator registering ``function`` under ``name``; ``check`` validates option values;
    ``team`` says it solves instances with several vehicles; ``deadline`` that it takes a
    ``deadline=`` argument (:class:`~eace_opt.deadline.Deadline`)."""

    def deco(function: SolverFunction) -> SolverFunction:
        if name in _REGISTRY and _REGISTRY[name].function is not function:
            raise ValueError(f"solver {name!r} is registered twice")
        _REGISTRY[name] = SolverInfo(
            name, function, exact, description, options, check, team, deadline
        )
        return function

    return deco


def _import(module: str) -> None:
    """Import a solver module; a module missing from the installation is skipped."""
    try:
        importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module:
            raise


def _load() -> None:
    global _loaded
    if _loaded:
        return
    _loaded = True
    for module in _SOLVER_MODULES:
        _import(module)


def find_solver(name: str) -> SolverInfo | None:
    """The registry entry for ``name``, importing only the module that registers it (see
    :data:`SOLVER_HOMES`); None when no solver has that name."""
    if not isinstance(name, str):
        return None
    if name not in _REGISTRY and name in SOLVER_HOMES:
        _import(SOLVER_HOMES[name])
    return _REGISTRY.get(name)


def available_solvers() -> dict[str, SolverInfo]:
    """All registered solvers by name, sorted."""
    _load()
    return dict(sorted(_REGISTRY.items()))


def get_solver(name: str) -> SolverInfo:
    """The registry entry for ``name``; :class:`UnknownSolverError` (a ``KeyError``) listing
    the known names otherwise."""
    info = find_solver(name)
    if info is None:
        solvers = available_solvers()
        raise UnknownSolverError(
            f"unknown solver {name!r}; known: {', '.join(solvers)}", name=str(name)
        )
    return info


def check_arguments(
    solver: str | SolverInfo,
    *,
    time_limit: Any = None,
    seed: Any = None,
    options: Mapping[str, Any] | None = None,
) -> SolverInfo:
    """Check a solve request before any work: the solver exists, ``time_limit`` is ``None`` or
    a finite number ``>= 0``, ``seed`` is ``None`` or an integer ``>= 0``, every option is one
    of the solver's and its value is in range. Returns the registry entry; raises
    :class:`UnknownSolverError` or :class:`InvalidParameterError` naming the culprit."""
    info = solver if isinstance(solver, SolverInfo) else get_solver(solver)
    check_time(time_limit)
    check_seed(seed)
    opts = dict(options or {})
    for key in opts:
        if key not in info.options:
            known = ", ".join(info.options) or "none"
            error = InvalidParameterError(
                f"solver {info.name!r} has no option {key!r} (its options: {known})"
            )
            error.field = key
            raise error
    if info.check is not None:
        info.check(opts)
    return info


def solve(
    instance: OPInstance,
    solver: str = "grasp",
    *,
    time_limit: float | None = None,
    seed: int | None = None,
    deadline: Deadline | None = None,
    **options: Any,
) -> Result:
    """Solve ``instance`` with the solver registered as ``solver``.

    ``deadline`` (default: a new one for ``time_limit``, started now) is the one clock of the
    whole solve: a solver registered with ``deadline=True`` gets it and counts all its work
    in it; any other gets the seconds left as ``time_limit``.

    The arguments are checked first (:func:`check_arguments`). An instance whose direct
    start→end move already exceeds the budget gets an ``infeasible`` result without calling
    the solver. A single-vehicle solver refuses an instance with several vehicles
    (:class:`InvalidParameterError` naming the solvers that take one).
    """
    info = check_arguments(solver, time_limit=time_limit, seed=seed, options=options)
    if instance.is_team and not info.team:
        teams = [s.name for s in available_solvers().values() if s.team]
        error = InvalidParameterError(
            f"solver {info.name!r} solves the single-vehicle OP and the instance has "
            f"{instance.vehicles} vehicles; solvers for teams: {', '.join(teams) or 'none'}"
        )
        error.field = "vehicles"
        raise error
    clock = Deadline.of(deadline, time_limit)
    direct_fits = instance.fits(float(instance.dist[instance.start, instance.end]))
    if not direct_fits and instance.is_trivially_infeasible:  # no search when the move fits
        return Result.infeasible(instance, solver=solver)
    if info.deadline:
        return info.function(
            instance, time_limit=clock.seconds(), seed=seed, deadline=clock, **options
        )
    return info.function(instance, time_limit=clock.seconds(), seed=seed, **options)
