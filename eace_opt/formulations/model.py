"""The backend-neutral MILP: the seam between formulations and solver backends.

A formulation builds a :class:`MILPModel` from an instance; a backend solves one. Neither knows
the other. The model is a maximisation ``max c·x + offset`` subject to
``row_lb <= A x <= row_ub``, ``lb <= x <= ub`` and integrality flags. Rows (cuts) can be
appended between solves with :meth:`MILPModel.add_rows`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

__all__ = ["MILPModel", "RowBuilder"]


@dataclass(eq=False)
class MILPModel:
    """``max c·x + offset`` s.t. ``row_lb <= A x <= row_ub``, ``lb <= x <= ub``, integrality.

    ``integrality[j]`` is 1 for an integer variable and 0 for a continuous one. ``var_names``
    label variables for debugging and LP files; ``metadata`` carries formulation facts (the
    index maps the formulation needs to decode a solution).
    """

    c: np.ndarray
    A: sp.csr_array
    row_lb: np.ndarray
    row_ub: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    integrality: np.ndarray
    var_names: list[str]
    offset: float = 0.0
    metadata: dict[str, Any] = field(default_factory=dict)
    num_cuts: int = 0

    def __post_init__(self) -> None:
        m = self.c.size
        self.A = sp.csr_array(self.A, shape=(self.row_lb.size, m))
        for label, arr in (("lb", self.lb), ("ub", self.ub), ("integrality", self.integrality)):
            if arr.shape != (m,):
                raise ValueError(f"{label} has shape {arr.shape}, expected ({m},)")
        if self.row_ub.shape != self.row_lb.shape:
            raise ValueError("row_lb and row_ub differ in shape")
        if len(self.var_names) != m:
            raise ValueError(f"{len(self.var_names)} names for {m} variables")

    @property
    def num_vars(self) -> int:
        """Number of variables."""
        return int(self.c.size)

    @property
    def num_rows(self) -> int:
        """Number of constraint rows (cuts included)."""
        return int(self.row_lb.size)

    def add_rows(
        self, A_new: sp.sparray | np.ndarray, lb: Sequence[float], ub: Sequence[float]
    ) -> None:
        """Append rows ``lb <= A_new x <= ub`` (used for cuts between solves)."""
        A_new = sp.csr_array(A_new, shape=(len(lb), self.num_vars))
        self.A = sp.vstack([self.A, A_new], format="csr")
        self.row_lb = np.concatenate([self.row_lb, np.asarray(lb, dtype=float)])
        self.row_ub = np.concatenate([self.row_ub, np.asarray(ub, dtype=float)])
        self.num_cuts += len(lb)

    def relaxed(self) -> MILPModel:
        """A copy with every integrality flag cleared (the LP relaxation)."""
        return MILPModel(
            self.c.copy(),
            self.A.copy(),
            self.row_lb.copy(),
            self.row_ub.copy(),
            self.lb.copy(),
            self.ub.copy(),
            np.zeros_like(self.integrality),
            list(self.var_names),
            self.offset,
            dict(self.metadata),
            self.num_cuts,
        )

    def objective_value(self, x: np.ndarray) -> float:
        """``c·x + offset``."""
        return float(self.c @ x + self.offset)

    def max_violation(self, x: np.ndarray) -> float:
        """Largest violation of rows and bounds by ``x`` (0 when feasible)."""
        ax = self.A @ x
        return float(
            max(
                0.0,
                np.max(self.row_lb - ax, initial=0.0),
                np.max(ax - self.row_ub, initial=0.0),
                np.max(self.lb - x, initial=0.0),
                np.max(x - self.ub, initial=0.0),
            )
        )


class RowBuilder:
    """Collects sparse rows as (columns, values, lb, ub) and emits a CSR block."""

    def __init__(self, num_vars: int) -> None:
        self.num_vars = num_vars
        self._rows: list[int] = []
        self._cols: list[np.ndarray] = []
        self._vals: list[np.ndarray] = []
        self.lb: list[float] = []
        self.ub: list[float] = []

    def add(
        self,
        cols: Sequence[int] | np.ndarray,
        vals: Sequence[float] | np.ndarray | float,
        lb: float,
        ub: float,
    ) -> None:
        """Add one row ``lb <= sum(vals * x[cols]) <= ub``."""
        cols = np.asarray(cols, dtype=np.int64)
        vals = np.broadcast_to(np.asarray(vals, dtype=float), cols.shape)
        self._rows.append(len(self.lb))
        self._cols.append(cols)
        self._vals.append(np.array(vals))
        self.lb.append(float(lb))
        self.ub.append(float(ub))

    def __len__(self) -> int:
        return len(self.lb)

    def matrix(self) -> sp.csr_array:
        """The rows added so far as a CSR array."""
        if not self._cols:
            return sp.csr_array((0, self.num_vars))
        rows = np.concatenate(
            [np.full(c.size, r) for r, c in zip(self._rows, self._cols, strict=True)]
        )
        cols = np.concatenate(self._cols)
        vals = np.concatenate(self._vals)
        return sp.csr_array((vals, (rows, cols)), shape=(len(self.lb), self.num_vars))

    def model(
        self,
        c: np.ndarray,
        lb: np.ndarray,
        ub: np.ndarray,
        integrality: np.ndarray,
        var_names: list[str],
        offset: float,
        metadata: dict[str, Any],
    ) -> MILPModel:
        """The :class:`MILPModel` with these rows and the given objective and variables."""
        return MILPModel(
            c,
            self.matrix(),
            np.array(self.lb),
            np.array(self.ub),
            lb,
            ub,
            integrality,
            var_names,
            offset,
            metadata,
        )
