"""milp-gsec components: every switch keeps the optimum, the options are checked."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from oracles import brute_force_optimum, op_instances

from eace_opt.errors import InvalidParameterError
from eace_opt.formulations.gsec import build_gsec
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir
from eace_opt.result import Status
from eace_opt.solvers.cutloop import CUT_FAMILIES, DEFAULT_CUTS, parse_cuts
from eace_opt.solvers.exact import GSEC_FLAGS, solve_gsec_milp
from eace_opt.solvers.registry import check_arguments, solve
from eace_opt.validation import validate

HAS_SCIP = importlib.util.find_spec("pyscipopt") is not None
needs_scip = pytest.mark.skipif(not HAS_SCIP, reason="pyscipopt is not installed")

ALL_ON = {
    "cuts": ",".join(CUT_FAMILIES),
    "shrink": True,
    "reachability": True,
    "reduced_cost_fixing": True,
    "heuristic_incumbents": True,
    "branch_priority": True,
    "root_converge": True,
}
"""Every component switched on."""


def _ablations() -> list[tuple[str, dict]]:
    out = [("all", dict(ALL_ON))]
    for fam in CUT_FAMILIES:
        out.append((f"no-{fam}", dict(ALL_ON, cuts=",".join(f for f in CUT_FAMILIES if f != fam))))
    for flag in GSEC_FLAGS:
        out.append((f"no-{flag}", dict(ALL_ON, **{flag: False})))
    out.append(("no-cuts", dict(ALL_ON, cuts="")))
    return out


SETTINGS = settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@needs_scip
@pytest.mark.parametrize(
    ("label", "opts"), _ablations(), ids=lambda v: v if isinstance(v, str) else ""
)
@SETTINGS
@given(inst=op_instances(max_n=10, min_n=5))
def test_every_component_switch_keeps_the_optimum(label: str, opts: dict, inst: OPInstance) -> None:
    res = solve(inst, "milp-gsec", backend="scip", warm_start="greedy", **opts)
    assert validate(inst, res).ok
    assert res.status is Status.OPTIMAL, (label, res.summary())
    assert res.objective == pytest.approx(brute_force_optimum(inst), abs=1e-6), label
    assert res.stats["components"]["cuts"] == opts["cuts"]


@pytest.mark.parametrize("backend", ["highs", "scipy"])
@SETTINGS
@given(inst=op_instances(max_n=9, min_n=5))
def test_cut_loop_with_every_cut_family_keeps_the_optimum(backend: str, inst: OPInstance) -> None:
    res = solve(
        inst, "milp-gsec", backend=backend, warm_start="greedy",
        cuts=",".join(CUT_FAMILIES), shrink=True,
    )  # fmt: skip
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(brute_force_optimum(inst), abs=1e-6)


def _chao_like() -> OPInstance:
    rng = np.random.default_rng(3)
    coords = rng.random((40, 2)) * 20
    return OPInstance.from_coords(coords, rng.integers(1, 10, 40), start=0, end=39, budget=30.0)


@needs_scip
def test_lp_routes_are_offered_to_scip_during_the_search() -> None:
    inst = _chao_like()
    res = solve(inst, "milp-gsec", backend="scip", warm_start="greedy", heuristic_incumbents=True)
    assert res.status is Status.OPTIMAL
    assert res.stats["heuristic_calls"] > 0
    plain = solve(inst, "milp-gsec", backend="scip", warm_start="greedy")
    assert "heuristic_calls" not in plain.stats
    assert res.objective == pytest.approx(plain.objective)


@needs_scip
def test_blossom_and_cover_cuts_are_separated_when_on() -> None:
    inst = _chao_like()
    res = solve(inst, "milp-gsec", backend="scip", warm_start="greedy", cuts=",".join(CUT_FAMILIES))
    assert res.stats["separated"].get("cover", 0) > 0
    plain = solve(inst, "milp-gsec", backend="scip", warm_start="greedy")
    assert set(plain.stats["separated"]) <= {"gsec", "logical"}
    assert res.objective == pytest.approx(plain.objective)


def test_reachability_off_keeps_every_node_and_edge() -> None:
    inst = OPInstance.from_coords([[0, 0], [1, 0], [50, 0], [2, 0]], [0, 1, 9, 0], start=0,
                                  end=3, budget=5)  # fmt: skip
    _, reduced = build_gsec(inst)
    _, full = build_gsec(inst, reachability=False)
    assert 2 not in reduced.nodes.tolist() and 2 in full.nodes.tolist()
    assert full.num_edges == 4 * 3 // 2 + 1  # every pair plus the dummy edge
    res = solve(inst, "milp-gsec", backend="highs", warm_start="greedy", reachability=False)
    assert res.objective == pytest.approx(brute_force_optimum(inst))


def test_cut_families_parse_and_bad_values_are_one_line_errors() -> None:
    assert parse_cuts("gsec, blossom") == ("gsec", "blossom")
    assert parse_cuts("none") == parse_cuts("") == ()
    assert parse_cuts(list(DEFAULT_CUTS)) == DEFAULT_CUTS
    for bad in ("gsec,combs", 3, ["gsec", 1]):
        with pytest.raises(InvalidParameterError) as err:
            check_arguments("milp-gsec", options={"cuts": bad})
        assert err.value.field == "cuts"
    with pytest.raises(InvalidParameterError, match="true or false"):
        check_arguments("milp-gsec", options={"shrink": "yes"})


def test_scip_only_components_are_refused_on_other_backends() -> None:
    inst = _chao_like()
    for flag in ("heuristic_incumbents", "branch_priority"):
        with pytest.raises(InvalidParameterError) as err:
            solve(inst, "milp-gsec", backend="highs", **{flag: True})
        assert err.value.field == flag


@needs_scip
@pytest.mark.parametrize("freq", [0, 1, 3])
@SETTINGS
@given(inst=op_instances(max_n=10, min_n=5))
def test_every_tree_separation_frequency_keeps_the_optimum(freq: int, inst: OPInstance) -> None:
    res = solve(inst, "milp-gsec", backend="scip", warm_start="greedy", sepa_freq=freq)
    assert validate(inst, res).ok
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(brute_force_optimum(inst), abs=1e-6)


def test_sepa_freq_is_checked_and_needs_scip() -> None:
    with pytest.raises(InvalidParameterError) as err:
        check_arguments("milp-gsec", options={"sepa_freq": -1})
    assert err.value.field == "sepa_freq"
    with pytest.raises(InvalidParameterError) as err:
        solve(_chao_like(), "milp-gsec", backend="highs", sepa_freq=2)
    assert err.value.field == "sepa_freq"


CHAO_66_80 = None if benchmark_dir() is None else benchmark_dir() / "chao/set_66/set_66_1_080.txt"


@needs_scip
@pytest.mark.skipif(CHAO_66_80 is None, reason="benchmark folder not found (set EACE_BENCHMARKS)")
def test_a_converged_root_cut_loop_gives_a_smaller_root_bound() -> None:
    assert CHAO_66_80 is not None
    inst = read_instance(CHAO_66_80)
    assert isinstance(inst, OPInstance)
    root = {"params": {"limits/nodes": 1}, "backend": "scip", "warm_start": "greedy"}
    stalled = solve_gsec_milp(inst, root_converge=False, **root)
    converged = solve_gsec_milp(inst, **root)
    assert converged.bound is not None and stalled.bound is not None
    assert 1215 <= converged.bound < stalled.bound  # 1215 is the optimum


@needs_scip
def test_symmetry_of_the_initial_rows_does_not_cut_the_optimum() -> None:
    """An 8-node closed tour whose rows without the lazy GSECs have a symmetry that SCIP's
    symmetry handling broke, returning "optimal" 26 (route 0-7-1-2-5-0) where 0-2-5-3-0
    collects 27."""
    xy = np.array([[16, 13], [13, 17], [15, 16], [13, 3], [2, 3], [17, 15], [0, 4], [4, 17]], float)
    inst = OPInstance(
        rewards=np.array([9, 4, 3, 6, 3, 9, 7, 1.0]),
        dist=np.linalg.norm(xy[:, None] - xy[None], axis=2),
        start=0,
        end=0,
        budget=29.129227502546936,
        coords=xy,
    )
    assert brute_force_optimum(inst) == 27
    for cuts in ("gsec,conflict", ",".join(f for f in CUT_FAMILIES if f != "blossom")):
        res = solve(inst, "milp-gsec", backend="scip", warm_start="greedy", cuts=cuts)
        assert validate(inst, res).ok and res.status is Status.OPTIMAL
        assert res.objective == 27, (cuts, res.summary())
