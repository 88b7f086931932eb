"""``eace explore``: run one exploration mission and write its files.

Writes into ``--out``: ``coverage.csv`` (coverage trace), ``tours.json`` (per-tour log with
both routes, times, gains and invariant checks), ``topview.png`` (final map and tours) and,
for our method, ``instances/tour-NNN.json`` (every tour's coupled instance, readable by
``eace solve``); ``--export-map ply,bt`` adds ``map.ply`` and ``map.bt``. A folder that
already holds files is refused before any work unless ``--force``. Exit code 1 when any
invariant was violated.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from eace_opt.cli import EXIT_FAILED, EXIT_OK, CLIError
from eace_opt.cli._common import (
    check_empty_dir,
    console,
    explorable_progress,
    non_negative_float,
    non_negative_int,
    parse_assignments,
    positive_float,
    positive_int,
    seconds,
)
from eace_opt.coupled.instance import CHARGING
from eace_opt.coupled.registry import COUPLINGS
from eace_opt.coupled.value import LOOKAHEAD_M
from eace_opt.errors import EaceError
from eace_opt.exploration.config import METHODS, REWARDS, MissionConfig
from eace_opt.exploration.gaze import GAZES

__all__ = [
    "add_coupling_arguments",
    "add_parser",
    "config_from_args",
    "explorable_progress",
    "run",
]

DEFAULT_TL = MissionConfig.coupling_time_limit


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``eace explore``."""
    p = subparsers.add_parser(
        "explore", help="run one exploration mission (Algorithm 3 or a baseline)"
    )
    from eace_opt.exploration.layouts import ENVIRONMENTS

    envs = ("1", "2", "3", *ENVIRONMENTS)
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--env", choices=envs, help="built-in test world (1, 2, 3 or a name)")
    which.add_argument(
        "--world", type=Path, metavar="FILE", help="world file (.json) or mesh (.ply, .obj, ...)"
    )
    p.add_argument("--method", choices=METHODS, default="ours", help="planner")
    p.add_argument("--seed", type=non_negative_int, default=0, help="roadmap and solver seed")
    p.add_argument("--solver", default="grasp", help="OP solver (registry name, or 'exact')")
    add_coupling_arguments(p)
    add_rewards_argument(p)
    add_team_arguments(p)
    p.add_argument("--time-limit", type=seconds, default=None, help="seconds per planning call")
    p.add_argument(
        "--max-tours", type=positive_int, default=None, help="stop after this many tours"
    )
    p.add_argument(
        "--max-minutes", type=positive_float, default=None, help="mission-time limit (default 30)"
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="solver option passed to every OP solve (repeatable)",
    )
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--no-instances", action="store_true", help="do not save coupled instances")
    p.add_argument("--force", action="store_true", help="write into a folder that has files")
    p.add_argument(
        "--export-map", type=_map_formats, default=(), metavar="FORMATS",
        help="also write the final map as map.ply (occupied voxel centres) and/or map.bt "
        "(OctoMap), e.g. ply,bt",
    )  # fmt: skip
    from eace_opt.cli.world import add_world_arguments

    add_world_arguments(p)
    p.set_defaults(func=run)


def _map_formats(text: str) -> tuple[str, ...]:
    from eace_opt.mapping.map_export import MapExportError, parse_map_formats

    try:
        return parse_map_formats(text)
    except MapExportError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_coupling_arguments(p: argparse.ArgumentParser) -> None:
    """``--coupling`` and ``--coupling-time-limit`` (shared by explore and experiment)."""
    p.add_argument(
        "--coupling",
        choices=COUPLINGS,
        default="utility",
        help="how our method couples the two OPs (utility = Algorithm 2, the paper's)",
    )
    p.add_argument(
        "--coupling-time-limit",
        type=seconds,
        default=None,
        help=f"seconds per tour for the joint/exhaustive couplings (default {DEFAULT_TL:g})",
    )
    p.add_argument(
        "--lookahead",
        type=non_negative_float,
        default=0.0,
        help="--coupling value: weight of the collect pair's next-tour potential (default 0)",
    )
    p.add_argument(
        "--lookahead-m",
        type=positive_float,
        default=LOOKAHEAD_M,
        help=f"--coupling value: decay length of that potential in m (default {LOOKAHEAD_M:g})",
    )


