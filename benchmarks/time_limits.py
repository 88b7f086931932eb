"""Is ``--time-limit`` kept at every size? ``time_limits.md`` / ``time_limits.csv``.

For one OPLib instance per size (100 to 7397 nodes, gen1, budget 50 %), every registered
single-vehicle solver and every limit (1, 10, 60 s), it runs the whole command

    eace solve INSTANCE --solver S --time-limit L --format json --output TMP

as a user would, and records the wall time of the command (interpreter start, imports,
reading, solving and writing), the child's peak resident memory, the status, the objective,
the bound and any message. A run **passes** when the command returns within
``L + 2 s`` (``+ 10 %`` of ``L`` for limits over 20 s) with either a valid answer (the
route re-checked by :func:`eace_opt.validation.validate`) or a one-line refusal
(``eace: error: ...``, exit 2). A run still going at ``3 L + 60 s`` is killed and fails.

It also measures the start-up cost (``eace solve --help``: interpreter and the imports of
the command, median of 3; ``eace solve`` charges it to the limit) and, in this process, the
time to read each instance (charged too); it records ``uptime`` before and after. The
children run under an address-space limit (``--memory-gb``, default 6, as in the report that
asked for this benchmark).

The data come from ``../shared/benchmarks/op`` beside the repository or ``$EACE_BENCHMARKS``
(the OP folder, as for the other benchmarks); without them, or without an instance of a
size, the run (or that size) is skipped, saying why. Filters: ``--limits``, ``--sizes``,
``--solvers``. Timings need a quiet machine; the load is in the report. The full run takes
about 40 minutes::

    .venv/bin/python benchmarks/time_limits.py
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir
from eace_opt.solvers.registry import available_solvers
from eace_opt.validation import validate

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "time_limits.md"
EACE = str(Path(sys.executable).with_name("eace"))

INSTANCES = {
    100: "oplib/instances/gen1/kroA100-gen1-50.oplib",
    400: "oplib/instances/gen1/rd400-gen1-50.oplib",
    1002: "oplib-large/instances/gen1/pr1002-gen1-50.oplib",
    3038: "oplib-large/instances/gen1/pcb3038-gen1-50.oplib",
    7397: "oplib-large/instances/gen1/pla7397-gen1-50.oplib",
}
"""One instance per size, relative to the OP benchmark folder."""

LIMITS = (1.0, 10.0, 60.0)


def allowed_seconds(limit: float) -> float:
    """The wall time a command with ``--time-limit limit`` may take: ``limit + 2`` s, plus 10 %
    of the limit when it is over 20 s."""
    return limit + 2.0 + (0.1 * limit if limit > 20 else 0.0)


@dataclass
class Row:
    """One command."""

    size: int
    instance: str
    solver: str
    limit_s: float
    allowed_s: float
    wall_s: float
    exit: int
    outcome: str
    """``answer``, ``refusal``, ``invalid``, ``killed`` or ``error``."""
    status: str
    runtime_s: float | None
    objective: float | None
    bound: float | None
    peak_rss_mb: float
    passed: bool
    message: str


def uptime() -> str:
    """The output of ``uptime`` (load averages), or why it is unknown."""
    try:
        return subprocess.run(
            ["uptime"], capture_output=True, text=True, check=False
        ).stdout.strip()
    except OSError as exc:
        return f"uptime unavailable: {exc}"


def startup_seconds(repeats: int = 3) -> float:
    """Median wall seconds of ``eace solve --help`` (interpreter start and the command's
    imports)."""
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([EACE, "solve", "--help"], capture_output=True, check=False)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def _limit_memory(gb: float | None) -> None:
    if gb:
        size = int(gb * 1024**3)
        resource.setrlimit(resource.RLIMIT_AS, (size, size))


def _wait(pid: int, timeout: float) -> tuple[int, float, bool]:
    """Wait for child ``pid`` (killed after ``timeout`` s): its exit code (``-signal`` when a
    signal ended it), its peak resident memory in MB, and whether it was killed."""
    end = time.perf_counter() + timeout
    killed = False
    while True:
        done, status, usage = os.wait4(pid, os.WNOHANG)
        if done:
            break
        if not killed and time.perf_counter() > end:
            os.kill(pid, 9)
            killed = True
        time.sleep(0.01)
    code = os.waitstatus_to_exitcode(status)
    return code, usage.ru_maxrss / 1024, killed


def run_one(
    size: int, path: Path, inst: OPInstance, solver: str, limit: float, memory_gb: float | None
) -> Row:
    """Run one ``eace solve`` command and judge it."""
    out = Path(tempfile.mkdtemp(prefix="time-limits-"))
    cmd = [
        EACE, "solve", str(path), "--solver", solver, "--time-limit", f"{limit:g}",
        "--format", "json", "--output", str(out / "solutions"),
    ]  # fmt: skip
    with tempfile.TemporaryFile("w+") as fout, tempfile.TemporaryFile("w+") as ferr:
        t0 = time.perf_counter()
        child = subprocess.Popen(
            cmd, stdout=fout, stderr=ferr, text=True, preexec_fn=lambda: _limit_memory(memory_gb)
        )
        code, peak, killed = _wait(child.pid, 3 * limit + 60)
        wall = time.perf_counter() - t0
        child.returncode = code  # reaped by _wait
        fout.seek(0)
        ferr.seek(0)
        stdout, stderr = fout.read(), ferr.read()
    shutil.rmtree(out, ignore_errors=True)
    record = next((json.loads(x) for x in stdout.splitlines() if x.startswith("{")), None)
    err_lines = [x for x in stderr.splitlines() if x.strip()]
    status, message = "", ""
    runtime = objective = bound = None
    if killed:
        outcome = "killed"
    elif code == 0 and record is not None:
        status = str(record["status"])
        runtime, objective, bound = record["runtime_s"], record["objective"], record["bound"]
        message = str(record.get("message", ""))
        outcome = "answer" if validate(inst, record["route"]).ok else "invalid"
    elif code == 2 and len(err_lines) == 1 and err_lines[0].startswith("eace: error:"):
        outcome, message = "refusal", err_lines[0]
    else:
        outcome, message = "error", " ".join(err_lines[-2:])[:300]
    allowed = allowed_seconds(limit)
    return Row(
        size=size, instance=inst.name, solver=solver, limit_s=limit, allowed_s=allowed,
        wall_s=round(wall, 3), exit=code, outcome=outcome,
        status=status, runtime_s=runtime, objective=objective, bound=bound,
        peak_rss_mb=round(peak, 1), passed=outcome in ("answer", "refusal") and wall <= allowed,
        message=message,
    )  # fmt: skip


def write_report(
    rows: Sequence[Row],
    md: Path,
    *,
    before: str,
    after: str,
    startup_s: float,
    read_s: dict[int, float],
    skipped: Sequence[str],
    memory_gb: float | None,
) -> None:
    """The Markdown table and the CSV beside it."""
    md.parent.mkdir(parents=True, exist_ok=True)
    with md.with_suffix(".csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=[f.name for f in fields(Row)])
        writer.writeheader()
        for r in rows:
            writer.writerow(asdict(r))
    passed = sum(r.passed for r in rows)
    lines = [
        "# `--time-limit` at every size",
        "",
        "Produced by `benchmarks/time_limits.py`: the wall time of the whole `eace solve` "
        "command (interpreter start, imports, reading, solving, writing) against the limit. "
        "Pass: the command returns within the limit + 2 s (+ 10 % of limits over 20 s) with "
        "a valid answer or a one-line refusal.",
        "",
        f"- Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}; children under a {memory_gb or 'no'} GB address-space "
        "limit.",
        f"- `uptime` before: `{before}`",
        f"- `uptime` after: `{after}`",
        f"- Start-up (`eace solve --help`, median of 3; charged to the limit): {startup_s:.2f} s.",
        "- Reading each instance (in this process; `eace solve` charges it to the limit): "
        + ", ".join(f"{n} nodes {s:.2f} s" for n, s in sorted(read_s.items())),
        f"- **{passed} of {len(rows)} commands pass.**",
    ]
    lines += [f"- Skipped: {s}" for s in skipped]
    lines += [
        "",
        "| nodes | instance | solver | limit s | allowed s | wall s | runtime s | outcome "
        "| status | objective | bound | peak MB | pass | message |",
        "|---:|---|---|---:|---:|---:|---:|---|---|---:|---:|---:|---|---|",
    ]
    for r in rows:
        rt = "-" if r.runtime_s is None else f"{r.runtime_s:.2f}"
        obj = "-" if r.objective is None else f"{r.objective:g}"
        bnd = "-" if r.bound is None else f"{r.bound:g}"
        msg = r.message.replace("|", "/")[:160]
        lines.append(
            f"| {r.size} | {r.instance} | {r.solver} | {r.limit_s:g} | {r.allowed_s:g} "
            f"| {r.wall_s:.2f} | {rt} | {r.outcome} | {r.status} | {obj} | {bnd} "
            f"| {r.peak_rss_mb:.0f} | {'yes' if r.passed else '**no**'} | {msg} |"
        )
    md.write_text("\n".join(lines) + "\n")


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def _ints(text: str) -> list[int]:
    return [int(x) for x in text.split(",") if x.strip()]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the grid and write the report; 0 when it ran (pass or not), 2 when skipped."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--limits", type=_floats, default=list(LIMITS), help="e.g. 1,10,60")
    p.add_argument("--sizes", type=_ints, default=list(INSTANCES), help="e.g. 100,7397")
    p.add_argument("--solvers", default=None, help="comma-separated (default: every one)")
    p.add_argument("--out", type=Path, default=RESULTS, help="Markdown report (CSV beside)")
    p.add_argument("--memory-gb", type=float, default=6.0, help="address-space limit (0: none)")
    args = p.parse_args(argv)
    single = [s.name for s in available_solvers().values() if not s.team]
    solvers = single if args.solvers is None else [s for s in args.solvers.split(",") if s]
    unknown = [s for s in solvers if s not in single]
    if unknown:
        print(f"time_limits: unknown single-vehicle solver {unknown[0]!r}; known: {single}")
        return 2
    unknown_sizes = [n for n in args.sizes if n not in INSTANCES]
    if unknown_sizes:
        print(f"time_limits: no instance of size {unknown_sizes[0]}; sizes: {list(INSTANCES)}")
        return 2
    root = benchmark_dir()
    if root is None:
        print("time_limits: skipped: benchmark folder not found (../shared/benchmarks/op or set "
              "EACE_BENCHMARKS)")  # fmt: skip
        return 2
    skipped: list[str] = []
    chosen: list[tuple[int, Path]] = []
    for n in args.sizes:
        path = root / INSTANCES[n]
        if path.is_file():
            chosen.append((n, path))
        else:
            skipped.append(f"{n} nodes: {path} not found")
            print(f"time_limits: skipping {n} nodes: {path} not found")
    if not chosen:
        print("time_limits: skipped: none of the instances is present")
        return 2
    before = uptime()
    startup = startup_seconds()
    rows: list[Row] = []
    read_s: dict[int, float] = {}
    for n, path in chosen:
        t0 = time.perf_counter()
        inst = read_instance(path)
        read_s[n] = time.perf_counter() - t0
        assert isinstance(inst, OPInstance)
        for solver in solvers:
            for limit in args.limits:
                row = run_one(n, path, inst, solver, limit, args.memory_gb or None)
                rows.append(row)
                print(
                    f"{n:>5} {solver:<10} {limit:>4g} s: wall {row.wall_s:7.2f} s "
                    f"(allowed {row.allowed_s:g}) {row.outcome:<8} {row.status:<10} "
                    f"{'pass' if row.passed else 'FAIL'}",
                    flush=True,
                )
        del inst
    after = uptime()
    write_report(
        rows, args.out, before=before, after=after, startup_s=startup, read_s=read_s,
        skipped=skipped, memory_gb=args.memory_gb or None,
    )  # fmt: skip
    print(f"time_limits: {sum(r.passed for r in rows)} of {len(rows)} pass; wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
