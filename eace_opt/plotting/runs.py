"""Exploration runs with their figures: the data writers of :mod:`eace_opt.exploration` plus
each mission's top view and the grid's coverage figure.

The CLI (and the benchmark scripts) call these; the exploration package itself never draws.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from eace_opt.executors import Executor
from eace_opt.exploration import experiment
from eace_opt.exploration.outputs import write_mission_outputs
from eace_opt.exploration.records import MissionResult
from eace_opt.plotting.exploration import write_coverage_figure, write_topview

__all__ = ["run_experiment", "write_mission_files", "write_tables_and_figure"]


def write_mission_files(
    result: MissionResult, out_dir: str | Path, *, occ: Any = None, world: Any = None
) -> dict[str, Path]:
    """:func:`~eace_opt.exploration.outputs.write_mission_outputs` plus ``topview.png``."""
    paths = write_mission_outputs(result, out_dir, occ=occ, world=world)
    if occ is None:
        return paths
    top = write_topview(
        result,
        occ,
        Path(out_dir) / "topview.png",
        start_xy=None if world is None else world.start_xy,
    )
    return {
        "coverage": paths["coverage"],
        "tours": paths["tours"],
        "topview": top,
        "map": paths["map"],
    }


def write_tables_and_figure(
    out: str | Path,
    runs: Sequence[Mapping[str, Any]],
    envs: Sequence[int | str],
    methods: Sequence[str],
    horizon_s: float = 1800.0,
) -> dict[str, Path]:
    """Write ``runs.csv``, Table II/III (Markdown + CSV) and ``coverage.png``."""
    out = Path(out)
    files = experiment.write_tables(out, runs, envs, methods)
    panels = {
        f"Env {e}": experiment.coverage_curves(out, runs, e, methods, horizon_s=horizon_s)
        for e in envs
    }
    files["coverage"] = write_coverage_figure(panels, out / "coverage.png")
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
    executor: Executor | None = None,
    on_failed: Callable[[dict[str, Any], int, int], None] | None = None,
    resume: bool = False,
    on_kept: Callable[[int, int], None] | None = None,
) -> experiment.ExperimentResult:
    """:func:`eace_opt.exploration.experiment.run_experiment` writing the figures too."""
    return experiment.run_experiment(
        envs,
        methods,
        seeds,
        out,
        jobs=jobs,
        overrides=overrides,
        on_done=on_done,
        progress=progress,
        executor=executor,
        on_failed=on_failed,
        resume=resume,
        on_kept=on_kept,
        mission_writer=write_mission_files,
        summary_writer=write_tables_and_figure,
    )
