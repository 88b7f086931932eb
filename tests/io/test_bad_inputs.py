"""Every bad input gives one clear InstanceFormatError naming the file and the line or field.

The cases live in ``tests/data/io/bad_inputs.csv`` (file, expected line, message, case), so
the CLI tests check the same files end to end. A budget below ``d(start, end)`` is not bad
input: the instance is read and every solver answers ``infeasible``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from eace_opt.errors import InstanceFormatError
from eace_opt.io import read_instance
from eace_opt.result import Status
from eace_opt.solvers.registry import available_solvers, solve
from eace_opt.validation import validate

DATA = Path(__file__).parents[1] / "data" / "io"
CASES = list(csv.DictReader((DATA / "bad_inputs.csv").open(encoding="utf-8")))


@pytest.mark.parametrize("case", CASES, ids=[c["file"] for c in CASES])
def test_bad_input_gives_one_clear_error(case: dict[str, str]) -> None:
    path = DATA / case["file"]
    with pytest.raises(InstanceFormatError) as err:
        read_instance(path)
    exc = err.value
    assert exc.path == str(path)
    assert exc.line == (int(case["line"]) if case["line"] else None)
    assert case["message"] in str(exc)
    assert str(exc).startswith(f"{path}:")
    assert "\n" not in str(exc)


def test_every_required_case_is_covered() -> None:
    required = {
        "empty file",
        "non-numeric field",
        "missing section",
        "DIMENSION disagrees with the rows",
        "negative score",
        "NaN score",
        "negative budget",
        "start out of range",
        "end out of range",
        "duplicate node ids",
        "unsupported EDGE_WEIGHT_TYPE",
        "roadmap start and end disconnected",
    }
    assert required <= {c["case"] for c in CASES}


@pytest.mark.parametrize(
    "name", ["classic_infeasible_budget.txt", "json_roadmap_infeasible_budget.json"]
)
@pytest.mark.parametrize("solver", sorted(available_solvers()))
def test_budget_below_start_end_distance_is_infeasible(name: str, solver: str) -> None:
    inst = read_instance(DATA / name)
    res = solve(inst, solver, time_limit=5, seed=0)
    assert res.status is Status.INFEASIBLE
    assert res.route == ()
    assert validate(inst, res).ok
