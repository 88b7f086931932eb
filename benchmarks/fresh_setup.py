"""Time the two set-up commands as a new user meets them: a fresh clone, `make demo`, `make test`.

The clone goes into a new folder beside this repository (so that `../shared/benchmarks` is
found as from the repository itself, as in CI), with empty pip, uv and explorable-set caches
of its own in a temporary folder
(``PIP_CACHE_DIR``, ``UV_CACHE_DIR``, ``EACE_CACHE``); the numba kernel cache lives in the
clone and starts empty. ``--purge-debian`` (root only) first removes the Debian packages of
``requirements/debian.txt`` and apt's downloaded archives, so apt's share is a fresh machine's.

Each output line of make is stamped on arrival; the phases are cut at the lines that start
them (the installer, Debian packages, ``uv sync``, the kernel compilation, the demo, lint,
pytest). Wall and CPU seconds (of all child processes) are given per command.

    python benchmarks/fresh_setup.py --purge-debian --out benchmarks/results/setup
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PHASES: dict[str, list[tuple[str, str]]] = {
    "demo": [
        ("installer (uv, hashed)", r"-m pip install "),
        ("Debian packages (runtime)", r"^(installing Debian packages|Debian packages) \(runtime\)"),
        ("Python packages (uv sync --frozen)", r"uv sync "),
        ("numba kernels", r"eace solvers --compile"),
        ("demo itself", r"-m eace_opt\.demo"),
    ],
    "test": [
        ("lint (ruff, import contracts, mypy) beside the Chromium install", r"bin/ruff check"),
        ("pytest (2 workers)", r"-m pytest"),
    ],
}


@dataclass
class Run:
    """One make command: its stamped lines, wall and CPU seconds, exit code."""

    target: str
    lines: list[tuple[float, str]] = field(default_factory=list)
    wall_s: float = 0.0
    cpu_s: float = 0.0
    code: int = 0

    def phases(self) -> list[tuple[str, float]]:
        """(phase, wall seconds) in order; time before the first marker is 'start'."""
        marks: list[tuple[str, float]] = []
        for name, pattern in PHASES[self.target]:
            rx = re.compile(pattern)
            hit = next((t for t, line in self.lines if rx.search(line)), None)
            if hit is not None:
                marks.append((name, hit))
        marks.sort(key=lambda m: m[1])
        out, prev_name, prev_t = [], "start", 0.0
        for name, t in marks:
            out.append((prev_name, t - prev_t))
            prev_name, prev_t = name, t
        out.append((prev_name, self.wall_s - prev_t))
        return [(n, s) for n, s in out if not (n == "start" and s < 0.05)]


def _uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _make(target: str, cwd: Path, env: dict[str, str], log: Path) -> Run:
    """Run ``make TARGET`` in ``cwd``, stamping each line (echoed live and logged)."""
    run = Run(target)
    cpu0, t0 = _children_cpu(), time.perf_counter()
    with (
        subprocess.Popen(
            ["make", target],
            cwd=cwd,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
        ) as proc,
        log.open("a", encoding="utf-8") as fh,
    ):
        assert proc.stdout is not None
        for line in proc.stdout:
            t = time.perf_counter() - t0
            run.lines.append((t, line.rstrip("\n")))
            fh.write(f"{t:8.1f} {line}")
            print(f"[{target} {t:6.1f} s] {line}", end="", flush=True)
        run.code = proc.wait()
    run.wall_s = time.perf_counter() - t0
    run.cpu_s = _children_cpu() - cpu0
    return run


def _purge_debian() -> list[str]:
    """Remove the pinned Debian packages and apt's archives; returns what was removed."""
    rows = [
        line.split()
        for line in (ROOT / "requirements" / "debian.txt").read_text().splitlines()
        if line.strip() and not line.lstrip().startswith("#")
    ]
    pkgs = [r[1] for r in rows if len(r) == 3]
    present = [
        p
        for p in pkgs
        if "install ok installed"
        in subprocess.run(
            ["dpkg-query", "-W", "-f=${Status}", p], capture_output=True, text=True
        ).stdout
    ]
    if present:
        subprocess.run(
            ["apt-get", "purge", "-y", "-q", *present, "chromium-common"],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        subprocess.run(["apt-get", "autoremove", "-y", "-q"], check=True, stdout=subprocess.DEVNULL)
    subprocess.run(["apt-get", "clean"], check=True)
    return present


def _passed(run: Run) -> str:
    for _, line in reversed(run.lines):
        if re.search(r"\d+ passed", line):
            return line.strip("= ")
    return "no pytest summary"


def _write(out: Path, runs: list[Run], notes: list[str]) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = [
        {"command": f"make {r.target}", "phase": name, "wall_s": round(s, 1)}
        for r in runs
        for name, s in r.phases()
    ]
    tmp = out.with_suffix(".csv.tmp")
    with tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=["command", "phase", "wall_s"])
        w.writeheader()
        w.writerows(rows)
    tmp.replace(out.with_suffix(".csv"))
    md = ["# Fresh set-up: `make demo` then `make test` in a new clone", ""]
    md += [f"- {n}" for n in notes]
    md += ["", "| command | wall s | CPU s | exit |", "|---|---:|---:|---:|"]
    md += [f"| `make {r.target}` | {r.wall_s:.1f} | {r.cpu_s:.1f} | {r.code} |" for r in runs]
    md += ["", "| command | phase | wall s |", "|---|---|---:|"]
    md += [f"| `{r['command']}` | {r['phase']} | {r['wall_s']:.1f} |" for r in rows]
    tests = [r for r in runs if r.target == "test"]
    if tests:
        md += ["", f"pytest: {_passed(tests[0])}"]
    tmp = out.with_suffix(".md.tmp")
    tmp.write_text("\n".join(md) + "\n", encoding="utf-8")
    tmp.replace(out.with_suffix(".md"))
    summary = [
        {"target": r.target, "wall_s": r.wall_s, "cpu_s": r.cpu_s, "code": r.code} for r in runs
    ]
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    tmp.replace(out.with_suffix(".json"))


