"""``eace experiment``: the grid of environments × methods × seeds, tables and figure.

Writes into ``--out`` one folder per mission (as ``eace explore`` does) plus ``runs.csv``,
``table2.md/.csv`` (our method, shaped like the paper's Table II), ``table3.md/.csv`` (the
three methods, Table III) and ``coverage.png`` (mean and ±1 sd band of explored % over
mission time, one panel per environment). A folder that already holds files is refused before
any work unless ``--force`` (start again) or ``--resume`` (keep the missions finished there with
the same parameters and package version, run the rest, rebuild the tables; a mission made
differently is refused in one line, exit 2). ``--jobs`` is capped by the missions and the CPUs.
``--executor`` / ``--scheduler`` send the missions to a Dask cluster. A mission that fails is
named with its parameters and the rest are kept. Exit code 1 when any invariant was violated
or any mission failed.

SIGINT and SIGTERM stop the workers, keep every finished mission and exit 130 / 143 with the
command that resumes; a failed write (disk full, file-size limit) names the file, keeps the
finished missions and exits 2 with the same hint.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from eace_opt.cli import EXIT_FAILED, EXIT_OK, CLIError
from eace_opt.cli._common import (
    check_empty_dir,
    check_output_dir,
    clamp_jobs,
    console,
    name_list,
    positive_float,
    positive_int,
    seconds,
)
from eace_opt.cli._executor import add_executor_arguments, executor_from_args
from eace_opt.cli.explore import (
    add_coupling_arguments,
    add_rewards_argument,
    add_team_arguments,
    config_from_args,
)
from eace_opt.exploration.config import METHODS, MissionConfig
from eace_opt.exploration.resume import GridWriteError
from eace_opt.exploration.worlds import ENV_NAMES, env_name
from eace_opt.interrupts import exit_code, signal_name, stop_on_signals

if TYPE_CHECKING:
    from eace_opt.executors import Executor
    from eace_opt.exploration.experiment import ExperimentResult

__all__ = ["add_parser", "run"]


ENVS = ("1", "2", "3", *ENV_NAMES)
"""The test worlds ``--envs`` may list (1, 2, 3 stand for env1, env2, env3)."""


def _env_list(text: str) -> list[str]:
    """A non-empty comma-separated list of test worlds, as their names."""
    return list(dict.fromkeys(env_name(e) for e in name_list(ENVS, "environment")(text)))


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``eace experiment``."""
    p = subparsers.add_parser("experiment", help="run the paper's exploration experiments")
    p.add_argument(
        "--envs", type=_env_list, default=None,
        help="built-in worlds, e.g. 1,2,3,lab (default 1,2,3 unless --worlds is given)",
    )  # fmt: skip
    p.add_argument(
        "--worlds", type=_file_list, default=None, metavar="A,B",
        help="world files or meshes, with the geometry options below applied to each; named in "
        "runs.csv and as folders by their file names without suffix",
    )  # fmt: skip
    p.add_argument(
        "--methods",
        type=name_list(METHODS, "method"),
        default=list(METHODS),
        help="comma-separated methods",
    )
    p.add_argument("--seeds", type=positive_int, default=5, help="seeds 0..N-1 per (env, method)")
    p.add_argument("--jobs", type=positive_int, default=1, help="missions run in parallel (capped)")
    add_executor_arguments(p)
    p.add_argument("--solver", default="grasp", help="OP solver (registry name, or 'exact')")
    add_coupling_arguments(p)
    add_rewards_argument(p)
    add_team_arguments(p)
    p.add_argument("--time-limit", type=seconds, default=None, help="seconds per planning call")
    p.add_argument("--max-minutes", type=positive_float, default=None, help="mission-time limit")
    p.add_argument("--max-tours", type=positive_int, default=None, help="tours per mission")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="solver option")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--force", action="store_true", help="write into a folder that has files")
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the missions finished in --out (same parameters and version), run the rest",
    )
    from eace_opt.cli.world import add_world_arguments

    add_world_arguments(p)
    p.set_defaults(func=run)


