"""SIGINT and SIGTERM during a grid: the workers stop, the finished missions stay, nothing
half-written is left, and the exit code (130 / 143) comes with the command that resumes.

The grids run in this process; a signal the command does not handle raises
:class:`Unhandled` here (a test failure) instead of ending the test run. The Dask case is in
``test_dask_cluster.py``."""

from __future__ import annotations

import signal
from pathlib import Path

import psutil
import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main

from .grid import grid_argv, leftovers, markers, one_line, rows, signal_after_first_mission


class Unhandled(Exception):
    """A stop signal reached the test's own handler: the command did not handle it."""


@pytest.fixture(autouse=True)
def signals_guarded():
    """SIGINT and SIGTERM raise :class:`Unhandled` unless the command handles them."""

    def unhandled(signum: int, frame: object) -> None:
        raise Unhandled(signal.Signals(signum).name)

    old = {s: signal.signal(s, unhandled) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for s, handler in old.items():
        signal.signal(s, handler)


def _new_children(before: set[int]) -> list[psutil.Process]:
    """Processes started since ``before`` (not multiprocessing's resource tracker, a helper
    of this process that ends with it)."""
    new = [p for p in psutil.Process().children(recursive=True) if p.pid not in before]
    return [p for p in new if "resource_tracker" not in " ".join(p.cmdline())]


def _stopped_grid(
    out: Path, signum: int, capsys: pytest.CaptureFixture[str], *extra: str, seeds: int = 4
) -> str:
    """Run a grid, send ``signum`` once a mission is finished; the stderr line."""
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    argv = grid_argv(out, seeds, *extra, tours=2)
    thread = signal_after_first_mission(out, signum)
    code = main(argv)
    thread.join()
    err = capsys.readouterr().err
    assert code == 128 + signum, err
    _, alive = psutil.wait_procs(_new_children(before), timeout=30)
    assert alive == [], [p.cmdline() for p in alive]  # every worker the grid started is gone
    assert leftovers(out) == []
    assert markers(out)  # the mission finished before the signal is kept
    return err


def test_sigint_stops_the_grid_and_resume_finishes_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    err = _stopped_grid(out, signal.SIGINT, capsys, seeds=3)
    line = one_line(err)
    assert "stopped by SIGINT" in line
    command = line.split("resume with: ")[1]
    assert command.startswith("eace experiment ") and command.endswith(" --resume")
    kept = markers(out)
    assert main(command.split()[1:]) == 0
    assert {k: markers(out)[k] for k in kept} == kept  # finished before: not run again
    assert len(rows(out / "runs.csv")) == 3


def test_sigterm_stops_the_local_worker_processes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    err = _stopped_grid(tmp_path / "out", signal.SIGTERM, capsys, "--jobs", "2", seeds=6)
    line = one_line(err)
    assert "stopped by SIGTERM" in line and line.endswith("--jobs 2 --resume")
