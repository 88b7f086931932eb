"""The paper's experiments: environments × methods × seeds, tables and the coverage figure.

:func:`run_one` runs one mission and writes its folder (see
:mod:`eace_opt.exploration.outputs`); :func:`run_experiment` runs a grid on a process pool and
writes ``runs.csv`` (one row per mission), ``table2.{md,csv}`` (our method per environment,
shaped like the paper's Table II), ``table3.{md,csv}`` (the three methods, Table III) and
``experiment.json`` (grid, jobs, wall time). Each mission of a grid is finished only once its
folder holds the marker ``done.json`` (:mod:`eace_opt.exploration.resume`); with
``resume=True`` the finished missions are kept and only the others run, and the tables are
rebuilt from every mission of the grid. A failed write stops the grid with
:class:`~eace_opt.exploration.resume.GridWriteError`, keeping what was finished. Figures are
not drawn here: the runners take writers (defaults write data only), and
:mod:`eace_opt.plotting.runs` passes ones that add each mission's top view and the coverage
figure.
"""

from __future__ import annotations

import csv
import importlib
import itertools
import json
import os
import tempfile
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from eace_opt.atomic import atomic_open, atomic_write_text
from eace_opt.executors import Executor, TaskFailure, make_executor, pack_folder, unpack_folder
from eace_opt.exploration.config import METHODS, MissionConfig
from eace_opt.exploration.grid_worlds import (
    FileWorld,
    GridWorld,
    grid_config,
    grid_name,
    grid_world,
)
from eace_opt.exploration.metrics import mean_sd, read_trace_csv, trace_on_grid
from eace_opt.exploration.mission import Mission
from eace_opt.exploration.outputs import write_mission_outputs
from eace_opt.exploration.records import MissionResult
from eace_opt.exploration.resume import (
    MARKER,
    STAGING,
    GridWriteError,
    clear_staging,
    clear_stale_temps,
    publish,
    read_finished,
    write_marker,
)
from eace_opt.exploration.worlds import ENV_NAMES
from eace_opt.solvers.registry import available_solvers

__all__ = [
    "ExperimentResult",
    "count_finished",
    "coverage_curves",
    "finished_rows",
    "format_cell",
    "grid_keys",
    "mission_config",
    "mission_params",
    "read_runs_csv",
    "run_experiment",
    "run_one",
    "table2_rows",
    "table3_rows",
    "write_tables",
]

MissionWriter = Callable[..., dict[str, Path]]
"""``writer(result, folder, occ=final_map, world=world)`` writes one mission's folder."""
SummaryWriter = Callable[
    [str | Path, Sequence[Mapping[str, Any]], Sequence[int | str], Sequence[str]], dict[str, Path]
]
"""``writer(out, runs, envs, methods)`` writes the grid's tables (and figures)."""

RUN_FIELDS = [
    "env",
    "method",
    "seed",
    "t_exp50_min",
    "t_exp80_min",
    "t_exp95_min",
    "t_comp95_s",
    "n_tours",
    "n_flights",
    "exp_at_30_pct",
    "final_explored_pct",
    "mission_min",
    "checks",
    "violations",
    "stop_reason",
    "wall_s",
    "cpu_s",
    "dir",
]


def run_dir(out: str | Path, env: GridWorld, method: str, seed: int) -> Path:
    """Folder of one mission inside an experiment folder (``env1``, ..., ``lab``, or a file
    world's label)."""
    return Path(out) / grid_name(env) / method / f"seed{seed}"


def _env_order(env: GridWorld) -> tuple[int, str]:
    """Built-in worlds in their order, then file worlds by name."""
    name = grid_name(env)
    return (ENV_NAMES.index(name), "") if name in ENV_NAMES else (len(ENV_NAMES), name)


SUMMARY_FILES = (
    "runs.csv",
    "table2.md",
    "table2.csv",
    "table3.md",
    "table3.csv",
    "coverage.png",
    "experiment.json",
)
"""The grid-level files (their stale temporary files are removed before a run)."""


def mission_config(
    env: GridWorld, method: str, seed: int, overrides: Mapping[str, Any] | None = None
) -> MissionConfig:
    """The configuration one mission of a grid runs with (the world's scenario applied; a
    file world's voxel size too)."""
    cfg = MissionConfig(method=method, seed=int(seed), **dict(overrides or {}))
    return grid_config(env, cfg)


