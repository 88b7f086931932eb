"""SIGTERM during a native HiGHS or SCIP solve stops it like Ctrl-C: :class:`Stopped` (a
KeyboardInterrupt) with ``signum`` SIGTERM, raised when the solver returns. The model here has
no Python callbacks, so SCIP is stopped by the signal-pipe watcher thread."""

from __future__ import annotations

import importlib.util
import signal

import pytest
from test_milp_interrupt import signal_a_solving_child

BACKENDS = ["highs"] + (["scip"] if importlib.util.find_spec("pyscipopt") is not None else [])


_CHILD = """
import sys
from tests.solvers.test_milp_interrupt import _hard_knapsack
from eace_opt.interrupts import Stopped, stop_on_signals
from eace_opt.solvers.milp import get_backend
model = _hard_knapsack()
print("solving", flush=True)
try:
    with stop_on_signals():
        sol = get_backend(sys.argv[1])(model, time_limit=60)
    print("returned", sol.status.value)
except Stopped as exc:
    print(f"stopped by {exc.signum}")
"""


@pytest.mark.parametrize("backend", BACKENDS)
def test_sigterm_stops_the_solve(backend: str) -> None:
    out = signal_a_solving_child(_CHILD, backend, signal.SIGTERM)
    assert out.strip().splitlines()[-1] == f"stopped by {int(signal.SIGTERM)}", out
    assert "returned" not in out  # stopped, not run to its 60 s limit
