"""``--executor`` and ``--scheduler``: where ``eace experiment`` and ``eace compare`` run."""

from __future__ import annotations

import argparse

from eace_opt.cli import CLIError
from eace_opt.executors import CLUSTER_HINT, Executor, dask_available, make_executor

__all__ = ["add_executor_arguments", "executor_from_args"]


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``--executor local|dask`` and ``--scheduler ADDRESS`` to a subcommand."""
    p.add_argument(
        "--executor",
        choices=("local", "dask"),
        default=None,
        help="local: this process, or --jobs processes; dask: a Dask cluster, the one at "
        "--scheduler or a LocalCluster of --jobs workers (default: dask with --scheduler)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="running Dask scheduler to send the runs to, e.g. tcp://host:8786 "
        "(its workers decide the parallelism; --jobs is not used)",
    )


def executor_from_args(args: argparse.Namespace, jobs: int) -> Executor:
    """The executor ``--executor``/``--scheduler``/``--jobs`` ask for."""
    if args.scheduler is not None and not args.scheduler.strip():
        raise CLIError("--scheduler: give an address such as tcp://host:8786")
    kind = args.executor or ("dask" if args.scheduler else "local")
    if kind == "local" and args.scheduler:
        raise CLIError("--scheduler sends the runs to Dask; it cannot go with --executor local")
    if kind == "dask" and not dask_available():
        raise CLIError(f"--executor dask: dask.distributed is not installed; {CLUSTER_HINT}")
    return make_executor(jobs, kind=kind, scheduler=args.scheduler)
