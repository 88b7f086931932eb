"""The ``eace`` command line: one module per subcommand, loaded by name.

Each module ``eace_opt.cli.<name>`` listed in :data:`COMMANDS` exposes
``add_parser(subparsers)``; the parser it adds sets ``func=run`` where ``run(args) -> int``.
Modules not present in an installation are skipped. A command line naming a subcommand first
(``eace solve ...``) imports only that subcommand's module, so the start-up does not pay for
the others' libraries; ``eace``, ``eace --help`` and anything else build every subcommand.

Every error is caught in :func:`main`, the one place that turns an exception into an exit
code and one line on stderr (``--debug`` prints the traceback too):

* a bad argument, file or request (:class:`~eace_opt.errors.EaceError`, :class:`OSError`,
  an argparse error) — exit 2;
* Ctrl-C — exit 130, nothing more is written;
* anything else is a bug — exit 3, ``eace: internal error: <type>: <message>``.

Exit 1 stays reserved for "ran, but found violations or solver errors".
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback
import warnings
from collections.abc import Sequence
from typing import NoReturn

from eace_opt import __version__
from eace_opt.errors import EaceError

__all__ = ["COMMANDS", "CLIError", "Parser", "build_parser", "main"]

COMMANDS = (
    "solve",
    "validate",
    "solvers",
    "compare",
    "explore",
    "experiment",
    "view",
    "world",
    "map",
)
"""Subcommand modules, in the order ``eace --help`` lists them."""

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class CLIError(EaceError):
    """A bad command-line request (unknown solver, unknown option, clashing outputs)."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, ``eace: error: ...``, exit 2."""

    def error(self, message: str) -> NoReturn:
        command = self.prog.removeprefix("eace").strip()
        where = f"{command}: " if command else ""
        print(f"eace: error: {where}{_one_line_text(message)}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The ``eace`` parser with every available subcommand, or with ``only`` that one (a name
    of :data:`COMMANDS`: the other modules are not imported; parsing a command line that
    starts with ``only`` gives the same result either way)."""
    parser = Parser(
        prog="eace",
        description="Orienteering solvers and energy-aware UAV-UGV collaborative exploration.",
    )
    parser.add_argument("--version", action="version", version=f"eace-opt {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        if only is not None and name != only:
            continue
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
    if only is not None and not sub.choices:  # not in this installation: as without ``only``
        return build_parser()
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
    try:
        with warnings.catch_warnings():
            if not debug:
                warnings.simplefilter("ignore", RuntimeWarning)
            return _run(args_list)
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("eace: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (EaceError, OSError) as exc:
        if debug:
            traceback.print_exc()
        print(f"eace: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:
        if debug:
            traceback.print_exc()
        print(
            f"eace: internal error: {type(exc).__name__}: {_one_line(exc)} "
            "(run with --debug for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def _run(args_list: list[str]) -> int:
    if args_list == ["--version"]:  # without importing every subcommand (1.6 s)
        print(f"eace-opt {__version__}")
        return EXIT_OK
    only = args_list[0] if args_list and args_list[0] in COMMANDS else None
    parser = build_parser(only)
    args = parser.parse_args(args_list)
    args.command_line = list(args_list)  # what a command prints to say how to run it again
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    return int(args.func(args))


def _one_line_text(text: str) -> str:
    return " ".join(text.split())


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    elif isinstance(exc, OSError) and exc.filename and str(exc.filename) not in text:
        text = f"{exc.filename}: {text}"
    return _one_line_text(text)