def add_rewards_argument(p: argparse.ArgumentParser) -> None:
    """``--rewards`` and ``--uav-gaze`` (shared by explore and experiment)."""
    p.add_argument(
        "--rewards",
        choices=REWARDS,
        default="sum",
        help="route rewards of our method: sum of node gains (the paper's) or coverage (union)",
    )
    p.add_argument(
        "--uav-gaze",
        choices=GAZES,
        default="heading",
        help="our UAV's camera between nodes: along its travel (the paper's) or towards gain",
    )


def add_team_arguments(p: argparse.ArgumentParser) -> None:
    """``--uavs`` and ``--charging`` (shared by explore and experiment)."""
    p.add_argument(
        "--uavs",
        type=positive_int,
        default=1,
        help="UAVs carried by the UGV in our method (default 1, the paper's team)",
    )
    p.add_argument(
        "--charging",
        choices=CHARGING,
        default="sequential",
        help="with several UAVs: one pad charging them in turn, or one pad each",
    )


def config_from_args(args: argparse.Namespace) -> MissionConfig:
    """The mission configuration an ``explore``/``experiment`` command line asks for."""
    from eace_opt.exploration.planners import resolve_solver
    from eace_opt.robots import MissionParams
    from eace_opt.solvers.registry import available_solvers, check_arguments

    if args.solver != "exact" and args.solver not in available_solvers():
        raise CLIError(
            f"unknown solver {args.solver!r}; available: {', '.join(available_solvers())}"
        )
    options = parse_assignments(args.set)
    try:
        check_arguments(resolve_solver(args.solver), time_limit=args.time_limit, options=options)
    except EaceError as exc:
        raise CLIError(f"--set: {exc}") from None
    if getattr(args, "rewards", "sum") == "coverage" and args.coupling != "utility":
        raise CLIError("--rewards coverage uses Algorithm 2's collect choice: --coupling utility")
    if getattr(args, "lookahead", 0.0) > 0 and args.coupling != "value":
        raise CLIError("--lookahead scores the value coupling's pairs: --coupling value")
    mission = MissionParams()
    if getattr(args, "max_minutes", None) is not None:
        mission = MissionParams(max_mission_time_s=60.0 * args.max_minutes)
    kw = {}
    if getattr(args, "max_tours", None) is not None:
        kw["max_tours"] = args.max_tours
    if getattr(args, "coupling_time_limit", None) is not None:
        kw["coupling_time_limit"] = args.coupling_time_limit
    if getattr(args, "uavs", 1) > 1:
        if getattr(args, "rewards", "sum") != "sum":
            raise CLIError("--uavs > 1 plans with the sum of node gains: --rewards sum")
        kw.update(uavs=args.uavs, charging=getattr(args, "charging", "sequential"))
    return MissionConfig(
        method=getattr(args, "method", "ours"),
        seed=getattr(args, "seed", 0),
        solver=args.solver,
        coupling=args.coupling,
        lookahead=getattr(args, "lookahead", 0.0),
        lookahead_m=getattr(args, "lookahead_m", LOOKAHEAD_M),
        rewards=getattr(args, "rewards", "sum"),
        uav_gaze=getattr(args, "uav_gaze", "heading"),
        solver_time_limit=args.time_limit,
        solver_options=options,
        mission=mission,
        **kw,
    )


