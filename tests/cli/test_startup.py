"""The start-up of ``eace``: importing the package and the command line loads no heavy
library, ``eace solve`` imports only its own subcommand and the solver asked for, and the
lazy loading changes no name, help text or answer."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

import eace_opt
from eace_opt.cli import COMMANDS, build_parser

ROOT = Path(__file__).resolve().parents[2]
INSTANCE = ROOT / "instances" / "op" / "uniform-gen2-n20-tour.oplib"

HEAVY = (
    "numpy", "scipy", "networkx", "numba", "rich", "highspy", "cvxpy", "pyscipopt", "open3d",
    "matplotlib", "eace_opt.coupled", "eace_opt.exploration", "eace_opt.instance",
)  # fmt: skip
"""Libraries (and package parts) whose import costs start-up time."""


def _loaded_after(code: str) -> list[str]:
    """The :data:`HEAVY` modules (and every ``eace_opt.*`` one, prefixed ``+``) loaded in a
    fresh interpreter after running ``code``."""
    probe = (
        f"{code}\nimport sys\n"
        f"heavy = [m for m in {HEAVY!r} if m in sys.modules]\n"
        "ours = ['+' + m for m in sorted(sys.modules) if m.startswith('eace_opt')]\n"
        "print(' '.join(heavy + ours))"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return out.stdout.split()


@pytest.mark.parametrize(
    "code",
    [
        "import eace_opt",
        "import eace_opt.cli",
        "from eace_opt.cli import build_parser\nbuild_parser('solve')",
    ],
)
def test_importing_the_package_or_the_cli_loads_no_heavy_library(code: str) -> None:
    loaded = _loaded_after(code)
    assert [m for m in loaded if not m.startswith("+")] == []


def test_eace_solve_imports_only_its_subcommand_and_its_solver() -> None:
    loaded = _loaded_after(
        "from eace_opt.cli import main\n"
        f"assert main(['solve', {str(INSTANCE)!r}, '--solver', 'greedy', '--format', 'json']) == 0"
    )
    for name in ("cvxpy", "pyscipopt", "open3d", "matplotlib", "highspy", "numba"):
        assert name not in loaded
    for module in ("eace_opt.coupled", "eace_opt.exploration"):
        assert module not in loaded
    others = [f"+eace_opt.cli.{c}" for c in COMMANDS if c != "solve"]
    assert [m for m in others if m in loaded] == []
    assert "+eace_opt.solvers.greedy" in loaded
    for module in ("exact", "grasp", "team_exact", "team_grasp"):
        assert f"+eace_opt.solvers.{module}" not in loaded


def test_every_public_name_resolves() -> None:
    for name in eace_opt.__all__:
        assert getattr(eace_opt, name) is not None
        assert name in dir(eace_opt)
    from eace_opt import OPInstance, read_instance, solve, validate  # the README's names

    inst = read_instance(INSTANCE)
    assert isinstance(inst, OPInstance)
    assert validate(inst, solve(inst, "greedy")).ok
    with pytest.raises(AttributeError):
        _ = eace_opt.no_such_name


def _subcommand(parser: argparse.ArgumentParser, name: str) -> argparse.ArgumentParser:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices[name]


@pytest.mark.parametrize("command", ["solve", "validate", "solvers"])
def test_a_subcommand_alone_parses_and_helps_as_with_every_subcommand(command: str) -> None:
    full, alone = build_parser(), build_parser(command)
    assert _subcommand(alone, command).format_help() == _subcommand(full, command).format_help()
    if command == "solve":
        argv = ["solve", "x.json", "--solver", "greedy", "--time-limit", "3", "--set", "a=1"]
        assert vars(alone.parse_args(argv)) == vars(full.parse_args(argv))


def test_the_solve_couplings_and_message_statuses_are_the_registered_ones() -> None:
    from eace_opt.cli.solve import COUPLINGS, MESSAGE_STATUSES
    from eace_opt.coupled import COUPLINGS as REGISTERED
    from eace_opt.result import Status

    assert COUPLINGS == REGISTERED
    assert set(MESSAGE_STATUSES) == {Status.INFEASIBLE, Status.ERROR, Status.TIME_LIMIT}
    assert all(Status(value) in MESSAGE_STATUSES for value in MESSAGE_STATUSES)


def test_each_solver_is_registered_by_its_home_module() -> None:
    from eace_opt.solvers.registry import SOLVER_HOMES, available_solvers, find_solver

    solvers = available_solvers()
    assert set(solvers) == set(SOLVER_HOMES)
    for name, info in solvers.items():
        assert info.function.__module__ == SOLVER_HOMES[name]
        assert find_solver(name) is info
    assert find_solver("no-such-solver") is None