def _file_list(text: str) -> list[Path]:
    """A non-empty comma-separated list of files."""
    paths = [Path(s.strip()) for s in text.split(",") if s.strip()]
    if not paths:
        raise argparse.ArgumentTypeError("expected a comma-separated list of files")
    return paths


def grid_worlds(args: argparse.Namespace) -> list:
    """The grid's worlds: ``--envs`` (default 1,2,3 without ``--worlds``) then ``--worlds``,
    each file checked to load (once, before any mission) with the geometry options."""
    from eace_opt.cli.world import GEOMETRY_OPTIONS
    from eace_opt.exploration.grid_worlds import FileWorld, grid_name

    files = args.worlds or []
    if not files:
        given = [f"--{k.replace('_', '-')}" for k in GEOMETRY_OPTIONS if getattr(args, k, None)]
        if given:
            raise CLIError(f"{given[0]} applies to --worlds, not to --envs")
    envs: list = list(args.envs if args.envs is not None else ([] if files else ENVS[:3]))
    envs = [env_name(e) for e in envs]
    limit = None if args.max_memory_gb is None else int(args.max_memory_gb * 2**30)
    for path in files:
        if not path.is_file():
            raise CLIError(f"--worlds: {path}: no such file")
        envs.append(
            FileWorld(
                str(path), up=args.up, scale=args.scale, translate=args.translate,
                crop=args.crop, start=args.start, resolution=args.resolution,
                scenario=args.scenario, memory_limit=limit,
            )
        )  # fmt: skip
    names = [grid_name(e) for e in envs]
    for name in names:
        if names.count(name) > 1:
            raise CLIError(
                f"--envs/--worlds: two worlds named {name!r} (a file world is named by its "
                "file name without suffix); rename one file"
            )
    for e in envs:  # a file that does not load is refused before anything is written
        if isinstance(e, FileWorld):
            e.world()
    return envs


def _check_out(args: argparse.Namespace) -> None:
    """Refuse a folder with files unless ``--force`` or, for ``--resume``, a grid's folder."""
    if args.resume and args.force:
        raise CLIError("--resume keeps the finished missions, --force starts again: give one")
    if not args.resume:
        hint = "use --force to overwrite, or --resume to finish the grid in it"
        check_empty_dir(args.out, args.force, hint=hint)
        return
    check_output_dir(args.out, "--out")
    grid_file = args.out / "experiment.json"
    if args.out.is_dir() and any(args.out.iterdir()) and not grid_file.is_file():
        raise CLIError(
            f"--resume: {grid_file} not found, so {args.out} is not an experiment folder"
        )


def resume_command(args: argparse.Namespace) -> str:
    """The command line that resumes this grid (``--force`` dropped, ``--resume`` added)."""
    argv = getattr(args, "command_line", None)
    if argv is None:
        return f"the same command with --resume (--out {args.out})"
    argv = [a for a in argv if a != "--force"]
    return shlex.join(["eace", *argv, *([] if "--resume" in argv else ["--resume"])])


def mission_overrides(cfg: MissionConfig) -> dict[str, Any]:
    """The configuration fields an experiment hands to each of its missions."""
    return {
        "solver": cfg.solver,
        "coupling": cfg.coupling,
        "coupling_time_limit": cfg.coupling_time_limit,
        "lookahead": cfg.lookahead,
        "lookahead_m": cfg.lookahead_m,
        "rewards": cfg.rewards,
        "uav_gaze": cfg.uav_gaze,
        "solver_time_limit": cfg.solver_time_limit,
        "solver_options": dict(cfg.solver_options),
        "mission": cfg.mission,
        "max_tours": cfg.max_tours,
        **({"uavs": cfg.uavs, "charging": cfg.charging} if cfg.uavs > 1 else {}),
    }


