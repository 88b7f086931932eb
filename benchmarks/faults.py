"""A grid killed with SIGKILL and resumed, against an uninterrupted run: ``faults.md``.

Runs one 12-mission grid of ``eace experiment`` (Env 3 × UAV-only, TERRA × seeds 0-5, a few
tours per mission, ``--jobs 2``) twice into ``--out``:

- ``reference/``: straight through;
- ``killed/``: started, then killed with SIGKILL ``--kills`` times and resumed with
  ``--resume`` after each kill, until a last resume finishes it. Each kill waits for 1 or 2
  more missions to finish, then a further 0-2 s (drawn from ``--seed``), so it lands
  mid-mission, mid-write or between missions. The signal goes to the whole process group
  (the command and its worker processes), as when a machine stops.

After each kill it records the missions finished (folders with their ``done.json``), the
folders left in the staging area (missions caught while writing their files; a mission keeps
its results in memory until it writes them), and anything half-written outside the staging
area; after the next invocation, how many of the finished missions were run again (a re-run
rewrites the marker). At the end it compares the two ``runs.csv`` in every column that does
not carry a measured time. It writes ``--report`` (Markdown) and a CSV beside it, with a table
of the other fault cases and the test that covers each. The report counts missions; it is
not a speed benchmark and states no times, so it may run on a shared machine::

    .venv/bin/python benchmarks/faults.py
"""

from __future__ import annotations

import argparse
import csv
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from eace_opt.atomic import atomic_open, atomic_write_text
from eace_opt.exploration.resume import MARKER, STAGING

HERE = Path(__file__).resolve().parent
EACE = str(Path(sys.executable).with_name("eace"))
CLOCKS = {"wall_s", "cpu_s", "mission_min", "t_exp50_min", "t_exp80_min", "t_exp95_min"}
CLOCKS |= {"t_comp95_s"}
"""``runs.csv`` columns that carry measured time (they differ between any two runs)."""

CASES = [
    (
        "SIGINT during a grid (this process)",
        "exit 130, one line with the resume command; nothing half-written; resume finishes, "
        "finished missions not re-run",
        "tests/faults/test_signals.py::test_sigint_stops_the_grid_and_resume_finishes_it",
    ),
    (
        "SIGTERM during a grid on 2 local worker processes",
        "exit 143, every worker process gone, nothing half-written, finished missions kept",
        "tests/faults/test_signals.py::test_sigterm_stops_the_local_worker_processes",
    ),
    (
        "SIGTERM during a grid on a Dask cluster (scheduler + 2 workers on 127.0.0.1)",
        "exit 143, the grid's tasks cancelled on the scheduler, finished missions kept",
        "tests/faults/test_dask_cluster.py::test_sigterm_cancels_the_grid_on_the_cluster",
    ),
    (
        "file-size limit (RLIMIT_FSIZE, EFBIG) during a mission's writes",
        "one error naming the file, earlier mission kept, resume completes without re-running it",
        "tests/faults/test_write_errors.py::"
        "test_a_file_size_limit_stops_the_grid_and_resume_completes",
    ),
    (
        "disk full (ENOSPC) on a mission file / on runs.csv",
        "exit 2, one line naming the file and the resume command; resume completes",
        "tests/faults/test_write_errors.py::test_a_full_disk_is_one_line_and_resume_completes",
    ),
    (
        "atomic writer: EFBIG and ENOSPC name the target file, no temporary file left",
        "the OSError names the file written, not its temporary",
        "tests/test_atomic.py::test_a_write_over_a_file_size_limit_names_the_target, "
        "tests/test_atomic.py::test_a_full_disk_names_the_target",
    ),
    (
        "a Dask worker killed by its process id mid-mission (real cluster on 127.0.0.1)",
        "the grid completes, same runs.csv (non-time columns) as a sequential run",
        "tests/faults/test_dask_cluster.py::test_a_worker_killed_mid_mission_changes_no_result",
    ),
    (
        "--resume with other parameters / another package version",
        "exit 2, one line naming done.json and the field; nothing run or changed",
        "tests/faults/test_resume.py::test_resume_refuses_other_parameters_in_one_line, "
        "tests/faults/test_resume.py::test_resume_refuses_another_package_version",
    ),
]


