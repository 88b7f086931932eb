"""Coupled UAV/UGV orienteering (paper §III-C): one entry point, couplings registered by name.

- ``utility``: Algorithm 2 — collect pair by eq. (1), then the UGV-OP and the UAV-OP solved
  independently by a registered OP solver (``solver``, GRASP by default).
- ``joint``: one exact MILP choosing the collect pair and both paths at once, maximising
  S^uav + S^ugv (``eace_opt.formulations.coupled_joint``), GSEC cut loop.
- ``exhaustive``: both OPs solved exactly for every feasible candidate; the best sum is kept.
  Given a collect pair the two OPs are independent, so it equals ``joint``.
- ``value``: both OPs solved by ``solver`` (GRASP) for Algorithm 2's pair and the top-k other
  candidates by eq. (1), pruned by closure bounds; the best sum is kept (never below
  ``utility`` for the same seed and iteration budget).

All four share the fallback of Algorithm 2 when no candidate is feasible. Every coupling has
the signature ``solve(instance, *, solver, time_limit, seed, **options) -> CoupledResult``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from eace_opt.coupled.exhaustive import solve_exhaustive
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.joint import solve_joint
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.utility import solve_utility
from eace_opt.coupled.value import solve_value

__all__ = ["COUPLINGS", "CouplingInfo", "available_couplings", "get_coupling", "solve_coupled"]


class CouplingFunction(Protocol):
    """The signature every registered coupling follows."""

    def __call__(
        self,
        instance: CoupledInstance,
        *,
        solver: str,
        time_limit: float | None,
        seed: int | None,
        **options: Any,
    ) -> CoupledResult: ...


@dataclass(frozen=True)
class CouplingInfo:
    """A registered coupling: its name, function, whether it is exact, and one line of help."""

    name: str
    function: CouplingFunction
    exact: bool
    description: str


_REGISTRY: dict[str, CouplingInfo] = {
    info.name: info
    for info in (
        CouplingInfo("utility", solve_utility, False, "Algorithm 2: eq. (1), then two OPs"),
        CouplingInfo("joint", solve_joint, True, "joint exact MILP (GSEC cut loop)"),
        CouplingInfo("exhaustive", solve_exhaustive, True, "exact OPs for every candidate"),
        CouplingInfo("value", solve_value, False, "GRASP OPs for the top-k candidates; best sum"),
    )
}

COUPLINGS: tuple[str, ...] = tuple(_REGISTRY)
"""How the collect pair is chosen: Algorithm 2's utility, the joint MILP, every candidate
exactly, or the top-k candidates by their heuristic OPs' value."""


def available_couplings() -> Mapping[str, CouplingInfo]:
    """Every registered coupling by name, in registration order."""
    return dict(_REGISTRY)


def get_coupling(name: str) -> CouplingInfo:
    """The coupling registered as ``name``; ``ValueError`` names the known ones."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown coupling {name!r}; expected one of {', '.join(COUPLINGS)}")
    return _REGISTRY[name]


def solve_coupled(
    instance: CoupledInstance,
    *,
    coupling: str = "utility",
    solver: str = "grasp",
    time_limit: float | None = None,
    seed: int | None = None,
    **options: Any,
) -> CoupledResult:
    """Solve one coupled tour with the coupling registered as ``coupling``.

    Parameters
    ----------
    instance
        The coupled instance (both layers, projection, release pair, limits).
    coupling
        ``"utility"`` (Algorithm 2), ``"joint"`` (exact MILP), ``"exhaustive"`` or ``"value"``.
    solver
        OP solver for ``utility`` and ``value`` (any registered name). For ``exhaustive`` the
        exact OP solver (default: ``milp-gsec`` when registered, else ``milp-mtz``; a non-exact
        name is refused).
        Ignored by ``joint``.
    time_limit
        Seconds (``utility``: shared by the two OPs; ``joint``: measured from the start of the
        call, checked before each LP/MILP round, so the model preparation and the last round's
        bookkeeping may exceed it slightly; ``exhaustive``: checked before each OP; ``value``:
        a quarter per OP of Algorithm 2's pair, the candidate scan stops once it is spent).
    seed
        Passed to the OP solver.
    options
        ``utility``/``exhaustive``: ``solver_options`` (a dict) and any other keyword are passed
        to every OP solve (e.g. ``iterations=`` for GRASP, ``backend=`` for milp-*).
        ``value`` also takes ``top_k`` (candidates by eq. (1), None: all) and
        ``screen_iterations`` (GRASP iterations per OP of the other candidates), and
        ``lookahead`` / ``lookahead_m`` (weight and decay length of the next-tour potential).
        ``joint``: ``backend`` (MILP backend: ``scip`` branch-and-cut when PySCIPOpt is
        installed, else the ``highs`` cut loop), ``mip_rel_gap``, ``root_rounds``, the
        branch-and-cut switches of :func:`~eace_opt.coupled.joint.solve_joint`; other keywords
        are raw backend options.
    """
    if not isinstance(instance, CoupledInstance):
        raise TypeError(f"expected a CoupledInstance, got {type(instance).__name__}")
    info = get_coupling(coupling)
    return info.function(instance, solver=solver, time_limit=time_limit, seed=seed, **options)
