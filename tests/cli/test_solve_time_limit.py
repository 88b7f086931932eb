"""``eace solve --time-limit``: the limit covers reading and the model's set-up, a model that
cannot fit gets a message (or a one-line refusal without a limit), and SIGINT / SIGTERM during
the model's set-up stop the command with exit 130 / 143 and nothing written."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from eace_opt.cli import main
from eace_opt.cli import solve as solve_cli
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.solvers import fit
from eace_opt.validation import validate

ROOT = Path(__file__).resolve().parents[2]


def _json(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def test_a_model_that_cannot_fit_answers_with_a_message(
    io_data: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fit, "available_memory", lambda: 1000)
    path = io_data / "tiny_euc.oplib"
    code = main(
        ["solve", str(path), "--solver", "milp-gsec", "--time-limit", "30", "--format", "json"]
    )
    assert code == 0
    (row,) = _json(capsys.readouterr().out)
    assert row["status"] == "time_limit" and "GB available" in row["message"]
    assert "--solver grasp" in row["message"]
    inst = read_instance(path)
    assert isinstance(inst, OPInstance) and validate(inst, row["route"]).ok


def test_the_table_prints_the_message_line(
    io_data: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fit, "available_memory", lambda: 1000)
    path = io_data / "tiny_euc.oplib"
    assert main(["solve", str(path), "--solver", "milp-flow", "--time-limit", "30"]) == 0
    out = capsys.readouterr().out
    assert "time_limit" in out and "returned the greedy route" in out


def test_without_a_limit_a_model_too_large_is_refused_in_one_line(
    io_data: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fit, "available_memory", lambda: 1000)
    path = io_data / "tiny_euc.oplib"
    assert main(["solve", str(path), "--solver", "milp-gsec"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("eace: error: milp-gsec on") and "\n" not in err
    assert "use --solver grasp" in err


def test_reading_is_charged_to_the_limit(
    io_data: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    real = solve_cli._read
    monkeypatch.setattr(solve_cli, "_read", lambda p: (real(p)[0], 5.0))  # "took" 5 s
    path = io_data / "tiny_euc.oplib"
    args = ["solve", str(path), "--solver", "greedy", "--format", "json"]
    assert main([*args, "--time-limit", "2"]) == 0
    (row,) = _json(capsys.readouterr().out)
    inst = read_instance(path)
    assert isinstance(inst, OPInstance)
    assert row["status"] == "time_limit" and tuple(row["route"]) == inst.base_route()
    assert main([*args, "--time-limit", "60"]) == 0
    (row,) = _json(capsys.readouterr().out)
    assert row["status"] == "feasible" and "message" not in row


_CHILD = """
import sys, time
import eace_opt.solvers.cutloop as cutloop

def building(*args, **kwargs):
    print("building", flush=True)
    while True:
        time.sleep(0.01)

cutloop.build_gsec = building
from eace_opt.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_the_model_set_up_stops_with_nothing_written(
    io_data: Path, tmp_path: Path, signum: int, code: int
) -> None:
    out = tmp_path / "solutions"
    cmd = [
        sys.executable, "-c", _CHILD, "solve", str(io_data / "tiny_euc.oplib"),
        "--solver", "milp-gsec", "--backend", "highs", "--time-limit", "600",
        "--output", str(out),
    ]  # fmt: skip
    child = subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert child.stdout is not None
    assert child.stdout.readline().strip() == "building"
    child.send_signal(signum)
    _, err = child.communicate(timeout=120)
    assert child.returncode == code, err
    assert f"stopped by {signal.Signals(signum).name}" in err
    assert not out.exists() or not any(out.iterdir())


def test_the_start_up_is_charged_to_the_first_instance_only(
    io_data: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(solve_cli, "startup_seconds", lambda: 5.0)
    path = io_data / "tiny_euc.oplib"
    args = ["solve", str(path), str(path), "--solver", "greedy", "--format", "json"]
    assert main([*args, "--time-limit", "2"]) == 0
    first, second = _json(capsys.readouterr().out)
    assert first["status"] == "time_limit" and second["status"] == "feasible"


def test_start_up_counts_only_in_the_eace_command(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "argv", ["pytest"])
    assert solve_cli.startup_seconds() == 0.0
    monkeypatch.setattr(sys, "argv", ["/usr/bin/eace", "solve"])
    assert isinstance(solve_cli.startup_seconds(), float)
