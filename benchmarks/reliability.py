"""Hostile-user cases against the ``eace`` command line and the Python API, before and after.

Each case runs the CLI (or a few lines of API) of the source tree given by ``--src`` in a
subprocess and checks one promise of the toolkit: a right answer on non-metric distances, no
crash, no write outside ``--output``, atomic writes, one-line errors with exit 2, an exit 130
on Ctrl-C. The table says, per case, what happened and whether the promise held::

    python benchmarks/reliability.py --label after --out benchmarks/results/reliability-after.csv
    python benchmarks/reliability.py --src OLD_CHECKOUT --label before --out before.csv
    python benchmarks/reliability.py --merge before.csv after.csv \
        --md benchmarks/results/reliability.md
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import os
import re
import resource
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = "import sys; from eace_opt.cli import main; sys.exit(main())"


@dataclass
class Run:
    """What one subprocess did."""

    rc: int
    out: str
    err: str
    wall_s: float


@dataclass
class Case:
    """One hostile case: an issue item, a description and a check returning (held, what)."""

    item: str
    name: str
    check: Callable[[Path, Callable[..., Run]], tuple[bool, str]]


def _runner(src: Path | None) -> Callable[..., Run]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)

    def run(
        args: list[str],
        cwd: Path,
        *,
        timeout: float = 120,
        code: str = CLI,
        preexec: Callable[[], None] | None = None,
    ) -> Run:
        t0 = time.perf_counter()
        try:
            p = subprocess.run(
                [sys.executable, "-c", code, *args],
                cwd=cwd,
                env=env,
                capture_output=True,
                text=True,
                errors="replace",
                timeout=timeout,
                preexec_fn=preexec,
            )
        except subprocess.TimeoutExpired:
            return Run(-9, "", "timeout", time.perf_counter() - t0)
        return Run(p.returncode, p.stdout, p.stderr, time.perf_counter() - t0)

    return run


def _one_line_error(r: Run) -> tuple[bool, str]:
    lines = [s for s in r.err.strip().splitlines() if s.strip()]
    ok = r.rc == 2 and len(lines) == 1 and lines[0].startswith("eace: error:")
    if r.rc == -9:
        return False, "hangs (killed after the timeout)"
    if "Traceback" in r.err:
        last = lines[-1] if lines else ""
        return False, f"exit {r.rc}, traceback ({last[:70]})"
    if r.rc < 0 or r.rc > 128:
        return False, f"crash, exit {r.rc if r.rc > 0 else 128 - r.rc}"
    first = lines[0][:90] if lines else "(no message)"
    return ok, f"exit {r.rc}, {len(lines)} line(s): {first}"


def _write(d: Path, name: str, obj: object) -> Path:
    p = d / name
    p.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return p


NONMETRIC = {
    "format": "eace-op",
    "version": 1,
    "kind": "matrix",
    "name": "nm",
    "dist": [[0, 1, 10, 1], [1, 0, 1, 10], [10, 1, 0, 1], [1, 10, 1, 0]],
    "rewards": [0, 1, 50, 1],
    "start": 0,
    "end": 0,
    "budget": 4,
}
EUC_ROUNDED = {
    "format": "eace-op",
    "version": 1,
    "kind": "coordinates",
    "name": "euc",
    "distance": "EUC_2D",
    "coords": [[0, 0], [2.9, 0], [1.45, 0]],
    "rewards": [0, 0, 4],
    "start": 0,
    "end": 1,
    "budget": 2,
}
TINY = {
    "format": "eace-op",
    "version": 1,
    "kind": "coordinates",
    "name": "tiny",
    "coords": [[0, 0], [1, 0], [1, 1], [0, 1]],
    "rewards": [0, 3, 4, 5],
    "start": 0,
    "end": 0,
    "budget": 4,
}
SOLVERS = ("milp-mtz", "milp-flow", "milp-gsec", "grasp", "greedy")


def _objective(r: Run) -> float | str:
    try:
        return float(json.loads(r.out.strip().splitlines()[-1])["objective"])
    except (ValueError, KeyError, IndexError, TypeError):
        return f"exit {r.rc}: {(r.err.strip().splitlines() or ['?'])[-1][:60]}"


def _solve_value(
    inst: dict, solver: str, want: float
) -> Callable[[Path, Callable[..., Run]], tuple[bool, str]]:
    def check(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
        f = _write(d, "i.json", inst)
        r = run(["solve", str(f), "--solver", solver, "--format", "json", "--time-limit", "20"], d)
        obj = _objective(r)
        status = ""
        with contextlib.suppress(ValueError, KeyError, IndexError):
            status = json.loads(r.out.strip().splitlines()[-1])["status"]
        if solver == "greedy" and isinstance(obj, float):
            return obj <= want + 1e-9 and status != "infeasible", f"{status} {obj:g}"
        return obj == want, f"{status} {obj}"

    return check


def _validate_infeasible_claim(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    f = _write(d, "i.json", EUC_ROUNDED)
    sol = {
        "format": "eace-solution",
        "version": 1,
        "instance": "euc",
        "solver": "x",
        "status": "infeasible",
        "objective": 0.0,
        "bound": None,
        "route": [],
    }
    s = _write(d, "s.json", sol)
    r = run(["validate", str(f), str(s)], d)
    tail = (r.out + r.err).strip().splitlines()
    return r.rc == 1, f"exit {r.rc}: {tail[-1][:70] if tail else ''}"


def _huge(solver: str) -> Callable[[Path, Callable[..., Run]], tuple[bool, str]]:
    def check(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
        inst = dict(TINY, rewards=[0, 1e308, 1e308, 1])
        f = _write(d, "i.json", inst)
        r = run(["solve", str(f), "--solver", solver, "--format", "json", "--time-limit", "5"], d)
        if r.rc < 0 or r.rc > 128:
            return False, f"crash, exit {r.rc if r.rc > 0 else 128 - r.rc}"
        if r.rc == 0:
            try:
                json.loads(r.out.strip().splitlines()[-1], parse_constant=_no_constant)
            except ValueError as exc:
                return False, f"exit 0, output not JSON ({exc})"
            return True, "exit 0, finite JSON"
        return _one_line_error(r)

    return check


def _no_constant(name: str) -> float:
    raise ValueError(f"non-JSON constant {name}")


def _validate_claim(
    field: str, value: str
) -> Callable[[Path, Callable[..., Run]], tuple[bool, str]]:
    def check(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
        f = _write(d, "i.json", TINY)
        sol = (
            '{"format": "eace-solution", "version": 1, "instance": "tiny", "solver": "x", '
            '"status": "feasible", "objective": 12, "bound": null, "route": [0, 1, 2, 3, 0]}'
        )
        sol = sol.replace(
            f'"{field}": ' + ("12" if field == "objective" else "null"), f'"{field}": {value}'
        )
        s = _write(d, "s.json", sol)
        r = run(["validate", str(f), str(s)], d)
        held = r.rc in (1, 2) and "Traceback" not in r.err
        tail = (r.out + r.err).strip().splitlines()
        return held, f"exit {r.rc}: {tail[-1][:70] if tail else ''}"

    return check


def _coupled_nan(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    inst = ROOT / "instances" / "coupled" / "coupled-n20-s0.json"
    if not inst.exists():
        return False, "no coupled instance"
    r = run(
        [
            "solve",
            str(inst),
            "--coupling",
            "utility",
            "--solver",
            "greedy",
            "--output",
            str(d / "o"),
        ],
        d,
    )
    sols = sorted((d / "o").glob("*.json"))
    if r.rc != 0 or not sols:
        return False, f"could not make a solution (exit {r.rc})"
    data = json.loads(sols[0].read_text())
    data["objective"] = float("nan")
    sols[0].write_text(json.dumps(data))
    r = run(["validate", str(inst), str(sols[0])], d)
    tail = (r.out + r.err).strip().splitlines()
    return r.rc in (
        1,
        2,
    ) and "Traceback" not in r.err, f"exit {r.rc}: {tail[-1][:70] if tail else ''}"


def _name_escape(name: str) -> Callable[[Path, Callable[..., Run]], tuple[bool, str]]:
    def check(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
        work = d / "a" / "b"
        work.mkdir(parents=True)
        f = _write(work, "i.json", dict(TINY, name=name))
        before = set(d.rglob("*"))
        r = run(["solve", str(f), "--solver", "greedy", "--output", str(work / "out")], work)
        new = [p for p in set(d.rglob("*")) - before if p.is_file()]
        if Path(name).is_absolute():
            target = Path(name + ".solution.json")
            if target.exists():
                target.unlink()
                return False, f"wrote outside --output: {target}"
        outside = [p for p in new if (work / "out") not in p.parents]
        bad_names = [p for p in new if p.name.startswith(".") or "\n" in p.name]
        if "Traceback" in r.err:
            return False, f"exit {r.rc}, traceback"
        if outside:
            return False, f"wrote outside --output: {outside[0].relative_to(d)}"
        if bad_names:
            return False, f"wrote {bad_names[0].name!r}"
        return r.rc in (0, 2), f"exit {r.rc}, files: {[p.name for p in new]}"

    return check


def _atomic(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    big = dict(TINY, name="big", coords=[[i % 40, i // 40] for i in range(400)], rewards=[1] * 400)
    big["rewards"][0] = 0
    big["budget"] = 60
    f = _write(d, "i.json", big)
    out = d / "out"
    r = run(["solve", str(f), "--solver", "greedy", "--output", str(out)], d)
    sols = sorted(out.glob("*"))
    if r.rc != 0 or not sols:
        return False, f"first run failed (exit {r.rc})"
    good = sols[0].read_text()

    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (200, 200))

    r2 = run(
        [
            "solve",
            str(f),
            "--solver",
            "grasp",
            "--seed",
            "1",
            "--time-limit",
            "1",
            "--output",
            str(out),
            "--force",
        ],
        d,
        preexec=limit,
    )
    now = sols[0].read_text()
    leftovers = [p.name for p in out.iterdir() if p != sols[0]]
    if now != good:
        return False, f"exit {r2.rc}; the good solution was replaced by {len(now)} bytes"
    if leftovers:
        return False, f"exit {r2.rc}; left {leftovers}"
    return r2.rc == 2, f"exit {r2.rc}; previous file intact"


def _ctrl_c(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    bench = Path(os.environ.get("EACE_BENCHMARKS", ROOT.parent / "shared" / "benchmarks" / "op"))
    hard = bench / "oplib" / "instances" / "gen1" / "pr226-gen1-50.oplib"
    if not hard.exists():
        return False, "no hard instance found"
    second = bench / "tsiligirides" / "set_1" / "tsiligirides_problem_1_budget_05.txt"
    args = [sys.executable, "-c", CLI, "solve", str(hard)]
    if second.exists():
        args.append(str(second))
    args += [
        "--solver",
        "milp-gsec",
        "--backend",
        "scip",
        "--time-limit",
        "60",
        "--output",
        str(d / "out"),
    ]
    env = dict(os.environ)
    env.update(RUN_ENV)
    p = subprocess.Popen(
        args, cwd=d, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    time.sleep(8)
    p.send_signal(signal.SIGINT)
    try:
        p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        return False, "did not stop within 60 s of Ctrl-C"
    files = sorted(x.name for x in (d / "out").glob("*")) if (d / "out").exists() else []
    return p.returncode == 130 and not files, f"exit {p.returncode}, files written: {files}"


RUN_ENV: dict[str, str] = {}


def _overwrite(cmd: list[str]) -> Callable[[Path, Callable[..., Run]], tuple[bool, str]]:
    def check(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
        out = d / "run"
        out.mkdir()
        keep = out / "notes.txt"
        keep.write_text("mine")
        (out / "coverage.csv").write_text("mine")
        (out / "runs.csv").write_text("mine")
        r = run([*cmd, "--out", str(out)], d, timeout=300)
        touched = [
            p.name for p in out.iterdir() if p.is_file() and p.read_text(errors="replace") != "mine"
        ]
        extra = [
            p.name for p in out.iterdir() if p.name not in ("notes.txt", "coverage.csv", "runs.csv")
        ]
        if touched:
            return False, f"exit {r.rc}, overwrote {touched}"
        held, what = _one_line_error(r)
        return held and not extra, what + (f", added {extra[:3]}" if extra else "")

    return check


def _clean(
    args_of: Callable[[Path], list[str]],
) -> Callable[[Path, Callable[..., Run]], tuple[bool, str]]:
    """Either a normal answer (exit 0, a result line) or a one-line error; never a traceback."""

    def check(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
        r = run(args_of(d), d)
        if r.rc == 0 and r.out.strip() and "Traceback" not in r.err:
            return True, "exit 0, solved"
        return _one_line_error(r)

    return check


def _err(
    args_of: Callable[[Path], list[str]], timeout: float = 60
) -> Callable[[Path, Callable[..., Run]], tuple[bool, str]]:
    def check(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
        return _one_line_error(run(args_of(d), d, timeout=timeout))

    return check


def _tiny(d: Path) -> str:
    return str(_write(d, "i.json", TINY))


def _coupled(d: Path) -> str:
    return str(ROOT / "instances" / "coupled" / "coupled-n20-s0.json")


def _deep(d: Path) -> list[str]:
    return ["solve", str(_write(d, "deep.json", "[" * 100000 + "]" * 100000))]


def _huge_classic(d: Path) -> list[str]:
    n = 228_000
    lines = ["100 1"] + [f"{i % 1000} {i // 1000} {i % 7}" for i in range(n)]
    return ["solve", str(_write(d, "huge.txt", "\n".join(lines) + "\n")), "--solver", "greedy"]


def _fifo(d: Path) -> list[str]:
    p = d / "pipe.txt"
    os.mkfifo(p)
    return ["solve", str(p)]


def _file(name: str, text: str) -> Callable[[Path], list[str]]:
    return lambda d: ["solve", str(_write(d, name, text))]


def _json_field(**change: object) -> Callable[[Path], list[str]]:
    return lambda d: ["solve", str(_write(d, "j.json", json.dumps({**TINY, **change})))]


def _bad_reference(d: Path) -> list[str]:
    ref = d / "ref.csv"
    ref.write_bytes(b"instance,best\n\xff\xfe,1\n")
    return ["compare", _tiny(d), "--solvers", "greedy", "--reference", str(ref)]


def _output_is_file(d: Path) -> list[str]:
    (d / "afile").write_text("x")
    return ["solve", _tiny(d), "--solver", "milp-gsec", "--output", str(d / "afile")]


def _raw_json(text: str) -> Callable[[Path], list[str]]:
    return lambda d: ["solve", str(_write(d, "j.json", text))]


def _roadmap(edges: list[list[object]]) -> Callable[[Path], list[str]]:
    g = {
        "format": "eace-op",
        "version": 1,
        "kind": "roadmap",
        "graph": {
            "nodes": [{"id": 0, "reward": 0}, {"id": 1, "reward": 3}, {"id": 2, "reward": 2}],
            "edges": edges,
        },
        "start": 0,
        "end": 0,
        "budget": 10,
    }
    return lambda d: ["solve", str(_write(d, "r.json", g))]


def _solution_variant(
    change: dict[str, object],
) -> Callable[[Path, Callable[..., Run]], tuple[bool, str]]:
    def check(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
        f = _write(d, "i.json", TINY)
        sol = {
            "format": "eace-solution",
            "version": 1,
            "instance": "tiny",
            "solver": "x",
            "status": "feasible",
            "objective": 12,
            "bound": None,
            "route": [0, 1, 2, 3, 0],
        }
        sol.update(change)
        r = run(["validate", str(f), str(_write(d, "s.json", sol))], d)
        lines = (r.out + r.err).strip().splitlines()
        return r.rc in (
            1,
            2,
        ) and "Traceback" not in r.err, f"exit {r.rc}: {lines[-1][:70] if lines else ''}"

    return check


def _coupled_bom(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    src = ROOT / "instances" / "coupled" / "coupled-n20-s0.json"
    p = d / "bom.json"
    p.write_bytes(b"\xef\xbb\xbf" + src.read_bytes())
    r = run(["solve", str(p), "--coupling", "utility", "--solver", "greedy"], d)
    return r.rc == 0, f"exit {r.rc}"


def _fallback_string(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    src = json.loads((ROOT / "instances" / "coupled" / "coupled-n20-s0.json").read_text())
    r = run(
        [
            "solve",
            str(_write(d, "c.json", src)),
            "--coupling",
            "utility",
            "--solver",
            "greedy",
            "--output",
            str(d / "o"),
        ],
        d,
    )
    sols = sorted((d / "o").glob("*.json"))
    if not sols:
        return False, f"no solution (exit {r.rc})"
    data = json.loads(sols[0].read_text())
    if "fallback" not in data:
        return False, "no fallback field in coupled solutions"
    data["fallback"] = "false"
    sols[0].write_text(json.dumps(data))
    r = run(["validate", str(d / "c.json"), str(sols[0])], d)
    lines = (r.out + r.err).strip().splitlines()
    return r.rc == 2 and "Traceback" not in r.err, f"exit {r.rc}: {lines[-1][:70] if lines else ''}"


def _warnings(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    r = run(
        [
            "solve",
            str(
                _write(
                    d,
                    "j.json",
                    json.dumps({**TINY, "coords": [[0, 0], [1e200, 0], [1, 1], [0, 1]]}),
                )
            ),
        ],
        d,
    )
    return _one_line_error(r)


def _output_found_early(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    r = run([*_output_is_file(d), "--time-limit", "30"], d)
    held, what = _one_line_error(r)
    return held and r.wall_s < 10, f"{what}; after {r.wall_s:.1f} s"


def _api(code: str) -> Callable[[Path, Callable[..., Run]], tuple[bool, str]]:
    def check(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
        _write(d, "i.json", TINY)
        prog = (
            "import sys\nfrom eace_opt import read_instance, solve, EaceError\n"
            "inst = read_instance('i.json')\n"
            f"try:\n    {code}\n    print('no error')\n"
            "except EaceError as e:\n    print('EaceError', type(e).__name__)\n"
            "except Exception as e:\n    print('raw', type(e).__name__)\n"
        )
        r = run([], d, code=prog)
        out = r.out.strip()
        return out.startswith("EaceError"), out or r.err.strip()[-80:]

    return check


def _jobs(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    args = [sys.executable, "-c", CLI, "experiment", "--envs", "3", "--methods", "ours"]
    args += ["--seeds", "1", "--max-minutes", "0.5", "--jobs", "40", "--out", str(d / "r")]
    env = dict(os.environ)
    env.update(RUN_ENV)
    p = subprocess.Popen(
        args, cwd=d, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    peak = 0
    while p.poll() is None:
        peak = max(peak, _descendants(p.pid))
        time.sleep(0.05)
    err = p.stderr.read() if p.stderr else ""
    return (
        peak <= 3 and p.returncode == 0,
        f"exit {p.returncode}, peak {peak} child processes {err.strip()[:60]}",
    )


def _descendants(pid: int) -> int:
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            parents[int(stat.parent.name)] = int(fields[1])
        except (OSError, IndexError, ValueError):
            continue
    seen, todo = 0, [pid]
    while todo:
        cur = todo.pop()
        kids = [c for c, pp in parents.items() if pp == cur]
        seen += len(kids)
        todo.extend(kids)
    return seen


def _time_limit_asym(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    import random

    rnd = random.Random(0)
    n = 60
    dist = [[0 if i == j else rnd.randint(1, 20) for j in range(n)] for i in range(n)]
    inst = {
        "format": "eace-op",
        "version": 1,
        "kind": "matrix",
        "name": "asym",
        "dist": dist,
        "rewards": [0] + [rnd.randint(1, 9) for _ in range(n - 1)],
        "start": 0,
        "end": 0,
        "budget": 80,
    }
    f = _write(d, "a.json", inst)
    r = run(["solve", str(f), "--solver", "grasp", "--time-limit", "1", "--format", "json"], d)
    try:
        rt = float(json.loads(r.out.strip().splitlines()[-1])["runtime_s"])
    except (ValueError, KeyError, IndexError):
        return False, f"exit {r.rc}"
    return rt <= 1.5, f"runtime_s {rt:.2f} for a 1 s limit (wall {r.wall_s:.1f} s)"


def _gsec_tiny_limit(d: Path, run: Callable[..., Run]) -> tuple[bool, str]:
    bench = Path(os.environ.get("EACE_BENCHMARKS", ROOT.parent / "shared" / "benchmarks" / "op"))
    cands = sorted(bench.glob("chao/**/*66*"))
    if not cands:
        return False, "no instance"
    r = run(
        [
            "solve",
            str(cands[-1]),
            "--solver",
            "milp-gsec",
            "--time-limit",
            "0.2",
            "--format",
            "json",
        ],
        d,
    )
    try:
        rt = float(json.loads(r.out.strip().splitlines()[-1])["runtime_s"])
    except (ValueError, KeyError, IndexError):
        return False, f"exit {r.rc}"
    return rt <= 0.2 + 0.5, f"runtime_s {rt:.2f} for a 0.2 s limit"


def cases() -> list[Case]:
    """Every case of the reliability issue, in its order."""
    out: list[Case] = []
    for s in SOLVERS:
        out.append(
            Case(
                "1",
                f"non-metric matrix tour, {s}: reward 52 exists",
                _solve_value(NONMETRIC, s, 52.0),
            )
        )
    for s in SOLVERS:
        out.append(
            Case(
                "1",
                f"rounded EUC_2D, {s}: 0-2-1 feasible, reward 4",
                _solve_value(EUC_ROUNDED, s, 4.0),
            )
        )
    out.append(
        Case(
            "1", "validate refutes a false 'infeasible' claim (EUC_2D)", _validate_infeasible_claim
        )
    )
    for s in ("grasp", "milp-gsec", "milp-mtz", "greedy"):
        out.append(Case("2", f"scores 1e308 x2, {s}: no crash, valid JSON", _huge(s)))
    out.append(
        Case("2", "validate rejects objective Infinity", _validate_claim("objective", "Infinity"))
    )
    for label, name in (
        ("../../x", "../../x"),
        ("absolute", "/tmp/eace-escape"),
        ("NUL", "a\u0000b"),
        ("empty", ""),
        ("newline", "a\nb"),
    ):
        out.append(Case("3", f"instance name {label!s} with --output", _name_escape(name)))
    out.append(Case("4", "validate rejects NaN objective", _validate_claim("objective", "NaN")))
    out.append(Case("4", "validate rejects NaN bound", _validate_claim("bound", "NaN")))
    out.append(
        Case(
            "4",
            "validate rejects objective null on a feasible claim",
            _validate_claim("objective", "null"),
        )
    )
    out.append(Case("4", "validate rejects NaN coupled objective", _coupled_nan))
    out.append(Case("5", "write fails midway (file-size limit): old solution intact", _atomic))
    out.append(Case("6", "Ctrl-C during a SCIP solve: exit 130, nothing written", _ctrl_c))
    out.append(
        Case(
            "7",
            "explore into an existing run folder without --force",
            _overwrite(["explore", "--env", "3", "--max-tours", "1"]),
        )
    )
    out.append(
        Case(
            "7",
            "experiment into an existing folder without --force",
            _overwrite(
                [
                    "experiment",
                    "--envs",
                    "3",
                    "--methods",
                    "ours",
                    "--seeds",
                    "1",
                    "--max-minutes",
                    "1",
                ]
            ),
        )
    )
    errs: list[tuple[str, Callable[[Path], list[str]]]] = [
        ("deeply nested JSON", _deep),
        ("228k-node classic file", _huge_classic),
        ("/dev/zero", lambda d: ["solve", "/dev/zero"]),
        ("a FIFO", _fifo),
        ("--time-limit nan", lambda d: ["solve", _tiny(d), "--time-limit", "nan"]),
        ("--time-limit -1", lambda d: ["solve", _tiny(d), "--time-limit", "-1"]),
        (
            "--set iterations=-5",
            lambda d: ["solve", _tiny(d), "--solver", "grasp", "--set", "iterations=-5"],
        ),
        (
            "--set iterations=abc",
            lambda d: ["solve", _tiny(d), "--solver", "grasp", "--set", "iterations=abc"],
        ),
        ("--set alpha=2", lambda d: ["solve", _tiny(d), "--solver", "grasp", "--set", "alpha=2"]),
        ("--set stop=xyz", lambda d: ["solve", _tiny(d), "--solver", "grasp", "--set", "stop=xyz"]),
        (
            "--set mip_rel_gap=-1",
            lambda d: ["solve", _tiny(d), "--solver", "milp-gsec", "--set", "mip_rel_gap=-1"],
        ),
        (
            "--backend nope",
            lambda d: ["solve", _tiny(d), "--solver", "milp-gsec", "--backend", "nope"],
        ),
        (
            "--set unknown key on a coupled instance",
            lambda d: ["solve", _coupled(d), "--coupling", "utility", "--set", "iteratons=5"],
        ),
        (
            "--set on a joint coupled instance",
            lambda d: ["solve", _coupled(d), "--coupling", "joint", "--set", "iterations=5"],
        ),
        (
            "explore --seed -1",
            lambda d: ["explore", "--env", "3", "--seed", "-1", "--out", str(d / "r")],
        ),
        (
            "explore --max-tours 0",
            lambda d: ["explore", "--env", "3", "--max-tours", "0", "--out", str(d / "r")],
        ),
        ("experiment --envs ','", lambda d: ["experiment", "--envs", ",", "--out", str(d / "r")]),
        (
            "experiment --methods ','",
            lambda d: ["experiment", "--methods", ",", "--out", str(d / "r")],
        ),
        (
            "experiment --time-limit -5",
            lambda d: ["experiment", "--envs", "3", "--time-limit", "-5", "--out", str(d / "r")],
        ),
        ("compare --time-limit -1", lambda d: ["compare", _tiny(d), "--time-limit", "-1"]),
        ("compare --reference non-UTF-8", _bad_reference),
    ]
    for label, fn in errs:
        out.append(Case("8", label, _err(fn, timeout=120)))
    out.append(
        Case(
            "8",
            "--set on a coupled instance: applied to the OP solver",
            _clean(
                lambda d: [
                    "solve",
                    _coupled(d),
                    "--coupling",
                    "utility",
                    "--set",
                    "iterations=5",
                ]
            ),
        )
    )
    for value in ("inf", "1e308"):
        for solver in ("grasp", "milp-gsec"):
            out.append(
                Case(
                    "8",
                    f"--time-limit {value}, {solver}",
                    _clean(
                        lambda d, v=value, s=solver: [
                            "solve",
                            _tiny(d),
                            "--solver",
                            s,
                            "--time-limit",
                            v,
                        ]
                    ),
                )
            )
    out.append(Case("9", "experiment --jobs 40 for one mission: clamped", _jobs))
    out.append(Case("10", "grasp --time-limit 1 on an asymmetric matrix", _time_limit_asym))
    out.append(Case("10", "milp-gsec --time-limit 0.2 overrun", _gsec_tiny_limit))
    small: list[tuple[str, Callable[[Path], list[str]]]] = [
        (
            "huge coordinates (1e200): error names the file",
            lambda d: [
                "solve",
                str(
                    _write(
                        d,
                        "j.json",
                        json.dumps({**TINY, "coords": [[0, 0], [1e200, 0], [1, 1], [0, 1]]}),
                    )
                ),
            ],
        ),
        (
            "OPLib TYPE : TSP",
            _file(
                "t.oplib",
                "NAME : t\nTYPE : TSP\nDIMENSION : 3\nCOST_LIMIT : 5\n"
                "EDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 1 0\n3 0 1\n"
                "NODE_SCORE_SECTION\n1 0\n2 1\n3 1\nDEPOT_SECTION\n1\n-1\nEOF\n",
            ),
        ),
        ("string rewards in JSON", _json_field(rewards=["0", "3", "4", "5"])),
        ("1_000 in a classic file", _file("c.txt", "1_000 1\n0 0 0\n1 1 0\n2 2 5\n")),
        ("full-width digits in a classic file", _file("c.txt", "１０ 1\n0 0 0\n1 1 0\n2 2 5\n")),
        ("unknown JSON key 'budgett'", _json_field(budgett=5)),
        ("roadmap self-loop", _roadmap([[0, 0, 1.0], [0, 1, 1.0], [1, 2, 1.0]])),
        ("roadmap duplicate edge", _roadmap([[0, 1, 1.0], [1, 0, 2.0], [1, 2, 1.0]])),
        ("duplicate JSON keys", _raw_json(json.dumps(TINY)[:-1] + ', "budget": 9}')),
    ]
    for label, fn in small:
        out.append(Case("11", label, _err(fn)))
    out.append(Case("11", "numpy warnings before the error line", _warnings))
    out.append(Case("11", "UTF-8 BOM in coupled JSON accepted", _coupled_bom))
    out.append(Case("11", "--output is a file: found before solving", _output_found_early))
    for label, change in (
        ("solution with wrong format", {"format": "eace-op"}),
        ("solution with wrong version", {"version": 7}),
        ("solution for another instance", {"instance": "other"}),
        ("route_ids contradicting route", {"route_ids": [0, 3, 2, 1, 0]}),
    ):
        out.append(Case("11", label, _solution_variant(change)))
    out.append(Case("11", 'coupled solution with "fallback": "false"', _fallback_string))
    out.append(Case("11", "API: unknown solver raises EaceError", _api("solve(inst, 'nope')")))
    out.append(
        Case(
            "11", "API: greedy with a bad time_limit", _api("solve(inst, 'greedy', time_limit=-1)")
        )
    )
    out.append(Case("11", "API: greedy with a bad seed", _api("solve(inst, 'greedy', seed='x')")))
    out.append(
        Case("11", "API: grasp with an unknown option", _api("solve(inst, 'grasp', iteratons=5)"))
    )
    return out


def run_all(src: Path | None, label: str, only: str | None) -> list[dict[str, str]]:
    """Run every case (or those whose name contains ``only``); print a line per case."""
    if src is not None:
        RUN_ENV["PYTHONPATH"] = str(src)
    run = _runner(src)
    rows = []
    todo = [c for c in cases() if only is None or only in c.name]
    for i, case in enumerate(todo, 1):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            try:
                held, what = case.check(Path(tmp), run)
            except Exception as exc:  # a case that cannot even be set up is reported, not fatal
                held, what = False, f"case error: {type(exc).__name__}: {exc}"
            dt = time.perf_counter() - t0
        mark = "ok " if held else "BAD"
        print(
            f"[{i:>2}/{len(todo)}] {mark} #{case.item:<3} {case.name[:60]:<60} "
            f"{what[:90]} ({dt:.1f} s)",
            flush=True,
        )
        rows.append(
            {
                "item": case.item,
                "case": case.name,
                f"{label}_held": "yes" if held else "no",
                f"{label}": what,
            }
        )
    return rows


def merge(before: Path, after: Path, md: Path) -> None:
    """One Markdown table: every case with what happened before and after."""
    b = {r["case"]: r for r in csv.DictReader(before.open())}
    a = list(csv.DictReader(after.open()))
    lines = [
        "| # | case | before | after |",
        "|---|---|---|---|",
    ]
    held_before = held_after = 0
    for r in a:
        rb = b.get(r["case"], {})
        hb = rb.get("before_held") == "yes"
        ha = r.get("after_held") == "yes"
        held_before += hb
        held_after += ha
        cell_b = ("✓ " if hb else "✗ ") + rb.get("before", "").replace("|", "/")
        cell_a = ("✓ " if ha else "✗ ") + r.get("after", "").replace("|", "/")
        lines.append(f"| {r['item']} | {r['case'].replace('|', '/')} | {cell_b} | {cell_a} |")
    lines = [re.sub(r"/tmp/tmp[A-Za-z0-9_]+/", "", line) for line in lines]
    head = f"Promises kept: **{held_before}/{len(a)} before**, **{held_after}/{len(a)} after**.\n\n"
    text = md.read_text() if md.exists() else ""
    marker = "<!-- cases -->"
    table = head + "\n".join(lines) + "\n"
    if marker in text:
        text = text.split(marker)[0] + marker + "\n" + table
    else:
        text = text + "\n" + marker + "\n" + table
    md.write_text(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--src", type=Path, default=None, help="source tree to test (default: installed)"
    )
    ap.add_argument("--label", default="after")
    ap.add_argument("--out", type=Path, default=None, help="CSV of the outcomes")
    ap.add_argument("--only", default=None, help="run the cases whose name contains this")
    ap.add_argument("--merge", nargs=2, type=Path, metavar=("BEFORE", "AFTER"))
    ap.add_argument("--md", type=Path, default=ROOT / "benchmarks" / "results" / "reliability.md")
    a = ap.parse_args()
    if a.merge:
        merge(a.merge[0], a.merge[1], a.md)
        return
    rows = run_all(a.src, a.label, a.only)
    if a.out:
        with a.out.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
