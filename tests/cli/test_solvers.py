"""``eace solvers`` lists the registry."""

from __future__ import annotations

import json

import pytest

from eace_opt.cli import main
from eace_opt.solvers.registry import available_solvers


def test_lists_every_registered_solver(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solvers"]) == 0
    out = capsys.readouterr().out
    for name in available_solvers():
        assert name in out
    assert "exact" in out and "heuristic" in out


def test_json_listing(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solvers", "--format", "json"]) == 0
    rows = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    by_name = {r["name"]: r for r in rows}
    assert set(by_name) == set(available_solvers())
    assert by_name["milp-mtz"]["exact"] is True and "backend" in by_name["milp-mtz"]["options"]
    assert by_name["greedy"]["exact"] is False


def test_compile_builds_the_kernels_once(capsys: pytest.CaptureFixture[str]) -> None:
    from eace_opt.solvers import grasp

    assert main(["solvers", "--compile"]) == 0
    assert "numba kernels compiled" in capsys.readouterr().out
    assert grasp.warm_up() == 0.0
