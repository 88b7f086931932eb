"""The ``eace`` command line: one module per subcommand, loaded by name.

Each module ``eace_opt.cli.<name>`` listed in :data:`COMMANDS` exposes
``add_parser(subparsers)``; the parser it adds sets ``func=run`` where ``run(args) -> int``.
Modules not present in an installation are skipped. Errors raised on purpose
(:class:`~eace_opt.errors.EaceError`, e.g. a malformed file) print one line on stderr and
exit with code 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback
from collections.abc import Sequence

from eace_opt import __version__
from eace_opt.errors import EaceError

__all__ = ["COMMANDS", "CLIError", "build_parser", "main"]

COMMANDS = ("solve", "validate", "solvers", "compare", "explore", "experiment", "view")
"""Subcommand modules, in the order ``eace --help`` lists them."""

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class CLIError(EaceError):
    """A bad command-line request (unknown solver, unknown option, clashing outputs)."""


def build_parser() -> argparse.ArgumentParser:
    """The ``eace`` parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="eace",
        description="Orienteering solvers and energy-aware UAV-UGV collaborative exploration.",
    )
    parser.add_argument("--version", action="version", version=f"eace-opt {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module_name = f"{__name__}.{name}"
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name == module_name:
                continue
            if exc.name is None or exc.name.split(".")[0] == "eace_opt":
                raise
            _add_unavailable(sub, name, exc.name)
            continue
        module.add_parser(sub)
    return parser


def _add_unavailable(sub: argparse._SubParsersAction, name: str, missing: str) -> None:
    """A placeholder for a command whose optional dependency is not installed."""
    message = f"'eace {name}' needs the optional package {missing!r}, which is not installed"

    def run(args: argparse.Namespace) -> int:
        raise CLIError(message)

    p = sub.add_parser(name, help=f"(unavailable: needs {missing})", prefix_chars="+")
    p.add_argument("rest", nargs=argparse.REMAINDER)
    p.set_defaults(func=run)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``eace`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit code."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args_list
    args_list = [a for a in args_list if a != "--debug"]
    parser = build_parser()
    try:
        args = parser.parse_args(args_list)
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_BAD_INPUT
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except (EaceError, OSError) as exc:
        if debug:
            traceback.print_exc()
        print(f"eace: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("eace: interrupted", file=sys.stderr)
        return 130


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename and str(exc.filename) not in text:
        text = f"{exc.filename}: {text}"
    return " ".join(text.split())
