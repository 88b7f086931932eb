"""Ctrl-C during a MILP solve raises KeyboardInterrupt (HiGHS and SCIP would swallow it)."""

from __future__ import annotations

import importlib.util
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from eace_opt.formulations.model import MILPModel

BACKENDS = ["highs"] + (["scip"] if importlib.util.find_spec("pyscipopt") is not None else [])


def _hard_knapsack() -> MILPModel:
    """A 40-row, 120-item multi-knapsack: far from solved within seconds."""
    rng = np.random.default_rng(0)
    A = rng.integers(1, 100, size=(40, 120)).astype(float)
    n = A.shape[1]
    return MILPModel(
        c=rng.integers(1, 100, size=n).astype(float),
        A=sp.csr_array(A),
        row_lb=np.full(40, -np.inf),
        row_ub=A.sum(axis=1) / 2,
        lb=np.zeros(n),
        ub=np.ones(n),
        integrality=np.ones(n),
        var_names=[f"x{j}" for j in range(n)],
    )


_CHILD = """
import sys, time
from tests.solvers.test_milp_interrupt import _hard_knapsack
from eace_opt.solvers.milp import get_backend
model = _hard_knapsack()
print("solving", flush=True)
t0 = time.perf_counter()
try:
    sol = get_backend(sys.argv[1])(model, time_limit=60)
    print("returned", sol.status.value)
except KeyboardInterrupt:
    print(f"interrupted after {time.perf_counter() - t0:.1f} s")
"""


def signal_a_solving_child(code: str, backend: str, signum: int) -> str:
    """Run ``code`` (which prints ``solving`` and then solves) with ``backend``, send it
    ``signum`` once it is inside the native solver, and return what it printed."""
    root = Path(__file__).resolve().parents[2]
    child = subprocess.Popen(
        [sys.executable, "-c", code, backend],
        cwd=root,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    assert child.stdout is not None
    assert child.stdout.readline().strip() == "solving"
    time.sleep(1.0)  # the child is inside the native solver by now
    child.send_signal(signum)
    out, _ = child.communicate(timeout=60)
    return out


@pytest.mark.parametrize("backend", BACKENDS)
def test_ctrl_c_stops_the_solve_with_keyboard_interrupt(backend: str) -> None:
    out = signal_a_solving_child(_CHILD, backend, signal.SIGINT)
    last = out.strip().splitlines()[-1]
    assert last.startswith("interrupted after"), out