def run(args: argparse.Namespace) -> int:
    """Run the grid with a progress bar, then print the two tables."""
    methods: list[str] = list(args.methods)
    cfg = config_from_args(args)
    args.envs = grid_worlds(args)
    _check_out(args)
    overrides = mission_overrides(cfg)
    con = console()
    total = len(args.envs) * len(methods) * args.seeds
    jobs = clamp_jobs(args.jobs, total)
    executor = executor_from_args(args, jobs)
    if args.resume:  # a mission made differently is refused before any work
        from eace_opt.exploration.experiment import finished_rows, grid_keys

        finished_rows(args.out, grid_keys(args.envs, methods, range(args.seeds)), overrides)
    try:
        with stop_on_signals():
            res = _run_grid(args, con, methods, overrides, jobs, executor, total)
    except KeyboardInterrupt as exc:
        print(
            f"eace: stopped by {signal_name(exit_code(exc) - 128)}; {_finished(args)} of "
            f"{total} missions finished and kept in {args.out}; resume with: "
            f"{resume_command(args)}",
            file=sys.stderr,
        )
        return exit_code(exc)
    except GridWriteError as exc:
        raise CLIError(f"{exc}; resume with: {resume_command(args)}") from exc
    return _report(con, res)


def _finished(args: argparse.Namespace) -> int:
    """How many missions of the grid are finished in ``--out``."""
    from eace_opt.exploration.experiment import count_finished, grid_keys

    return count_finished(args.out, grid_keys(args.envs, args.methods, range(args.seeds)))


def _run_grid(
    args: argparse.Namespace,
    con: Console,
    methods: list[str],
    overrides: dict,
    jobs: int,
    executor: Executor,
    total: int,
) -> ExperimentResult:
    """The grid under a progress bar (missions kept from before count as done)."""
    from eace_opt.plotting.runs import run_experiment

    kept_before = [0]
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[last]}"),
        TimeElapsedColumn(),
        console=con,
    ) as bar:
        task = bar.add_task("missions", total=total, last="")
        world_task: list = []

        def progress(done: int, n: int) -> None:
            """The explorable set of a world not in the cache yet, on its own bar row."""
            if not world_task:
                world_task.append(bar.add_task("explorable set", total=n, last=""))
            bar.update(world_task[0], completed=done, total=n)

        def kept(n_kept: int, n: int) -> None:
            kept_before[0] = n_kept
            if n_kept:
                bar.update(task, completed=n_kept, last=f"{n_kept} finished before, kept")

        def done(row: dict, k: int, n: int) -> None:
            last = (
                f"env {row['env']} {row['method']} seed {row['seed']}: "
                f"{row['final_explored_pct']:.1f} % in {row['mission_min']:.1f} min, "
                f"{row['wall_s']:.0f} s wall, {row['violations']} violations"
            )
            bar.update(task, completed=kept_before[0] + k, last=last)

        def failed(fail: dict, k: int, n: int) -> None:
            con.print(
                f"failed: env {fail['env']} {fail['method']} seed {fail['seed']}: {fail['error']}",
                markup=False,
                highlight=False,
            )
            bar.update(task, completed=kept_before[0] + k)

        res = run_experiment(
            args.envs,
            methods,
            list(range(args.seeds)),
            args.out,
            jobs=jobs,
            overrides=overrides,
            on_done=done,
            progress=progress,
            executor=executor,
            on_failed=failed,
            resume=args.resume,
            on_kept=kept,
        )
    return res


def _report(con: Console, res: ExperimentResult) -> int:
    """Print the two tables, the totals, the failed missions and the files; the exit code."""
    for key in ("table2_md", "table3_md"):
        con.print(res.files[key].read_text())
    violations = sum(int(r["violations"]) for r in res.runs)
    slowest = max((r["wall_s"] for r in res.runs), default=0.0)
    con.print(
        f"{len(res.runs)} missions ({res.kept} finished before, kept) in "
        f"{res.wall_s / 60:.1f} min wall; "
        f"max {slowest:.1f} s per mission; {violations} invariant violations"
    )
    for fail in res.failures:
        con.print(
            f"FAILED env {fail['env']} {fail['method']} seed {fail['seed']}: {fail['error']}",
            markup=False,
            highlight=False,
        )
    for name, path in res.files.items():
        con.print(f"  {name:10s} {path}")
    return EXIT_OK if violations == 0 and not res.failures else EXIT_FAILED
