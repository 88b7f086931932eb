"""Closure pruning in ``coupled/layers`` leaves every optimum unchanged."""

from __future__ import annotations

import pytest

from eace_opt.coupled import generate_coupled, solve_coupled
from eace_opt.coupled.fallback import Reach, feasible_candidates
from eace_opt.solvers.registry import solve


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pruned_closures_keep_the_pair_and_coupled_optima(seed: int) -> None:
    inst = generate_coupled(14, seed=seed, reward_fraction=0.4)
    reach = Reach.compute(inst)
    feas = feasible_candidates(inst, reach)
    assert feas, "the instance needs a feasible candidate to compare optima"
    v_rel, va_rel = inst.release
    best_full = -1.0
    for a, _, _ in feas:
        g = inst.projection[a]
        pair_full = 0.0
        for full, lg, start, end, budget, d in (
            (inst.uav_op(a), reach.uav, va_rel, a, inst.uav_budget_m, reach.d_uav),
            (inst.ugv_op(g), reach.ugv, v_rel, g, inst.ugv_budget_m, reach.d_ugv),
        ):
            pruned = lg.op_instance(lg.index[start], lg.index[end], budget, d_start=d)
            assert pruned.num_nodes <= full.num_nodes
            opt_full = solve(full, "milp-gsec", backend="highs").objective
            opt_pruned = solve(pruned, "milp-gsec", backend="highs").objective
            assert opt_pruned == pytest.approx(opt_full)
            pair_full += opt_full
        best_full = max(best_full, pair_full)
    joint = solve_coupled(inst, coupling="joint")
    exhaustive = solve_coupled(inst, coupling="exhaustive")
    assert joint.status.value == exhaustive.status.value == "optimal"
    assert joint.objective == pytest.approx(best_full)
    assert exhaustive.objective == pytest.approx(best_full)
