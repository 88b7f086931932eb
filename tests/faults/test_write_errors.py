"""A write that fails (a file-size limit, a full disk) stops the grid with one line naming the
file, keeps every mission finished before it, leaves nothing half-written, and a later resume
completes the grid."""

from __future__ import annotations

import errno
import os
import signal
from pathlib import Path

import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main
from eace_opt.exploration.experiment import run_experiment
from eace_opt.exploration.resume import GridWriteError

from .grid import grid_argv, leftovers, markers, one_line, rows

resource = pytest.importorskip("resource")

GRID = ([3], ["uav-only"], [0, 1])
ONE_TOUR = {"max_tours": 1}


def test_a_file_size_limit_stops_the_grid_and_resume_completes(tmp_path: Path) -> None:
    out = tmp_path / "out"
    old = resource.getrlimit(resource.RLIMIT_FSIZE)
    handler = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)

    def limit_files(row: dict, k: int, n: int) -> None:  # after the first mission: 4 KB
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, old[1]))

    try:
        with pytest.raises(GridWriteError) as err:
            run_experiment(*GRID, out, overrides=ONE_TOUR, on_done=limit_files)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, old)
        signal.signal(signal.SIGXFSZ, handler)
    message = str(err.value)
    assert message.startswith(f"{out / 'env3' / 'uav-only' / 'seed1'}/")
    assert "File too large; 1 of 2 missions finished and kept" in message
    assert leftovers(out) == []
    kept = markers(out)
    assert list(kept) == ["env3/uav-only/seed0"]
    res = run_experiment(*GRID, out, overrides=ONE_TOUR, resume=True)
    assert res.kept == 1 and markers(out)["env3/uav-only/seed0"] == kept["env3/uav-only/seed0"]
    assert [r["seed"] for r in rows(out / "runs.csv")] == ["0", "1"]


def _disk_full_for(monkeypatch: pytest.MonkeyPatch, part: str) -> None:
    """``os.fsync`` fails with ENOSPC for the files whose path holds ``part``."""
    real = os.fsync

    def fsync(fd: int) -> None:
        if part in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)


@pytest.mark.parametrize(
    ("part", "seeds", "named", "finished"),
    [
        ("seed1", 2, "env3/uav-only/seed1/coverage.csv", "1 of 2"),
        (".runs.csv", 1, "runs.csv", "1 of 1"),
    ],
    ids=["mission-file", "grid-table"],
)
def test_a_full_disk_is_one_line_and_resume_completes(
    part: str,
    seeds: int,
    named: str,
    finished: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "out"
    with monkeypatch.context() as patch:
        _disk_full_for(patch, part)
        assert main(grid_argv(out, seeds)) == 2
    line = one_line(capsys.readouterr().err)
    assert line.startswith(f"eace: error: {out / named}: No space left on device; {finished}")
    assert line.endswith(" --resume") and leftovers(out) == []
    kept = markers(out)
    assert main(line.split("resume with: ")[1].split()[1:]) == 0
    assert {k: markers(out)[k] for k in kept} == kept
    assert len(rows(out / "runs.csv")) == seeds
