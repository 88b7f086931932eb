"""SCIP branch-and-cut of the joint coupled model: components, backends, exactness."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.generate import generate_coupled
from eace_opt.coupled.joint import default_joint_backend
from eace_opt.coupled.joint_branch_and_cut import (
    BRANCH_PRIORITY_Z,
    JOINT_SCIP_FLAGS,
    SCIP_COSTLY_HEURISTICS_OFF,
    SCIP_PROBING_OFF,
    scip_options,
)
from eace_opt.coupled.validation import validate_coupled
from eace_opt.result import Status
from eace_opt.solvers.cutloop import SCIP_GSEC_PARAMS, SCIP_REDCOST_OFF

pytest.importorskip("pyscipopt")


def test_default_backend_is_scip_when_installed() -> None:
    assert default_joint_backend() == "scip"
    inst = generate_coupled(16, seed=0, reward_fraction=0.4)
    assert solve_coupled(inst, coupling="joint").solver == "joint/scip"


def test_scip_options_follow_the_flags() -> None:
    z = np.array([5, 6])
    opts = scip_options(7, z, {}, {})
    params = opts["params"]
    for key in (*SCIP_GSEC_PARAMS, *SCIP_COSTLY_HEURISTICS_OFF, *SCIP_PROBING_OFF):
        assert key in params
    assert not set(SCIP_REDCOST_OFF) & set(params)
    assert opts["branch_priority"].tolist() == [0] * 5 + [BRANCH_PRIORITY_Z] * 2
    off = scip_options(
        7, z, {"generic_cuts": True, "branch_on_z": False, "reduced_cost_fixing": False,
               "costly_heuristics": True, "probing": True, "restarts": False}, {},
    )  # fmt: skip
    assert "branch_priority" not in off
    assert set(off["params"]) == {*SCIP_REDCOST_OFF, "presolving/maxrestarts"}
    # raw params given by the caller win over the components' own
    raw = scip_options(7, z, {}, {"params": {"propagating/probing/maxprerounds": -1}})
    assert raw["params"]["propagating/probing/maxprerounds"] == -1


ABLATIONS = [{}, *({flag: not on} for flag, on in JOINT_SCIP_FLAGS.items())]


@pytest.mark.parametrize("flags", ABLATIONS, ids=lambda f: ",".join(f) or "defaults")
def test_every_component_setting_keeps_the_exhaustive_optimum(flags: dict[str, bool]) -> None:
    for seed in (1, 2):
        inst = generate_coupled(16, seed=seed, reward_fraction=0.4)
        exh = solve_coupled(inst, coupling="exhaustive", solver="milp-mtz", time_limit=60)
        res = solve_coupled(inst, coupling="joint", backend="scip", time_limit=60, **flags)
        assert validate_coupled(inst, res).ok
        if res.fallback:
            continue
        assert res.status is Status.OPTIMAL
        assert res.objective == pytest.approx(exh.objective)


@pytest.fixture(scope="module")
def forty_with_reference():
    """A 40-node coupled instance and its exhaustive optimum (computed once for both backends)."""
    inst = generate_coupled(40, seed=1)
    return inst, solve_coupled(inst, coupling="exhaustive", solver="milp-mtz", time_limit=60)


@pytest.mark.parametrize("backend", ["highs", "scip"])
def test_both_backends_agree(backend: str, forty_with_reference) -> None:
    inst, ref = forty_with_reference
    res = solve_coupled(inst, coupling="joint", backend=backend, time_limit=60)
    assert validate_coupled(inst, res).ok
    assert res.solver == f"joint/{backend}"
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(ref.objective)
