"""Pair covers ``y_i + y_j <= 1 + Σ_{c ∈ C(i,j)} z_c`` of the joint coupled model."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.generate import generate_coupled
from eace_opt.coupled.joint import encode
from eace_opt.coupled.validation import validate_coupled
from eace_opt.formulations.coupled_joint import LayerData, build_coupled_joint
from eace_opt.formulations.coupled_pair_covers import PairCovers
from eace_opt.formulations.model import RowBuilder
from eace_opt.result import Status

# a line: start 0 at 0, rewarded nodes 1 at +2 and 2 at -2, candidate A ends at node 3
# (+2.5), candidate B at node 4 (-3). Budget 6.5: 0 -> 2 -> 1 -> A is 6.5 (fits), every
# path through both to B is at least 7, so C(1, 2) = {A}.
POS = np.array([0.0, 2.0, -2.0, 2.5, -3.0])
LAYER = LayerData(
    "t", np.abs(POS[:, None] - POS[None, :]), np.array([0, 3, 3, 0, 0.0]), 6.5, [3, 4]
)


def _model():
    model, maps, z = build_coupled_joint([LAYER], 2)
    covers = PairCovers.build(LAYER, maps[0], z, model.num_vars)
    return model, maps[0], z, covers


def _row_of(covers: PairCovers, jl, i: int, j: int) -> int:
    pair = sorted((int(jl.y_var[i]), int(jl.y_var[j])))
    return next(r for r, p in enumerate(covers.y_pairs.tolist()) if sorted(p) == pair)


def test_cover_of_the_two_far_nodes_names_only_the_candidate_with_room() -> None:
    _, jl, _, covers = _model()
    r = _row_of(covers, jl, 1, 2)
    assert covers.fits[r].tolist() == [True, False]


def test_fractional_point_mixing_the_ends_is_cut() -> None:
    model, jl, z, covers = _model()
    x = np.zeros(model.num_vars)
    x[jl.y_var[1]] = x[jl.y_var[2]] = 0.8
    x[z] = 0.5
    rows = RowBuilder(model.num_vars)
    assert covers.rows(x, tol=1e-6, rows=rows) >= 1
    A = rows.matrix()
    assert (A @ x > np.asarray(rows.ub) + 1e-6).any()


def test_every_feasible_integer_tour_survives() -> None:
    model, jl, z, covers = _model()
    tours = [([0, 2, 1, 3], 0), ([0, 1, 3], 0), ([0, 2, 4], 1), ([0, 4], 1)]
    for route, choice in tours:
        x = encode([jl], z, model.num_vars, [route], choice)
        assert x is not None
        ax = model.A @ x
        assert (ax >= model.row_lb - 1e-9).all() and (ax <= model.row_ub + 1e-9).all()
        assert covers.violations(x).max() <= 1e-9, (route, choice)


@pytest.mark.parametrize("pair_covers", [True, False])
def test_joint_optimum_is_the_same_with_and_without_covers(pair_covers: bool) -> None:
    for seed in (0, 3):
        inst = generate_coupled(16, seed=seed, reward_fraction=0.4)
        exh = solve_coupled(inst, coupling="exhaustive", solver="milp-mtz", time_limit=60)
        res = solve_coupled(inst, coupling="joint", time_limit=60, pair_covers=pair_covers)
        assert validate_coupled(inst, res).ok
        if res.fallback:
            continue
        assert res.status is Status.OPTIMAL
        assert res.objective == pytest.approx(exh.objective)