def mission_params(
    env: GridWorld, method: str, seed: int, overrides: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """What decides a mission, as its marker records it: world, method, seed, full config
    (and, for a file world, its file and geometry options)."""
    cfg = mission_config(env, method, seed, overrides)
    params = {"env": grid_name(env), "method": method, "seed": int(seed), "config": cfg.to_dict()}
    if isinstance(env, FileWorld):
        params["world"] = env.describe()
    return params


def run_one(
    env: GridWorld,
    method: str,
    seed: int,
    out: str | Path,
    overrides: Mapping[str, Any] | None = None,
    *,
    save_instances: bool = True,
    writer: MissionWriter = write_mission_outputs,
) -> dict[str, Any]:
    """Run one mission and write its folder with ``writer``; returns the row of ``runs.csv``."""
    world = grid_world(env)
    cfg = mission_config(env, method, seed, overrides)
    folder = run_dir(out, env, method, seed)
    inst_dir = folder / "instances" if save_instances and method == "ours" else None
    mission = Mission(world, cfg, instance_dir=inst_dir)
    result = mission.run()
    writer(result, folder, occ=mission.map, world=world)
    return run_row(result, env, method, seed, folder.relative_to(Path(out)))


def run_row(
    result: MissionResult, env: GridWorld, method: str, seed: int, folder: Path
) -> dict[str, Any]:
    """The ``runs.csv`` row of one finished mission (``folder`` relative to the grid's)."""
    m = result.metrics()
    return {
        "env": grid_name(env),
        "method": method,
        "seed": int(seed),
        "t_exp50_min": m.t_exp50_min,
        "t_exp80_min": m.t_exp80_min,
        "t_exp95_min": m.t_exp95_min,
        "t_comp95_s": m.t_comp95_s,
        "n_tours": m.n_tours,
        "n_flights": result.n_flights,
        "exp_at_30_pct": m.exp_at_30_pct,
        "final_explored_pct": m.final_explored_pct,
        "mission_min": m.mission_min,
        "checks": result.checks,
        "violations": result.violations,
        "stop_reason": result.stop_reason,
        "wall_s": result.wall_s,
        "cpu_s": result.cpu_s,
        "dir": str(folder),
    }


def _preload() -> None:
    """Import the whole pipeline (and register the solvers) before workers are forked, so
    every mission of a grid runs the same code."""
    for name in (
        "eace_opt.exploration.mission",
        "eace_opt.exploration.outputs",
        "eace_opt.mapping.frontiers",
        "eace_opt.mapping.gain",
        "eace_opt.mapping.gain_cache",
        "eace_opt.mapping.sensors",
        "eace_opt.roadmap.prm",
        "eace_opt.coupled",
        "eace_opt.coupled.utility",
        "eace_opt.coupled.fallback",
        "eace_opt.coupled.validation",
        "eace_opt.io.coupled_json",
    ):
        importlib.import_module(name)
    available_solvers()


def read_runs_csv(path: str | Path) -> list[dict[str, Any]]:
    """Rows of a ``runs.csv`` with numbers parsed (empty cells become None)."""
    ints = {"seed", "n_tours", "n_flights", "checks", "violations"}
    text = {"env", "method", "stop_reason", "dir"}
    rows = []
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            row: dict[str, Any] = {}
            for k, v in r.items():
                if k in text:
                    row[k] = v
                elif v in ("", None):
                    row[k] = None
                else:
                    row[k] = int(v) if k in ints else float(v)
            rows.append(row)
    return rows


@dataclass(frozen=True)
class WriteFailure:
    """A mission whose files could not be written: the file (as placed in the grid's folder)
    and the system's reason. Returned, not raised, so it travels back from any worker."""

    filename: str
    reason: str


def _placed(exc: OSError, root: Path, out: Path) -> WriteFailure:
    """The failure of a write under ``root`` (staging or a worker's folder) named as in
    ``out``."""
    name = Path(exc.filename or root)
    if name.is_relative_to(root):
        name = out / name.relative_to(root)
    return WriteFailure(str(name), exc.strerror or str(exc))


def _run_task(args: tuple) -> tuple[dict[str, Any], bytes | None] | WriteFailure:
    """One mission of a grid, run in ``staging``: its marker is written last and the folder
    moved into ``out``; returns its row. With ``ship`` (workers that do not see ``out``) the
    mission runs in a temporary folder and comes back packed. An :class:`OSError` is returned
    as a :class:`WriteFailure`."""
    env, method, seed, out, staging, params, overrides, writer, ship = args
    out, staging = Path(out), Path(staging)
    if ship:
        with tempfile.TemporaryDirectory(prefix="eace-mission-") as tmp:
            try:
                row = run_one(env, method, seed, tmp, overrides, writer=writer)
                folder = Path(tmp) / row["dir"]
                write_marker(folder, params, row)
            except OSError as exc:
                return _placed(exc, Path(tmp), out)
            return row, pack_folder(folder)
    try:
        row = run_one(env, method, seed, staging, overrides, writer=writer)
        write_marker(staging / row["dir"], params, row)
        publish(staging / row["dir"], out / row["dir"])
    except OSError as exc:
        return _placed(exc, staging, out)
    return row, None


def _failure_row(failure: TaskFailure) -> dict[str, Any]:
    env, method, seed = failure.key
    return {
        "env": env,
        "method": method,
        "seed": seed,
        "error": failure.error,
        "traceback": failure.traceback,
    }


def grid_keys(
    envs: Sequence[int | str], methods: Sequence[str], seeds: Sequence[int]
) -> list[tuple[int | str, str, int]]:
    """The (env, method, seed) of every mission of a grid, in the order they are sent."""
    return [(e, m, int(s)) for e, m, s in itertools.product(envs, methods, seeds)]


def finished_rows(
    out: str | Path,
    keys: Sequence[tuple[int | str, str, int]],
    overrides: Mapping[str, Any] | None = None,
) -> dict[tuple[int | str, str, int], dict[str, Any]]:
    """The rows of the missions finished in ``out`` with these parameters (the resume check:
    raises :class:`~eace_opt.exploration.resume.ResumeMismatch` for one made differently)."""
    kept = {}
    for key in keys:
        row = read_finished(run_dir(out, *key), mission_params(*key, overrides))
        if row is not None:
            kept[key] = row
    return kept


def count_finished(out: str | Path, keys: Iterable[tuple[int | str, str, int]]) -> int:
    """How many of the missions ``keys`` have a finished folder (a marker) in ``out``."""
    return sum((run_dir(out, *key) / MARKER).exists() for key in keys)


def _dispatch(
    executor: Executor,
    tasks: Sequence[tuple[tuple[int | str, str, int], tuple]],
    out: Path,
    staging: Path,
    on_done: Callable[[dict[str, Any], int, int], None] | None,
    on_failed: Callable[[dict[str, Any], int, int], None] | None,
    stop: Callable[[WriteFailure], GridWriteError],
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Run the missions on ``executor``: rows and failures in (env, method, seed) order. The
    first :class:`WriteFailure` stops the run (the executor stops its workers)."""

    def finished(key: Any, value: Any, k: int, n: int) -> None:
        if isinstance(value, TaskFailure):
            if on_failed:
                on_failed(_failure_row(value), k, n)
            return
        if isinstance(value, WriteFailure):
            raise stop(value)
        row, blob = value
        if blob is not None:
            try:
                unpack_folder(blob, staging / row["dir"])
                publish(staging / row["dir"], out / row["dir"])
            except OSError as exc:
                raise stop(_placed(exc, staging, out)) from exc
        if on_done:
            on_done(row, k, n)

    outcome = executor.run(_run_task, tasks, finished)
    runs = [value[0] for value in outcome.results.values() if isinstance(value, tuple)]
    return runs, [_failure_row(f) for f in outcome.failures]


@dataclass
class ExperimentResult:
    """Rows of every mission and the files written; ``kept``: missions finished before, not
    run again."""

    runs: list[dict[str, Any]]
    files: dict[str, Path] = field(default_factory=dict)
    wall_s: float = 0.0
    failures: list[dict[str, Any]] = field(default_factory=list)
    kept: int = 0


def format_cell(values: Iterable[float | None], digits: int = 2, n_total: int | None = None) -> str:
    """``mean ± sd`` of the values that exist; ``—`` when none; ``(k/n)`` when only some."""
    vals = list(values)
    mean, sd, k = mean_sd(vals)
    if mean is None:
        return "—"
    cell = f"{mean:.{digits}f} ± {sd:.{digits}f}"
    n = len(vals) if n_total is None else n_total
    if k < n:
        cell += f" ({k}/{n})"
    return cell


def _select(
    runs: Sequence[Mapping[str, Any]], env: GridWorld, method: str
) -> list[Mapping[str, Any]]:
    name = grid_name(env)
    return [r for r in runs if grid_name(r["env"]) == name and r["method"] == method]


def table2_rows(runs: Sequence[Mapping[str, Any]], envs: Sequence[int | str]) -> list[list[str]]:
    """Table II: our method per environment (t_exp^80, t_exp^95, t_comp^95, N_tours)."""
    rows = [["Env", "t_exp^80% (min)", "t_exp^95% (min)", "t_comp^95% (s)", "N_tours"]]
    for env in envs:
        rs = _select(runs, env, "ours")
        if not rs:
            continue
        rows.append(
            [
                grid_name(env),
                format_cell([r["t_exp80_min"] for r in rs]),
                format_cell([r["t_exp95_min"] for r in rs]),
                format_cell([r["t_comp95_s"] for r in rs]),
                format_cell([r["n_tours"] for r in rs], digits=1),
            ]
        )
    return rows


def table3_rows(
    runs: Sequence[Mapping[str, Any]], envs: Sequence[int | str], methods: Sequence[str]
) -> list[list[str]]:
    """Table III: per method t_exp^80, t_exp^95, Exp@30 (when 95 % is missed) and N_tours."""
    head = ["Env"]
    for m in methods:
        head += [f"{m} t_exp^80% (min)", f"{m} t_exp^95% (min)", f"{m} Exp@30 (%)", f"{m} N_tours"]
    rows = [head]
    for env in envs:
        row = [grid_name(env)]
        for m in methods:
            rs = _select(runs, env, m)
            missed = [r["exp_at_30_pct"] for r in rs if r["t_exp95_min"] in (None, "")]
            row += [
                format_cell([r["t_exp80_min"] for r in rs]),
                format_cell([r["t_exp95_min"] for r in rs]),
                format_cell(missed, digits=1, n_total=len(rs)) if missed else "—",
                format_cell([r["n_tours"] for r in rs], digits=1),
            ]
        rows.append(row)
    return rows


def markdown_table(rows: Sequence[Sequence[str]]) -> str:
    """GitHub-flavoured Markdown of a header row plus body rows."""
    head, *body = rows
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in body]
    return "\n".join(lines) + "\n"


def _write_csv(rows: Sequence[Sequence[str]], path: Path) -> None:
    with atomic_open(path, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)


def coverage_curves(
    out: str | Path,
    runs: Sequence[Mapping[str, Any]],
    env: int | str,
    methods: Sequence[str],
    *,
    horizon_s: float = 1800.0,
    step_s: float = 5.0,
) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Mean and sd of explored % over mission time for each method of one environment."""
    grid = np.arange(0.0, horizon_s + step_s / 2, step_s)
    curves = {}
    for m in methods:
        rs = _select(runs, env, m)
        if not rs:
            continue
        ys = np.array(
            [
                100.0 * trace_on_grid(read_trace_csv(Path(out) / r["dir"] / "coverage.csv"), grid)
                for r in rs
            ]
        )
        sd = ys.std(axis=0, ddof=1) if len(ys) > 1 else np.zeros(len(grid))
        curves[m] = (grid / 60.0, ys.mean(axis=0), sd)
    return curves


def write_tables(
    out: str | Path,
    runs: Sequence[Mapping[str, Any]],
    envs: Sequence[int | str],
    methods: Sequence[str],
) -> dict[str, Path]:
    """Write ``runs.csv`` and Table II/III (Markdown + CSV)."""
    out = Path(out)
    files: dict[str, Path] = {}
    runs = sorted(runs, key=lambda r: (_env_order(r["env"]), str(r["method"]), int(r["seed"])))
    files["runs"] = out / "runs.csv"
    with atomic_open(files["runs"], "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=RUN_FIELDS)
        w.writeheader()
        for r in runs:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in RUN_FIELDS})
    for name, rows in (
        ("table2", table2_rows(runs, envs)),
        ("table3", table3_rows(runs, envs, methods)),
    ):
        files[f"{name}_md"] = out / f"{name}.md"
        atomic_write_text(files[f"{name}_md"], markdown_table(rows))
        files[f"{name}_csv"] = out / f"{name}.csv"
        _write_csv(rows, files[f"{name}_csv"])
    return files


def run_experiment(
    envs: Sequence[int | str],
    methods: Sequence[str],
    seeds: Sequence[int],
    out: str | Path,
    *,
    jobs: int = 1,
    overrides: Mapping[str, Any] | None = None,
    on_done: Callable[[dict[str, Any], int, int], None] | None = None,
    progress: Callable[[int, int], None] | None = None,
    mission_writer: MissionWriter = write_mission_outputs,
    summary_writer: SummaryWriter = write_tables,
    executor: Executor | None = None,
    on_failed: Callable[[dict[str, Any], int, int], None] | None = None,
    resume: bool = False,
    on_kept: Callable[[int, int], None] | None = None,
) -> ExperimentResult:
    """Run every (env, method, seed) mission, ``jobs`` at a time, and write the summaries.

    ``progress`` follows the computation of a world's explorable set (when not cached);
    ``mission_writer`` writes each mission's folder, ``summary_writer`` the grid's tables.
    ``executor`` runs the missions (default: in this process, or ``jobs`` local processes);
    ``on_done(row, k, n)`` and ``on_failed(failure, k, n)`` are called as missions finish. A
    failed mission is left out of the tables and listed in ``failures`` and
    ``experiment.json``.

    With ``resume`` the missions already finished in ``out`` with the same parameters and
    package version are kept (``on_kept(kept, total)`` is told how many) and the others run;
    one made differently raises :class:`~eace_opt.exploration.resume.ResumeMismatch` before
    any work. A write that fails raises :class:`~eace_opt.exploration.resume.GridWriteError`
    once the workers are stopped; a stop (Ctrl-C, SIGTERM) goes on as it came. Either way the
    finished missions stay and nothing half-written is left.
    """
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method {m!r}; expected one of {', '.join(METHODS)}")
    out = Path(out)
    keys = grid_keys(envs, methods, seeds)
    params = {key: mission_params(*key, overrides) for key in keys}
    kept = finished_rows(out, keys, overrides) if resume else {}
    if on_kept:
        on_kept(len(kept), len(keys))
    try:
        out.mkdir(parents=True, exist_ok=True)
        clear_staging(out)
        clear_stale_temps(out, SUMMARY_FILES)
        grid: dict[str, Any] = {
            "envs": [grid_name(e) for e in envs],
            "methods": list(methods),
            "seeds": [int(s) for s in seeds],
        }
        files_ = {e.label: e.describe() for e in envs if isinstance(e, FileWorld)}
        if files_:
            grid["worlds"] = files_
        atomic_write_text(
            out / "experiment.json", json.dumps({"status": "running", **grid}, indent=1)
        )
    except OSError as exc:
        raise GridWriteError(_write_message(exc, out, kept, keys)) from exc
    _preload()
    for e in envs:  # build and cache each world once before the workers need it
        grid_world(e, progress=progress)
    executor = executor or make_executor(jobs)
    ship = not executor.shares_files
    staging = out / STAGING / uuid.uuid4().hex[:12]
    tasks = [
        (
            key,
            (
                *key,
                str(out),
                str(staging),
                params[key],
                dict(overrides or {}),
                mission_writer,
                ship,
            ),
        )
        for key in keys
        if key not in kept
    ]

    def stop(failure: WriteFailure) -> GridWriteError:
        return GridWriteError(
            f"{failure.filename}: {failure.reason}; "
            f"{count_finished(out, keys)} of {len(keys)} missions finished and kept"
        )

    t0 = time.perf_counter()
    try:
        runs, failures = _dispatch(executor, tasks, out, staging, on_done, on_failed, stop)
    finally:
        clear_staging(out)
    wall = time.perf_counter() - t0
    order = {(grid_name(e), m, s): k for k, (e, m, s) in enumerate(keys)}
    runs = sorted(
        [*kept.values(), *runs], key=lambda r: order[(grid_name(r["env"]), r["method"], r["seed"])]
    )
    try:
        names = [e.label if isinstance(e, FileWorld) else e for e in envs]
        files = summary_writer(out, runs, names, list(methods))
        files["experiment"] = out / "experiment.json"
        atomic_write_text(
            files["experiment"],
            json.dumps(
                {
                    "status": "finished",
                    **grid,
                    "jobs": int(jobs),
                    **executor.describe(),
                    "kept": len(kept),
                    "wall_s": wall,
                    "failures": failures,
                    "load_avg_at_end": list(os.getloadavg()),
                },
                indent=1,
            ),
        )
    except OSError as exc:
        raise GridWriteError(_write_message(exc, out, kept, keys)) from exc
    return ExperimentResult(runs=runs, files=files, wall_s=wall, failures=failures, kept=len(kept))


def _write_message(
    exc: OSError, out: Path, kept: Mapping[Any, Any], keys: Sequence[tuple[int | str, str, int]]
) -> str:
    """One line for a failed grid-level write: the file, the reason, what is kept."""
    where = exc.filename or out
    return (
        f"{where}: {exc.strerror or exc}; "
        f"{count_finished(out, keys) if out.is_dir() else len(kept)} of {len(keys)} "
        "missions finished and kept"
    )
