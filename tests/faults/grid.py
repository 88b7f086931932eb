"""What the fault tests share: a tiny grid, its files, and a signal sent mid-grid."""

from __future__ import annotations

import csv
import os
import threading
import time
from pathlib import Path

from eace_opt.exploration.resume import MARKER, STAGING

CLOCKS = {"wall_s", "cpu_s", "mission_min", "t_exp50_min", "t_exp80_min", "t_exp95_min"}
CLOCKS |= {"t_comp95_s"}
"""Columns that carry measured time (they differ between any two runs)."""


def grid_argv(out: Path, seeds: int, *extra: str, tours: int = 1) -> list[str]:
    """``eace experiment`` on Env 3, UAV-only, ``tours``-tour missions."""
    argv = ["experiment", "--envs", "3", "--methods", "uav-only", "--seeds", str(seeds)]
    return [*argv, "--max-tours", str(tours), "--out", str(out), *extra]


def rows(path: Path) -> list[dict[str, str]]:
    """The rows of a ``runs.csv`` without the time columns."""
    with open(path, newline="") as fh:
        return [{k: v for k, v in r.items() if k not in CLOCKS} for r in csv.DictReader(fh)]


def markers(out: Path) -> dict[str, tuple[bytes, int]]:
    """Every finished mission's marker: its bytes and modification time (a re-run changes both)."""
    return {
        str(p.parent.relative_to(out)): (p.read_bytes(), p.stat().st_mtime_ns)
        for p in out.glob(f"env*/*/seed*/{MARKER}")
    }


def leftovers(out: Path) -> list[str]:
    """Half-written things: temporary files of atomic writes, the staging area, and mission
    folders without a marker."""
    bad = [str(p) for p in out.rglob(".*tmp*")]
    bad += [str(p) for p in out.glob(STAGING)]
    bad += [str(p) for p in out.glob("env*/*/seed*") if not (p / MARKER).exists()]
    return bad


def signal_after_first_mission(
    out: Path, signum: int, deadline_s: float = 120.0
) -> threading.Thread:
    """A thread that sends ``signum`` to this process once a mission of ``out`` is finished
    (or at the deadline, so a test never hangs)."""

    def wait_and_send() -> None:
        t0 = time.monotonic()
        while not markers(out) and time.monotonic() - t0 < deadline_s:
            time.sleep(0.02)
        os.kill(os.getpid(), signum)

    thread = threading.Thread(target=wait_and_send, daemon=True)
    thread.start()
    return thread


def one_line(err: str) -> str:
    """The single line of a command's stderr (fails when there are more)."""
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    return lines[0]
