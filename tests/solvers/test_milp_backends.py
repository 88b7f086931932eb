"""Every MILP backend maps infeasible and time-limited solves to our statuses; sessions are a
backend capability."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
import scipy.sparse as sp

from eace_opt.formulations.model import MILPModel
from eace_opt.result import Status
from eace_opt.solvers.milp import get_backend, open_session, supports_session

BACKENDS = ["scipy", "highs", "cvxpy"] + (
    ["scip"] if importlib.util.find_spec("pyscipopt") is not None else []
)


def _model(c: np.ndarray, A: np.ndarray, row_lb: np.ndarray, row_ub: np.ndarray) -> MILPModel:
    n = c.size
    return MILPModel(
        c=c.astype(float),
        A=sp.csr_array(A.astype(float)),
        row_lb=row_lb.astype(float),
        row_ub=row_ub.astype(float),
        lb=np.zeros(n),
        ub=np.ones(n),
        integrality=np.ones(n),
        var_names=[f"x{j}" for j in range(n)],
    )


def _infeasible() -> MILPModel:
    """Two binaries whose sum must be 3."""
    return _model(np.array([1, 1]), np.array([[1, 1]]), np.array([3]), np.array([3]))


def _hard_knapsack() -> MILPModel:
    """A 40-row, 120-item multi-knapsack: far from solved within 50 ms."""
    rng = np.random.default_rng(0)
    A = rng.integers(1, 100, size=(40, 120))
    c = rng.integers(1, 100, size=120)
    return _model(c, A, np.full(40, -np.inf), A.sum(axis=1) / 2)


def _tiny() -> MILPModel:
    """max 3a + 2b with a + b <= 1: optimum 3 at a = 1."""
    return _model(np.array([3, 2]), np.array([[1, 1]]), np.array([-np.inf]), np.array([1]))


@pytest.mark.parametrize("backend", BACKENDS)
def test_infeasible_model_is_reported_infeasible(backend: str) -> None:
    sol = get_backend(backend)(_infeasible(), time_limit=10)
    assert sol.status is Status.INFEASIBLE


@pytest.mark.parametrize("backend", BACKENDS)
def test_time_limit_is_reported_as_time_limit(backend: str) -> None:
    sol = get_backend(backend)(_hard_knapsack(), time_limit=0.05)
    assert sol.status is Status.TIME_LIMIT
    if sol.bound is not None and sol.objective is not None:
        assert sol.bound >= sol.objective - 1e-6


@pytest.mark.parametrize("backend", BACKENDS)
def test_tiny_model_is_solved_to_optimality(backend: str) -> None:
    sol = get_backend(backend)(_tiny(), time_limit=10)
    assert sol.status is Status.OPTIMAL
    assert sol.objective == pytest.approx(3.0)
    assert sol.x is not None and np.allclose(np.rint(sol.x), [1, 0])


def test_sessions_are_a_backend_capability() -> None:
    assert supports_session("highs")
    assert not supports_session("scipy")
    with pytest.raises(KeyError, match="no live sessions"):
        open_session("scipy", _tiny())
    session = open_session("highs", _tiny())
    assert session.run().objective == pytest.approx(3.0)
    session.add_rows(sp.csr_array(np.array([[1.0, 0.0]])), np.array([-np.inf]), np.array([0.0]))
    assert session.run().objective == pytest.approx(2.0)
    lp = open_session(
        "highs",
        _model(np.array([1, 1]), np.array([[2, 2]]), np.array([-np.inf]), np.array([1])),
        relax=True,
    )
    assert lp.run().objective == pytest.approx(0.5)