@dataclass
class Kill:
    """What one SIGKILL left, and what the next invocation did with it."""

    kill: int
    wait_for: int
    extra_delay_s: float
    finished_before_kill: int
    staged: int
    half_written_outside_staging: int
    rerun_after: int = 0
    kept_after: int = 0


def grid_argv(out: Path, tours: int, jobs: int) -> list[str]:
    """The ``eace experiment`` command of the grid."""
    return [
        EACE,
        "experiment",
        "--envs",
        "3",
        "--methods",
        "uav-only,terra",
        "--seeds",
        "6",
        "--max-tours",
        str(tours),
        "--jobs",
        str(jobs),
        "--out",
        str(out),
    ]


def markers(out: Path) -> dict[str, tuple[bytes, int]]:
    """Each finished mission's marker: bytes and modification time (a re-run changes them)."""
    return {
        str(p.parent.relative_to(out)): (p.read_bytes(), p.stat().st_mtime_ns)
        for p in out.glob(f"env*/*/seed*/{MARKER}")
    }


def staged(out: Path) -> int:
    """Missions caught while writing: their folders in the staging area."""
    return len(list(out.glob(f"{STAGING}/*/env*/*/seed*")))


def half_written(out: Path) -> int:
    """Files or mission folders outside the staging area that are not complete."""
    stage = out / STAGING
    temps = [p for p in out.rglob(".*tmp*") if stage not in p.parents]
    partial = [p for p in out.glob("env*/*/seed*") if not (p / MARKER).exists()]
    return len(temps) + len(partial)


def _wait_group_gone(pgid: int) -> None:
    while True:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.05)


def kill_after(argv: list[str], out: Path, wait_for: int, delay_s: float, log: Path) -> bool:
    """Run ``argv``; once ``wait_for`` more missions are finished and ``delay_s`` later, SIGKILL
    its process group. ``False`` when it finished before."""
    start = len(markers(out)) if out.exists() else 0
    with log.open("ab") as fh:
        proc = subprocess.Popen(argv, stdout=fh, stderr=fh, start_new_session=True)
    while proc.poll() is None and len(markers(out)) < start + wait_for:
        time.sleep(0.02)
    time.sleep(delay_s)
    if proc.poll() is not None:
        return False
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    _wait_group_gone(proc.pid)
    return True


def comparable(path: Path) -> list[dict[str, str]]:
    """``runs.csv`` rows without the time columns."""
    with path.open(newline="") as fh:
        return [{k: v for k, v in r.items() if k not in CLOCKS} for r in csv.DictReader(fh)]


def run(args: argparse.Namespace) -> tuple[list[Kill], dict[str, object]]:
    """The reference run, the killed-and-resumed run and their comparison."""
    if args.out.exists():
        shutil.rmtree(args.out)
    args.out.mkdir(parents=True)
    log = args.out / "commands.log"
    ref, killed = args.out / "reference", args.out / "killed"
    with log.open("ab") as fh:
        subprocess.run(grid_argv(ref, args.max_tours, args.jobs), stdout=fh, stderr=fh, check=True)
    rng = random.Random(args.seed)
    kills: list[Kill] = []
    snapshots: list[dict[str, tuple[bytes, int]]] = []
    argv = grid_argv(killed, args.max_tours, args.jobs)
    for k in range(1, args.kills + 1):
        wait_for, delay = rng.randint(1, 2), round(rng.uniform(0.0, 2.0), 2)
        command = argv if k == 1 else [*argv, "--resume"]
        if not kill_after(command, killed, wait_for, delay, log):
            raise SystemExit(f"the grid finished before kill {k}; use more missions")
        now = markers(killed)
        if kills:
            _account(kills[-1], snapshots[-1], now)
        kills.append(Kill(k, wait_for, delay, len(now), staged(killed), half_written(killed)))
        snapshots.append(now)
    with log.open("ab") as fh:
        final = subprocess.run([*argv, "--resume"], stdout=fh, stderr=fh)
    _account(kills[-1], snapshots[-1], markers(killed))
    ref_rows, got_rows = comparable(ref / "runs.csv"), comparable(killed / "runs.csv")
    summary: dict[str, object] = {
        "final_exit": final.returncode,
        "missions": len(got_rows),
        "runs_equal": ref_rows == got_rows,
        "columns": [c for c in (ref_rows[0] if ref_rows else {})],
        "half_written_at_end": half_written(killed) + staged(killed),
        "staging_left": (killed / STAGING).exists(),
    }
    return kills, summary


