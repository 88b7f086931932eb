"""Certified LP bounds: never below the optimum, for every formulation and LP solver."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings
from oracles import brute_force_optimum, op_instances

from eace_opt.formulations.model import MILPModel
from eace_opt.instance import OPInstance
from eace_opt.solvers.bounds import certified_bound, lp_bound, solve_lp


@pytest.mark.parametrize("solver", ["CLARABEL", "HIGHS", "highspy"])
@pytest.mark.parametrize("formulation", ["gsec", "flow", "mtz"])
@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(inst=op_instances(max_n=9))
def test_lp_bound_is_at_least_the_optimum(formulation: str, solver: str, inst: OPInstance) -> None:
    assert lp_bound(inst, formulation, solver) >= brute_force_optimum(inst) - 1e-9


def test_gsec_bound_is_tighter_than_mtz_on_a_spread_instance() -> None:
    rng = np.random.default_rng(1)
    inst = OPInstance.from_coords(rng.uniform(0, 100, (25, 2)), rng.integers(1, 10, 25), budget=150)
    gsec = lp_bound(inst, "gsec", "highspy")
    assert gsec <= lp_bound(inst, "mtz", "highspy") + 1e-9
    assert gsec == pytest.approx(lp_bound(inst, "gsec", "CLARABEL"), rel=1e-4)


def _toy_lp() -> MILPModel:
    # max x + 2y  s.t.  x + y <= 1.5,  x - y = 0,  0 <= x, y <= 1   (optimum 2.25 at 0.75, 0.75)
    A = sp.csr_array(np.array([[1.0, 1.0], [1.0, -1.0]]))
    return MILPModel(
        np.array([1.0, 2.0]), A, np.array([-np.inf, 0.0]), np.array([1.5, 0.0]),
        np.zeros(2), np.ones(2), np.zeros(2), ["x", "y"],
    )  # fmt: skip


def test_certified_bound_is_valid_for_any_duals_and_tight_at_the_optimum() -> None:
    model = _toy_lp()
    rng = np.random.default_rng(0)
    for _ in range(50):
        assert certified_bound(model, rng.normal(size=2)) >= 2.25 - 1e-12
    assert certified_bound(model, np.array([1.5, -0.5])) == pytest.approx(2.25, abs=1e-8)
    for solver in ("CLARABEL", "HIGHS", "highspy"):
        _, bound = solve_lp(model, solver)
        assert 2.25 - 1e-12 <= bound <= 2.25 + 1e-5


def test_infeasible_instance_has_zero_bound() -> None:
    inst = OPInstance.from_coords([[0, 0], [10, 0]], [1, 1], start=0, end=1, budget=5)
    assert lp_bound(inst) == 0.0


def test_unknown_formulation_is_rejected() -> None:
    inst = OPInstance.from_coords([[0, 0], [1, 0]], [0, 1], start=0, budget=5)
    with pytest.raises(ValueError, match="unknown formulation"):
        lp_bound(inst, "tsp")
