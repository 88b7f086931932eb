"""The backend interface and its result type."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp

from eace_opt.formulations.model import MILPModel, RowBuilder
from eace_opt.result import Status

__all__ = [
    "BACKENDS",
    "SESSIONS",
    "Backend",
    "LazyRows",
    "MILPSolution",
    "Session",
    "get_backend",
    "open_session",
    "supports_session",
]


@dataclass
class MILPSolution:
    """What a backend returns: status, a primal point (or None), objective and bound."""

    status: Status
    x: np.ndarray | None
    objective: float | None
    bound: float | None
    runtime_s: float
    stats: dict[str, Any] = field(default_factory=dict)


class LazyRows(Protocol):
    """Lazy constraints: the rows violated by point ``x`` (an empty builder when none).

    ``integral`` says whether ``x`` is an integer point (a candidate incumbent, which must be
    rejected if a row is returned) or a fractional LP point (rows are optional cuts).
    Backends that can separate inside branch-and-bound (``scip``) call it there; ``highs``
    uses it to stop a solve early on an infeasible incumbent; the others ignore it.
    """

    def __call__(self, x: np.ndarray, *, integral: bool) -> RowBuilder: ...


class Backend(Protocol):
    """Solve a model within ``time_limit`` seconds; ``initial`` is an optional start point."""

    def __call__(
        self,
        model: MILPModel,
        *,
        time_limit: float | None = None,
        mip_rel_gap: float = 1e-6,
        initial: np.ndarray | None = None,
        **options: Any,
    ) -> MILPSolution: ...


BACKENDS: dict[str, str] = {
    "scipy": "eace_opt.solvers.milp.scipy_backend:solve",
    "highs": "eace_opt.solvers.milp.highs_backend:solve",
    "cvxpy": "eace_opt.solvers.milp.cvxpy_backend:solve",
    "scip": "eace_opt.solvers.milp.scip_backend:solve",
}
"""Backend name -> ``module:function``; imported on first use so optional deps stay optional."""


def get_backend(name: str) -> Callable[..., MILPSolution]:
    """The backend function registered as ``name``."""
    if name not in BACKENDS:
        raise KeyError(f"unknown MILP backend {name!r}; known: {', '.join(sorted(BACKENDS))}")
    module, func = BACKENDS[name].split(":")
    return getattr(importlib.import_module(module), func)


class Session(Protocol):
    """A live model kept between solves: rows are appended and the model solved again.

    ``run`` with ``lazy`` may stop at the first incumbent that violates a lazy row (then
    ``stats['stopped']`` is set, see :class:`~eace_opt.solvers.milp.highs_backend.HighsSession`).
    """

    def add_rows(self, A: sp.sparray, lb: np.ndarray, ub: np.ndarray) -> None: ...

    def run(
        self,
        *,
        time_limit: float | None = None,
        mip_rel_gap: float = 1e-6,
        initial: np.ndarray | None = None,
        lazy: LazyRows | None = None,
        options: dict[str, Any] | None = None,
    ) -> MILPSolution: ...


SESSIONS: dict[str, str] = {
    "highs": "eace_opt.solvers.milp.highs_backend:HighsSession",
}
"""Backends that can keep a live model between solves: name -> ``module:class``. The class
is built as ``cls(model, relax=...)`` and follows :class:`Session`."""


def supports_session(name: str) -> bool:
    """Whether backend ``name`` offers a live :class:`Session` (rows added between solves)."""
    return name in SESSIONS


def open_session(name: str, model: MILPModel, *, relax: bool = False) -> Session:
    """A live session of ``model`` on backend ``name`` (``relax=True``: the LP relaxation)."""
    if name not in SESSIONS:
        raise KeyError(
            f"MILP backend {name!r} has no live sessions; backends with sessions: "
            f"{', '.join(sorted(SESSIONS))}"
        )
    module, cls = SESSIONS[name].split(":")
    session: Session = getattr(importlib.import_module(module), cls)(model, relax=relax)
    return session