def run(args: argparse.Namespace) -> int:
    """Run the mission with a live progress display, then write its files."""
    from eace_opt.cli.world import GEOMETRY_OPTIONS, world_from_args
    from eace_opt.exploration.mission import Mission
    from eace_opt.exploration.worlds import env_scenario, make_world
    from eace_opt.plotting.run_files import ROADMAP_FILE
    from eace_opt.plotting.runs import write_mission_files
    from eace_opt.plotting.viewer import VIEWER_FILE, write_viewer
    from eace_opt.roadmap.persist import save_prm

    cfg = config_from_args(args)
    if args.world is None:
        given = [f"--{k.replace('_', '-')}" for k in GEOMETRY_OPTIONS if getattr(args, k, None)]
        if given:
            raise CLIError(f"{given[0]} applies to --world, not to --env")
        cfg = cfg.with_scenario(env_scenario(args.env))
    if "bt" in args.export_map:  # before the mission, not after it
        from eace_opt.mapping.map_export import require_octomap

        require_octomap()
    check_empty_dir(args.out, args.force)
    con = console()
    with explorable_progress() as progress:
        if args.world is None:
            world = make_world(args.env, progress=progress)
        else:
            world = world_from_args(args.world, args)
            cfg = cfg.with_scenario(world.scenario)
            if world.resolution != cfg.mission.resolution_m:  # the roadmap's voxel size too
                cfg = replace(cfg, mission=replace(cfg.mission, resolution_m=world.resolution))
            world.explorable_for(cfg.uav, cfg.ugv, progress=progress)
    out: Path = args.out
    inst_dir = None if args.no_instances or cfg.method != "ours" else out / "instances"
    limit_min = cfg.mission.max_mission_time_s / 60.0
    with Progress(
        TextColumn("[bold]{task.fields[label]}"),
        BarColumn(),
        TextColumn("{task.percentage:>5.1f} % explored"),
        TextColumn("{task.fields[clocks]}"),
        TimeElapsedColumn(),
        console=con,
        transient=False,
    ) as bar:
        task = bar.add_task("explore", total=100.0, label="scan", clocks="")

        def on_tour(m: Mission, rec) -> None:
            c = m.clocks
            label = "initial scan" if rec is None else f"tour {rec.index + 1} ({rec.kind})"
            clocks = (
                f"mission {c.mission_s / 60:5.2f}/{limit_min:g} min · active {c.active_s:6.1f} s"
                f" · charge {c.charge_s:5.1f} s · comp {c.comp_s:5.2f} s"
            )
            bar.update(task, completed=100.0 * m.explored, label=label, clocks=clocks)

        mission = Mission(world, cfg, instance_dir=inst_dir, progress=on_tour)
        result = mission.run()
    files = write_mission_files(result, out, occ=mission.map, world=world)
    files["roadmap"] = save_prm(mission.prm, out / ROADMAP_FILE)
    files["viewer"] = write_viewer(out, out / VIEWER_FILE, force=True)
    if args.export_map:
        from eace_opt.mapping.map_export import export_maps

        files.update(
            {f"map.{f}": p for f, p in export_maps(mission.map, out, args.export_map).items()}
        )
    m = result.metrics()

    def fmt(x: float | None, unit: str) -> str:
        return "—" if x is None else f"{x:.2f} {unit}"

    con.print(
        f"[bold]{escape(world.name)}[/] {cfg.method} seed {cfg.seed}: stop = {result.stop_reason}, "
        f"{m.final_explored_pct:.1f} % explored, {result.n_tours} tours "
        f"({result.n_flights} flights), mission {m.mission_min:.2f} min, wall {result.wall_s:.1f} s"
    )
    con.print(
        f"t_exp^80 {fmt(m.t_exp80_min, 'min')} · t_exp^95 {fmt(m.t_exp95_min, 'min')} · "
        f"t_comp^95 {fmt(m.t_comp95_s, 's')} · Exp@30 {m.exp_at_30_pct:.1f} %"
    )
    colour = "green" if result.violations == 0 else "red"
    con.print(f"[{colour}]invariants: {result.checks} checks, {result.violations} violations[/]")
    for name, path in files.items():
        con.print(f"  {name:9s} {path}")
    if inst_dir is not None:
        con.print(f"  instances {inst_dir} ({sum(1 for t in result.tours if t.instance_file)})")
    return EXIT_OK if result.violations == 0 else EXIT_FAILED
