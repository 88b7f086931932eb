"""``eace validate INSTANCE SOLUTION``: check a solution file against an instance.

Exit code 0 when the solution is feasible and its claims (objective, length, bound) hold,
1 listing every violation otherwise, 2 for unreadable input. OP solutions are checked by
:func:`eace_opt.validation.validate`, coupled ones by
:func:`eace_opt.coupled.validation.validate_coupled`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from eace_opt.cli import EXIT_FAILED, EXIT_OK, CLIError
from eace_opt.io import read_instance, read_solution, result_from_dict
from eace_opt.io.solution import coupled_result_from_dict
from eace_opt.result import Result, Status
from eace_opt.validation import ValidationReport, validate

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``eace validate``."""
    p = subparsers.add_parser(
        "validate",
        help="check a solution file against an instance",
        description="Exit 0 when the solution is feasible, 1 listing every violation.",
    )
    p.add_argument("instance", type=Path, metavar="INSTANCE")
    p.add_argument("solution", type=Path, metavar="SOLUTION", help="solution JSON (or .sol)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate and print the report."""
    from eace_opt.coupled.instance import CoupledInstance

    instance = read_instance(args.instance)
    data = read_solution(args.solution)
    if isinstance(instance, CoupledInstance):
        from eace_opt.coupled.validation import validate_coupled

        cres = coupled_result_from_dict(data, instance, path=args.solution)
        report: ValidationReport = validate_coupled(instance, cres)
    else:
        if "route" not in data and "route_ids" not in data:
            raise CLIError(f"{args.solution}: field 'route': missing")
        claim = result_from_dict(data, instance, path=args.solution)
        report = validate(instance, claim)
        if report.ok and isinstance(claim, Result) and claim.status is Status.INFEASIBLE:
            print(
                f"{args.solution}: infeasible claim confirmed: the shortest start->end path "
                f"({instance.shortest_start_end:g}) exceeds the budget {instance.budget:g}"
            )
            return EXIT_OK
    print(f"{args.solution}: {report}")
    return EXIT_OK if report.ok else EXIT_FAILED
