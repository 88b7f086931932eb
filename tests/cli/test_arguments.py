"""Bad arguments of explore, experiment and compare: one line, exit 2, before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from eace_opt.cli import main
from eace_opt.cli._common import clamp_jobs, safe_stem


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any mission, world or comparison started by the command fails the test."""

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("work started although the arguments are bad")

    monkeypatch.setattr("eace_opt.exploration.worlds.make_world", never)
    monkeypatch.setattr("eace_opt.plotting.runs.run_experiment", never)
    monkeypatch.setattr("eace_opt.cli.compare.compare", never)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["explore", "--env", "3", "--seed", "-1"], "--seed: -1 must be an integer >= 0"),
        (["explore", "--env", "3", "--max-tours", "0"], "--max-tours: 0 must be an integer >= 1"),
        (["explore", "--env", "3", "--time-limit", "inf"], "--time-limit: inf must be a finite"),
        (["explore", "--env", "3", "--max-minutes", "-2"], "--max-minutes: -2 must be a finite"),
        (["explore", "--env", "3", "--set", "iterations=-5"], "iterations: must be an integer"),
        (["explore", "--env", "3", "--solver", "nope"], "unknown solver 'nope'"),
        (["experiment", "--envs", ","], "--envs: give at least one environment"),
        (["experiment", "--envs", "4"], "--envs: unknown environment '4'"),
        (["experiment", "--methods", ","], "--methods: give at least one method"),
        (["experiment", "--methods", "ours,best"], "--methods: unknown method 'best'"),
        (["experiment", "--time-limit", "-5"], "--time-limit: -5 must be a finite"),
        (["experiment", "--seeds", "0"], "--seeds: 0 must be an integer >= 1"),
        (["experiment", "--jobs", "0"], "--jobs: 0 must be an integer >= 1"),
        (["experiment", "--set", "alpha=2"], "alpha must be in [0, 1]"),
    ],
)
def test_bad_mission_arguments(
    argv: list[str],
    message: str,
    no_work: None,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main([*argv, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and err.startswith("eace: error:")
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "argv", [["explore", "--env", "3"], ["experiment", "--envs", "3", "--methods", "ours"]]
)
def test_a_run_folder_with_files_is_refused_without_force(
    argv: list[str], no_work: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "coverage.csv").write_text("mine")
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "exists and is not empty (use --force" in err and err.count("\n") == 1
    assert (out / "coverage.csv").read_text() == "mine"
    assert main([*argv, "--out", str(out), "--force"]) == 3
    assert "work started" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--time-limit", "-1"], "--time-limit: -1 must be a finite"),
        (["--seeds", "0"], "--seeds: 0 must be an integer >= 1"),
        (["--jobs", "0"], "--jobs: 0 must be an integer >= 1"),
        (["--solvers", "grasp", "--set", "grasp.alpha=2"], "alpha must be in [0, 1]"),
        (["--solvers", ","], "--solvers: give at least one solver"),
    ],
)
def test_bad_compare_arguments(
    extra: list[str],
    message: str,
    no_work: None,
    io_data: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["compare", str(io_data / "classic_tiny.txt"), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_compare_reference_not_utf8_names_the_file(
    no_work: None, io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ref = tmp_path / "ref.csv"
    ref.write_bytes(b"instance,best_known\n\xff\xfe,3\n")
    argv = ["compare", str(io_data / "classic_tiny.txt"), "--reference", str(ref)]
    assert main(argv) == 2
    assert capsys.readouterr().err == f"eace: error: {ref}: not UTF-8 text\n"


def test_compare_existing_output_is_refused_before_solving(
    no_work: None, io_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "compare.csv").write_text("mine")
    assert main(["compare", str(io_data / "classic_tiny.txt"), "--output", str(out)]) == 2
    assert "compare.csv: file exists (use --force" in capsys.readouterr().err
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(["compare", str(io_data / "classic_tiny.txt"), "--output", str(afile)]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


def test_jobs_are_capped_by_the_work_and_the_cpus(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr("os.cpu_count", lambda: 4)
    assert clamp_jobs(40, 1) == 1
    assert "--jobs 40 reduced to 1 (1 task(s))" in capsys.readouterr().err
    assert clamp_jobs(100000, 50) == 4
    assert "--jobs 100000 reduced to 4 (4 CPU(s))" in capsys.readouterr().err
    assert clamp_jobs(3, 50) == 3
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    ("name", "stem"),
    [("a/b", "a_b"), ("..", "file"), ("\x00", "file"), ("  x ", "x"), ("é ok", "é ok")],
)
def test_safe_stem(name: str, stem: str) -> None:
    assert safe_stem(name, "file") == stem
