"""Joint exact MILP vs the exhaustive reference vs Algorithm 2 on generated instances."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.generate import generate_coupled
from eace_opt.coupled.validation import validate_coupled
from eace_opt.formulations.coupled_joint import LayerData, build_coupled_joint, decode_layer_path
from eace_opt.result import Status

CASES = [(10, s) for s in range(4)] + [(16, s) for s in range(4)]


@pytest.mark.parametrize(("n", "seed"), CASES)
def test_joint_equals_exhaustive_and_bounds_utility(n: int, seed: int) -> None:
    inst = generate_coupled(n, seed=seed, reward_fraction=0.4)
    joint = solve_coupled(inst, coupling="joint", time_limit=60)
    exh = solve_coupled(inst, coupling="exhaustive", solver="milp-mtz", time_limit=60)
    util = solve_coupled(inst, solver="milp-mtz", time_limit=60)
    greedy = solve_coupled(inst, solver="greedy")
    for res in (joint, exh, util, greedy):
        report = validate_coupled(inst, res)
        assert report.ok, (res.coupling, report.violations)
    if joint.fallback:
        assert exh.fallback and util.fallback
        return
    assert joint.status is Status.OPTIMAL and exh.status is Status.OPTIMAL
    assert joint.objective == pytest.approx(exh.objective)
    assert joint.bound == pytest.approx(joint.objective)
    assert joint.objective >= util.objective - 1e-9 >= -1e-9
    assert joint.objective >= greedy.objective - 1e-9


def test_joint_beats_utility_when_the_utility_choice_is_poor() -> None:
    # λ = 0 sends Algorithm 2 to the highest-gain air node; the joint model weighs both layers.
    found = False
    for seed in range(12):
        inst = generate_coupled(16, seed=seed, reward_fraction=0.5, lambda_=0.0)
        joint = solve_coupled(inst, coupling="joint")
        util = solve_coupled(inst, solver="milp-mtz")
        assert joint.objective >= util.objective - 1e-9
        found |= joint.objective > util.objective + 1e-9
        if found and seed >= 3:
            break
    assert found, "the decomposition never lost on 12 seeds: the test would not notice a bug"


def test_joint_time_limit_returns_a_valid_tour_with_a_bound() -> None:
    inst = generate_coupled(60, seed=3)
    res = solve_coupled(inst, coupling="joint", time_limit=0.5)
    assert validate_coupled(inst, res).ok
    assert res.status in (Status.OPTIMAL, Status.TIME_LIMIT)
    assert res.bound is not None and res.bound >= res.objective - 1e-9


def test_joint_out_of_time_before_any_lp_still_bounds_the_optimum() -> None:
    # the closures' reward sums bound every tour, so even a limit that ends before the root
    # LP leaves a bound; it must not fall below the proven optimum
    for seed in range(4):
        inst = generate_coupled(16, seed=seed, reward_fraction=0.4)
        exact = solve_coupled(inst, coupling="exhaustive", solver="milp-mtz", time_limit=60)
        res = solve_coupled(inst, coupling="joint", time_limit=1e-9)
        assert validate_coupled(inst, res).ok
        if res.fallback:
            continue
        assert res.bound is not None
        assert res.bound >= exact.objective - 1e-9 >= res.objective - 2e-9


def _line(q: int) -> np.ndarray:
    x = np.arange(q, dtype=float)
    return np.abs(x[:, None] - x[None, :])


def test_model_reaches_only_the_chosen_end() -> None:
    from eace_opt.solvers.milp.base import get_backend

    layer = LayerData("t", _line(4), np.array([0.0, 1.0, 1.0, 5.0]), 3.0, ends=[2, 3])
    model, maps, z = build_coupled_joint([layer], 2)
    sol = get_backend("scipy")(model)
    assert sol.status is Status.OPTIMAL and sol.objective == pytest.approx(7.0)
    assert decode_layer_path(maps[0], sol.x) == [0, 1, 2, 3]
    assert sol.x[z[1]] == pytest.approx(1.0)


def test_model_refuses_zero_candidates() -> None:
    layer = LayerData("t", _line(2), np.array([0.0, 1.0]), 3.0, ends=[])
    with pytest.raises(ValueError, match="candidate"):
        build_coupled_joint([layer], 0)
