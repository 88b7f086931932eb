"""Solution files: JSON writing and reading, route ids, claims checked by the validator."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eace_opt.errors import InstanceFormatError, OutputExistsError
from eace_opt.instance import OPInstance
from eace_opt.io import (
    read_oplib,
    read_solution,
    result_from_dict,
    route_from_ids,
    write_solution,
)
from eace_opt.result import Result, Status
from eace_opt.validation import validate


def test_round_trip_with_route_ids(tmp_path: Path, io_data: Path) -> None:
    inst = read_oplib(io_data / "tiny_euc.oplib")
    res = Result.from_route(inst, [0, 4, 0], status=Status.FEASIBLE, solver="hand", runtime_s=0)
    write_solution(res, tmp_path / "s.json", instance=inst)
    data = read_solution(tmp_path / "s.json")
    assert data["format"] == "eace-solution" and data["instance"] == "tiny_euc"
    assert data["route"] == [0, 4, 0] and data["route_ids"] == [1, 5, 1]
    claim = result_from_dict(data, inst)
    assert isinstance(claim, Result) and claim.objective == res.objective
    assert validate(inst, claim).ok


def test_no_overwrite_without_force(tmp_path: Path, square_tour: OPInstance) -> None:
    res = Result.from_route(square_tour, [0, 1, 0], status="feasible", solver="x", runtime_s=0)
    write_solution(res, tmp_path / "s.json")
    with pytest.raises(OutputExistsError):
        write_solution(res, tmp_path / "s.json")
    write_solution(res, tmp_path / "s.json", force=True)


def test_route_only_files_and_bare_lists(tmp_path: Path, square_tour: OPInstance) -> None:
    (tmp_path / "a.json").write_text(json.dumps({"route": [0, 2, 0]}))
    (tmp_path / "b.json").write_text("[0, 3, 0]")
    assert result_from_dict(read_solution(tmp_path / "a.json"), square_tour) == [0, 2, 0]
    assert read_solution(tmp_path / "b.json")["route"] == [0, 3, 0]


def test_a_false_claim_is_caught(tmp_path: Path, square_tour: OPInstance) -> None:
    (tmp_path / "c.json").write_text(
        json.dumps({"route": [0, 2, 0], "objective": 99, "length": 1.0, "status": "optimal"})
    )
    claim = result_from_dict(read_solution(tmp_path / "c.json"), square_tour)
    report = validate(square_tour, claim)
    assert not report.ok
    assert any("objective" in v for v in report.violations)
    assert any("length" in v for v in report.violations)


def test_route_ids_map_to_indices(io_data: Path, line_path: OPInstance) -> None:
    inst = read_oplib(io_data / "tiny_euc.oplib")
    assert route_from_ids(inst, [1, 3, 1]) == [0, 2, 0]
    assert route_from_ids(line_path, [1, 3, 2]) == [0, 2, 1]  # classic: 1-based file order
    with pytest.raises(InstanceFormatError, match="unknown node id 42"):
        route_from_ids(inst, [1, 42, 1])


def test_bad_solution_files(tmp_path: Path) -> None:
    (tmp_path / "a.json").write_text('{"objective": 3}')
    (tmp_path / "b.json").write_text('{"route": [0, "x"]}')
    (tmp_path / "c.json").write_text('"text"')
    for name, msg in (("a", "route"), ("b", "integer"), ("c", "object")):
        with pytest.raises(InstanceFormatError, match=msg):
            read_solution(tmp_path / f"{name}.json")