def main(argv: list[str] | None = None) -> int:
    """Clone, run make demo and make test, write the report; exit code of the worst command."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "setup")
    ap.add_argument("--purge-debian", action="store_true", help="remove the pinned Debian packages")
    ap.add_argument("--keep", action="store_true", help="keep the clone")
    ap.add_argument("--targets", default="demo,test", help="make targets in order")
    args = ap.parse_args(argv)
    where = Path(tempfile.mkdtemp(prefix="eace-fresh-caches-"))
    clone = Path(tempfile.mkdtemp(prefix="eace-fresh-", dir=ROOT.parent))
    clone.rmdir()
    notes = [f"uptime before: {_uptime()}"]
    if args.purge_debian:
        removed = _purge_debian()
        notes.append(f"Debian packages removed first (and apt's archives cleaned): {removed}")
    head = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("VIRTUAL_ENV", "UV_"))}
    for name in ("PIP_CACHE_DIR", "UV_CACHE_DIR", "EACE_CACHE"):
        env[name] = str(where / name.lower())
    notes.append(
        f"commit {head}, cloned into a new folder; empty pip, uv and explorable-set caches; "
        "no virtualenv; numba kernel cache empty (it lives in the clone)"
    )
    runs: list[Run] = []
    log = where / "make.log"
    for target in args.targets.split(","):
        runs.append(_make(target, clone, env, log))
        if runs[-1].code:
            break
    notes.append(f"uptime after: {_uptime()}")
    notes.append(
        f"machine: {os.cpu_count()} cores, Python {sys.version.split()[0]}; the targets ran "
        "one after the other with nothing else running"
    )
    _write(args.out, runs, notes)
    if not args.keep:
        shutil.rmtree(where, ignore_errors=True)
        shutil.rmtree(clone, ignore_errors=True)
    print(f"report: {args.out.with_suffix('.md')}")
    return max(r.code for r in runs)


if __name__ == "__main__":
    sys.exit(main())