def _account(kill: Kill, finished: dict, after: dict) -> None:
    """How many of the missions finished at ``kill`` the next invocation kept / re-ran."""
    kill.kept_after = sum(1 for key, mark in finished.items() if after.get(key) == mark)
    kill.rerun_after = len(finished) - kill.kept_after


def uptime() -> str:
    """The machine's ``uptime`` line (its load averages go into the report)."""
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def write_report(kills: Sequence[Kill], summary: dict, args: argparse.Namespace) -> None:
    """``faults.md`` and ``faults.csv``."""
    fields = [k for k in asdict(kills[0]) if k != "extra_delay_s"]
    with atomic_open(args.report.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(fields)
        for k in kills:
            w.writerow([getattr(k, f) for f in fields])
    argv = " ".join(sys.argv[1:])
    lines = [
        "# Faults: a grid killed with SIGKILL and resumed",
        "",
        f"Generated by `benchmarks/faults.py{' ' + argv if argv else ''}` (seed {args.seed}). "
        "The grid: `eace experiment --envs 3 --methods uav-only,terra --seeds 6 "
        f"--max-tours {args.max_tours} --jobs {args.jobs}`, 12 missions. It ran once straight "
        f"through and once killed {len(kills)} times with SIGKILL (the whole process group: "
        "the command and its workers) and resumed with `--resume` after each kill. Kill k waits "
        "until 1 or 2 more missions are finished, then a further random delay (seeded), so it "
        "lands anywhere in a mission or a write.",
        "",
        "This report counts missions; it is not a speed benchmark and gives no times. "
        f"Machine load: `{summary['uptime_before']}` before, `{summary['uptime_after']}` "
        "after (the grid's two workers are its own load).",
        "",
        "| kill | waited for missions | finished before the kill | caught writing (staging "
        "folders) | half-written outside the staging area | finished ones kept by the next "
        "run | finished ones re-run |",
        "|---|---|---|---|---|---|---|",
    ]
    for k in kills:
        lines.append(
            f"| {k.kill} | {k.wait_for} | {k.finished_before_kill} | {k.staged} | "
            f"{k.half_written_outside_staging} | {k.kept_after} | {k.rerun_after} |"
        )
    equal = "**equal**" if summary["runs_equal"] else "**different**"
    lines += [
        "",
        f"Last resume: exit {summary['final_exit']}, {summary['missions']} missions in "
        f"`runs.csv`; against the uninterrupted run's `runs.csv` the rows are {equal} in every "
        f"non-time column ({', '.join(summary['columns'])}); the time columns "
        f"({', '.join(sorted(CLOCKS))}) are measured and differ between any two runs. "
        f"Half-written files or staging folders left at the end: "
        f"{summary['half_written_at_end']}.",
        "",
        "A mission running at a kill has no marker yet: the next run removes whatever it left "
        f"in the staging area and runs it again, which is the only work a kill costs (at most "
        f"`--jobs {args.jobs}` missions per kill; a mission keeps its results in memory until "
        "it writes them, so these runs are not counted here). A re-run of a finished mission "
        "would rewrite its marker; the last column counts those.",
        "",
        "## The other fault cases and their tests",
        "",
        "| case | what is checked | test |",
        "|---|---|---|",
        *(f"| {case} | {checked} | `{test}` |" for case, checked, test in CASES),
        "",
    ]
    atomic_write_text(args.report, "\n".join(lines))


def main(argv: Sequence[str] | None = None) -> int:
    """Run both grids, compare, write the report."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--out", type=Path, default=HERE.parent / "runs" / "faults")
    p.add_argument("--report", type=Path, default=HERE / "results" / "faults.md")
    p.add_argument("--seed", type=int, default=0, help="seeds the kill moments")
    p.add_argument("--kills", type=int, default=5)
    p.add_argument("--max-tours", type=int, default=3)
    p.add_argument("--jobs", type=int, default=2)
    args = p.parse_args(argv)
    before = uptime()
    kills, summary = run(args)
    summary.update(uptime_before=before, uptime_after=uptime())
    write_report(kills, summary, args)
    print(f"{args.report} written; runs.csv equal: {summary['runs_equal']}")
    return 0 if summary["runs_equal"] and summary["final_exit"] == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
