"""File-world benchmark: round trip of the built-in worlds, real building models, load scale.

Four sections, written as one Markdown report (``--out``, by default
``benchmarks/results/worlds.md``) with the machine's ``uptime`` before and after:

1. **Round trip**: each built-in world (``--envs``, default env1, env2, env3, lab) exported to
   a world file (as ``eace world export`` writes it) and run as a file world gives the
   ``runs.csv`` rows of the built-in world, every column but the measured times
   (``--methods`` × ``--seeds``, ``--max-tours`` to shorten the missions).
2. **Real building models** (``--models``, of ``real_models.MODELS``: the shared MORSE
   apartment, and two models fetched from PyPI by pinned SHA-256; each skipped, saying why,
   when it cannot be had): ``eace world info``'s figures, the top view, and ours / TERRA /
   UAV-only × ``--model-seeds`` with t_exp^80/95, Exp@30, tours and the violations of the
   independent trajectory checks; a viewer screenshot of ``--screenshots`` models.
3. **Scale**: synthetic buildings (a floor, a lattice of thin walls with doors, crates) of
   growing extent and triangle count (``--sizes X×Y×Z:TRIANGLES,...``), each loaded in a
   fresh process: time to read the mesh, to build the occupancy, the traversability map and
   the explorable set, and the process's peak memory; the cost model fitted in one line.
4. **Bad input**: every kind of bad input, its exit status and its one line.

Timings mean something on a quiet machine only: run it there.

    .venv/bin/python benchmarks/file_worlds.py --jobs 2
    .venv/bin/python benchmarks/file_worlds.py --envs env3 --seeds 1 --max-tours 1 \\
        --models morse-apartment --model-seeds 1 --model-max-tours 1 --sizes 4x4x2:400 \\
        --out /tmp/fw.md --work /tmp/fw
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import uptime  # noqa: E402  (the benchmarks' shared machine facts)

CLOCKS = {"wall_s", "cpu_s", "mission_min", "t_exp50_min", "t_exp80_min", "t_exp95_min"}
CLOCKS |= {"t_comp95_s"}
"""Columns of runs.csv that carry measured time (mission time charges planning CPU time)."""
DEFAULT_SIZES = "10x10x3:2000,20x20x5:12000,30x30x8:40000,40x40x10:100000"


# ----------------------------------------------------------------------------- helpers
def md_text(text: str) -> str:
    """Text from a user's file as inert Markdown (no code spans, table cells or HTML)."""
    return (
        text.replace("&", "&amp;")
        .replace("<", "&lt;")
        .replace(">", "&gt;")
        .replace("|", "\\|")
        .replace("`", "'")
    )


def md_table(head: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """A Markdown table."""
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def runs_without_clocks(path: Path) -> list[dict[str, str]]:
    """The rows of a runs.csv without the measured-time columns, sorted."""
    with open(path, newline="") as fh:
        rows = [{k: v for k, v in r.items() if k not in CLOCKS} for r in csv.DictReader(fh)]
    return sorted(rows, key=lambda r: (r["env"], r["method"], r["seed"]))


def _grid(worlds: list[Any], methods: list[str], seeds: list[int], out: Path, args) -> Any:
    from eace_opt.plotting.runs import run_experiment

    overrides: dict[str, Any] = {}
    if args.max_tours_value is not None:
        overrides["max_tours"] = args.max_tours_value
    return run_experiment(worlds, methods, seeds, out, jobs=args.jobs, overrides=overrides)


# ----------------------------------------------------------------------------- round trip
def round_trip(args: argparse.Namespace, work: Path) -> list[str]:
    """Section 1: built-in worlds against their exported world files."""
    from eace_opt.exploration.grid_worlds import FileWorld
    from eace_opt.exploration.world_file import write_world_file
    from eace_opt.exploration.world_loader import env_spec
    from eace_opt.exploration.worlds import env_name

    envs = [env_name(e) for e in args.envs.split(",") if e.strip()]
    methods = args.methods.split(",")
    seeds = list(range(args.seeds))
    args.max_tours_value = args.max_tours
    rows, all_equal = [], True
    for env in envs:
        path = write_world_file(env_spec(env), work / "worlds" / f"{env}.json", force=True)
        built = _grid([env], methods, seeds, work / "round-trip" / "env" / env, args)
        filed = _grid(
            [FileWorld(str(path))], methods, seeds, work / "round-trip" / "file" / env, args
        )
        a, b = runs_without_clocks(built.files["runs"]), runs_without_clocks(filed.files["runs"])
        differ = sorted({k for ra, rb in zip(a, b, strict=False) for k in ra if ra[k] != rb.get(k)})
        same = a == b
        all_equal &= same
        rows.append([env, len(a), "yes" if same else "**no**", ", ".join(differ) or "—"])
    tours = "full missions" if args.max_tours is None else f"at most {args.max_tours} tours"
    lines = [
        "## Round trip: built-in worlds as world files",
        "",
        f"Methods {', '.join(methods)}, seeds 0..{args.seeds - 1}, {tours}. Each world exported",
        "(`eace world export`) and run as a file world; `runs.csv` compared without the",
        f"measured-time columns ({', '.join(sorted(CLOCKS))}).",
        "",
        *md_table(["world", "missions", "same rows", "columns that differ"], rows),
        "",
        f"All identical: **{'yes' if all_equal else 'no'}**.",
        "",
    ]
    return lines


def round_trip_from(report: Path) -> list[str]:
    """Section 1 as an earlier run of this benchmark wrote it, with that run's command and
    ``uptime`` lines (the round trip compares no measured time, so it may run apart)."""
    text = report.read_text().splitlines()
    head = [ln for ln in text if ln.startswith(("eace-opt ", "- uptime "))]
    start = text.index("## Round trip: built-in worlds as world files")
    end = next((i for i in range(start + 1, len(text)) if text[i].startswith("## ")), len(text))
    section = text[start:end]
    return [
        section[0],
        "",
        "From a separate run of this benchmark (the comparison leaves out every measured time):",
        "",
        *[f"> {ln}" for ln in head],
        *section[1:],
    ]


# ----------------------------------------------------------------------------- real models
def _file_world(model: Any, path: Path, args: argparse.Namespace) -> Any:
    """The grid world of ``model`` at ``path`` with its geometry flags (or world file)."""
    from eace_opt.cli.world import add_world_arguments
    from eace_opt.exploration.grid_worlds import FileWorld

    ap = argparse.ArgumentParser()
    add_world_arguments(ap)
    flags = ap.parse_args([f"--{k}={v}" for k, v in model.flags.items()])
    limit = None if args.max_memory_gb is None else int(args.max_memory_gb * 2**30)
    return FileWorld(
        str(path),
        label=model.name,
        up=flags.up,
        scale=flags.scale,
        translate=flags.translate,
        crop=flags.crop,
        start=flags.start,
        resolution=flags.resolution,
        scenario=flags.scenario,
        memory_limit=limit,
    )


def _info_rows(s: dict[str, Any], load_s: float) -> list[list[str]]:
    f = s["floor"]
    return [
        ["triangles kept / ray-cast", f"{s['mesh_triangles']:,} / {s['raycast_triangles']:,}"],
        ["closed parts (triangles)", f"{s['closed_parts']} ({s['closed_part_triangles']:,})"],
        ["extent (m)", " × ".join(f"{v:g}" for v in s["extent_m"])],
        ["grid", " × ".join(str(v) for v in s["grid"]) + f" = {s['voxels']:,} voxels"],
        ["resolution (m)", f"{s['resolution_m']:g}"],
        ["occupied / free (m³)", f"{s['occupied_m3']:,.2f} / {s['free_m3']:,.2f}"],
        ["explorable (m³)", f"{s['explorable_m3']:,.2f}"],
        ["only the UAV / only the UGV observes", f"{100 * s['only_uav_share']:.1f} % / "
         f"{100 * s['only_ugv_share']:.1f} %"],
        ["floor / level under the footprint (m²)",
         f"{f['floor_m2']:,.2f} / {f['supported_m2']:,.2f}"],
        ["UGV body fits / reachable from the start (m²)",
         f"{f['traversable_m2']:,.2f} / {f['reachable_m2']:,.2f}"],
        ["free in the UAV's flight band (m³)", f"{s['uav_band_free_m3']:,.2f}"],
        ["start", f"({s['start_xy'][0]:g}, {s['start_xy'][1]:g})"],
        ["load + explorable set (s)", f"{load_s:.1f}"],
    ]  # fmt: skip


MISSION_HEAD = ("method", "runs", "t_exp^80 (min)", "t_exp^95 (min)", "Exp@30 (%)", "tours")
MISSION_HEAD += ("violations",)


def real_models(args: argparse.Namespace, work: Path, out_md: Path) -> list[str]:
    """Section 2: real building models, three methods each."""
    from real_models import MODELS, fetch, world_path

    from eace_opt.cli.world import world_summary
    from eace_opt.exploration.experiment import format_cell, read_runs_csv
    from eace_opt.plotting.world_view import write_world_topview

    wanted = [m for m in MODELS if m.name in args.models.split(",")]
    lines = ["## Real building models", ""]
    overview = []
    for model in wanted:
        path, why = fetch(model, args.model_cache)
        lines += [f"### {md_text(model.name)}", ""]
        if path is None:
            lines += [f"Skipped: {md_text(why)}.", ""]
            overview.append([model.name, model.source(), "skipped", "—"])
            continue
        ref = _file_world(model, world_path(model, path), args)
        t0 = time.perf_counter()
        world = ref.world()
        s = world_summary(world, explorable=True)
        load_s = time.perf_counter() - t0
        top = write_world_topview(world, out_md.with_name(f"worlds-{ref.label}-topview.png"),
                                  force=True)  # fmt: skip
        args.max_tours_value = args.model_max_tours
        methods = args.model_methods.split(",")
        res = _grid([ref], methods, list(range(args.model_seeds)), work / "model", args)
        runs = read_runs_csv(res.files["runs"])
        rows = []
        for m in methods:
            rs = [r for r in runs if r["method"] == m]
            rows.append(
                [
                    m,
                    len(rs),
                    format_cell([r["t_exp80_min"] for r in rs]),
                    format_cell([r["t_exp95_min"] for r in rs]),
                    format_cell([r["exp_at_30_pct"] for r in rs], digits=1),
                    format_cell([r["n_tours"] for r in rs], digits=1),
                    sum(int(r["violations"]) for r in rs),
                ]
            )
        shot = None
        if model.name in args.screenshots.split(","):
            shot = _screenshot(work / "model" / ref.label / "ours" / "seed0", out_md, ref.label)
        given = ", ".join(f"`--{k}={v}`" for k, v in model.flags.items())
        if model.world is not None:
            given = "a world file: `" + json.dumps(model.world, separators=(",", ":")) + "`"
        overview.append([model.name, model.source(), model.licence, md_text(model.needed)])
        tours = "" if args.model_max_tours is None else f", at most {args.model_max_tours} tour(s)"
        lines += [
            f"{md_text(model.file)} from {model.source()} (SHA-256 `{model.sha256[:16]}…`), "
            f"loaded with {given or 'no geometry flags'}.",
            "",
            *md_table(["eace world info", ""], _info_rows(s, load_s)),
            "",
            f"Top view: {md_text(top.name)}."
            + (f" Viewer screenshot: {md_text(shot)}." if shot else ""),
            "",
            f"Missions: seeds 0..{args.model_seeds - 1}{tours}, {args.jobs} at a time; times "
            "in mission minutes; violations of the independent trajectory checks.",
            "",
            *md_table(MISSION_HEAD, rows),
            "",
        ]
    head = md_table(["model", "source", "licence", "what it needed"], overview)
    return [*lines[:2], *head, "", *lines[2:]]


def _screenshot(run_dir: Path, out_md: Path, label: str) -> str | None:
    """A screenshot of the run's viewer through benchmarks/viewer.py (None if it fails)."""
    shot = out_md.with_name(f"worlds-{label}-viewer.png")
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [
            sys.executable,
            str(ROOT / "benchmarks" / "viewer.py"),
            str(run_dir),
            "--out",
            str(Path(tmp) / "viewer.md"),
            "--screenshot",
            str(shot),
            "--repeats",
            "1",
        ]
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        except (OSError, subprocess.TimeoutExpired):
            return None
    return shot.name if done.returncode == 0 and shot.is_file() else None


# ----------------------------------------------------------------------------- scale
def building(extent: tuple[float, float, float], triangles: int) -> tuple[np.ndarray, np.ndarray]:
    """A synthetic building ``extent`` = (X, Y, H) m: storeys of 3 m up to H, each with walls
    every 4 m (zero thickness, a 1 m door in each), thin floor slabs between storeys (a 2 m
    stairwell opening at one corner) and a roof at ``H``; crates on the ground floor; the
    ground floor subdivided until the mesh has about ``triangles`` triangles."""
    X, Y, H = extent
    V: list[np.ndarray] = []
    T: list[np.ndarray] = []
    n = 0

    def quad(a, b, c, d) -> None:
        nonlocal n
        V.append(np.array([a, b, c, d], float))
        T.append(np.array([[0, 1, 2], [0, 2, 3]]) + n)
        n += 4

    levels = np.arange(0.0, max(H - 0.5, 0.5), 3.0)
    for z0 in levels:
        z1 = min(z0 + 2.5, H)
        for x in np.arange(4.0, X - 0.5, 4.0):  # walls normal to x, a door every 4 m
            for y0 in np.arange(0.0, Y, 4.0):
                y1 = min(y0 + 4.0, Y)
                quad((x, y0, z0), (x, y0 + 1.5, z0), (x, y0 + 1.5, z1), (x, y0, z1))
                quad((x, y0 + 2.5, z0), (x, y1, z0), (x, y1, z1), (x, y0 + 2.5, z1))
        for y in np.arange(4.0, Y - 0.5, 4.0):
            for x0 in np.arange(0.0, X, 4.0):
                x1 = min(x0 + 4.0, X)
                quad((x0, y, z0), (x0 + 1.5, y, z0), (x0 + 1.5, y, z1), (x0, y, z1))
                quad((x0 + 2.5, y, z0), (x1, y, z0), (x1, y, z1), (x0 + 2.5, y, z1))
    for z in [*levels[1:], H]:  # slabs between storeys (stairwell at the corner), the roof
        hole = 2.0 if z < H else 0.0
        quad((hole, 0, z), (X, 0, z), (X, Y, z), (hole, Y, z))
        if hole:
            quad((0, hole, z), (hole, hole, z), (hole, Y, z), (0, Y, z))
    for cx in np.arange(2.7, X, 8.0):  # a closed crate in every other room
        for cy in np.arange(2.7, Y, 8.0):
            c, f = _box((cx, cy, 0.0), (cx + 0.6, cy + 0.6, 0.8))
            V.append(c)
            T.append(f + n)
            n += 8
    used = sum(len(t) for t in T)
    k = max(1, int(np.sqrt(max(triangles - used, 2) / 2.0)))  # floor of k × k cells
    xs, ys = np.linspace(0, X, k + 1), np.linspace(0, Y, k + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    V.append(np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1))
    i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
    a = (i * (k + 1) + j).ravel()
    cells = np.stack([a, a + k + 1, a + k + 2, a + 1], axis=1)
    T.append(np.concatenate([cells[:, [0, 1, 2]], cells[:, [0, 2, 3]]]) + n)
    return np.concatenate(V), np.concatenate(T).astype(np.int64)


def write_ply(path: Path, V: np.ndarray, T: np.ndarray) -> Path:
    """A binary little-endian PLY triangle mesh."""
    head = (
        f"ply\nformat binary_little_endian 1.0\nelement vertex {len(V)}\n"
        "property float x\nproperty float y\nproperty float z\n"
        f"element face {len(T)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    faces = np.empty(len(T), dtype=[("n", "u1"), ("v", "<i4", (3,))])
    faces["n"], faces["v"] = 3, T
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fh:
        fh.write(head.encode("ascii"))
        fh.write(np.asarray(V, "<f4").tobytes())
        fh.write(faces.tobytes())
    return path


def scale_one(path: Path, resolution: float) -> dict[str, Any]:
    """Load one mesh (in this process) phase by phase; times and peak memory."""
    from eace_opt.exploration.mesh_world import read_mesh
    from eace_opt.exploration.traversability import floor_map
    from eace_opt.exploration.world_loader import load_world

    with tempfile.TemporaryDirectory() as tmp:  # imports and compilation, not timed
        small = write_ply(Path(tmp) / "warm-up.ply", *building((4.0, 4.0, 2.0), 300))
        warm = load_world(small, resolution=resolution)
        warm.compute_explorable(warm.scenario.uav, warm.scenario.ugv, use_cache=False)
    read_mesh(path)
    base_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    c0 = time.process_time()
    t0 = time.perf_counter()
    _, T = read_mesh(path)
    t1 = time.perf_counter()
    world = load_world(path, resolution=resolution)
    load_s = time.perf_counter() - t1
    t2, c2 = time.perf_counter(), time.process_time()
    floor_map(world)  # the load made it once too (start check); timed again on its own
    trav_s = time.perf_counter() - t2
    trav_cpu = time.process_time() - c2
    t2 = time.perf_counter()
    scenario = world.scenario
    world.compute_explorable(scenario.uav, scenario.ugv, use_cache=False)
    t3 = time.perf_counter()
    cpu_s = time.process_time() - c0 - trav_cpu  # the floor map once, as in the wall total
    return {
        "triangles": len(T),
        "voxels": int(world.occupied.size),
        "grid": [int(v) for v in world.shape],
        "read_s": t1 - t0,
        "occupancy_s": load_s - (t1 - t0) - trav_s,  # load = read + occupancy + floor map
        "traversability_s": trav_s,
        "explorable_s": t3 - t2,
        "cpu_s": cpu_s,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "base_rss_mb": base_mb,
    }


def scale(args: argparse.Namespace, work: Path) -> list[str]:
    """Section 3: load cost against triangles and voxels, one fresh process per size."""
    rows, data = [], []
    for item in args.sizes.split(","):
        dims, tri = item.split(":")
        extent = tuple(float(v) for v in dims.lower().replace("×", "x").split("x"))
        V, T = building(extent, int(tri))  # type: ignore[arg-type]
        path = write_ply(work / "scale" / f"building-{dims}-{tri}.ply", V, T)
        cmd = [
            sys.executable,
            __file__,
            "--scale-one",
            str(path),
            "--resolution",
            str(args.resolution or 0.1),
        ]
        env = {**os.environ, "EACE_CACHE": str(work / "scale" / "cache")}
        done = subprocess.run(cmd, capture_output=True, text=True, env=env)
        if done.returncode != 0:
            why = done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "failed"
            rows.append([dims, f"{len(T):,}", *["—"] * 8, md_text(why)])
            continue
        d = json.loads(done.stdout.strip().splitlines()[-1])
        data.append(d)
        total = d["read_s"] + d["occupancy_s"] + d["traversability_s"] + d["explorable_s"]
        rows.append(
            [
                dims,
                f"{d['triangles']:,}",
                f"{d['voxels']:,}",
                f"{d['read_s']:.2f}",
                f"{d['occupancy_s']:.2f}",
                f"{d['traversability_s']:.2f}",
                f"{d['explorable_s']:.2f}",
                f"{total:.2f}",
                f"{d['cpu_s']:.2f}",
                f"{d['peak_rss_mb']:,.0f}",
                f"{d['peak_rss_mb'] - d['base_rss_mb']:,.0f}",
            ]
        )
    model = "—"
    if len(data) < 3:
        model = "needs three sizes or more"
    else:
        A = np.array([[d["triangles"], d["voxels"], 1.0] for d in data])
        phases = ("read_s", "occupancy_s", "traversability_s", "explorable_s")
        y = np.array([sum(d[k] for k in phases) for d in data])
        from scipy.optimize import nnls

        (a, b, c), _ = nnls(A, y)  # no negative cost per triangle or voxel
        m = np.array([[d["voxels"], 1.0] for d in data])
        grown = np.array([d["peak_rss_mb"] - d["base_rss_mb"] for d in data])
        (mb, mc), _ = nnls(m, grown)
        model = (
            f"load ≈ {a * 1e6:.2f} µs × triangles + {b * 1e6:.3f} µs × voxels + {c:.2f} s; "
            f"memory growth ≈ {mb * 2**20:.0f} B × voxels + {mc:.0f} MiB"
        )
    return [
        "## Scale: loading cost",
        "",
        f"Synthetic buildings at {args.resolution or 0.1:g} m, each loaded in a fresh process: "
        "after an untimed warm-up (imports, compilation, a first read): mesh read, occupancy "
        "(the load minus the read and the traversability map it builds for the start check), "
        "the UGV's traversability map (timed on its own), explorable set (not cached); wall "
        "seconds, and the process CPU seconds of the same four phases; the "
        "process's peak resident memory and its growth over the resident memory after the "
        "warm-up.",
        "",
        *md_table(
            [
                "extent (m)",
                "triangles",
                "voxels",
                "read (s)",
                "occupancy (s)",
                "traversability (s)",
                "explorable (s)",
                "total (s)",
                "total CPU (s)",
                "peak RSS (MiB)",
                "growth (MiB)",
            ],
            rows,
        ),
        "",
        f"Cost model: {model}.",
        "",
        *_largest_mission(args, path, work),
    ]


def _largest_mission(args: argparse.Namespace, path: Path, work: Path) -> list[str]:
    """A short mission (``--scale-tours``) on the largest building: it is usable, not just
    loadable. Wall and CPU time and peak memory of the whole ``eace explore`` process."""
    if not args.scale_tours:
        return []
    out = work / "scale" / "mission"
    cmd = [str(Path(sys.executable).with_name("eace")), "explore", "--world", str(path)]
    cmd += ["--max-tours", str(args.scale_tours), "--out", str(out), "--force", "--no-instances"]
    env = {**os.environ, "EACE_CACHE": str(work / "scale" / "mission-cache")}
    t0 = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    keep = (": stop = ", "invariants:")
    lines = [ln for ln in done.stdout.splitlines() if any(k in ln for k in keep)]
    what = "; ".join(md_text(ln.strip()) for ln in lines[:2]) or md_text(done.stderr.strip())
    return [
        f"A mission of at most {args.scale_tours} tours on the largest building "
        f"({md_text(path.name)}, `eace explore --world`, explorable set computed, not cached): "
        f"exit {done.returncode}, {wall:.1f} s wall, {cpu:.1f} s CPU, peak resident memory "
        f"{after.ru_maxrss / 1024:,.0f} MiB (the largest child process so far). {what}.",
        "",
    ]


# ----------------------------------------------------------------------------- bad input
def _bad_cases(folder: Path) -> list[tuple[str, list[str]]]:
    """Bad inputs of every kind, written into ``folder``: (case, ``eace`` arguments)."""
    folder.mkdir(parents=True, exist_ok=True)
    floor = np.array([[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]], float)
    quad = np.array([[0, 1, 2], [0, 2, 3]])
    crate_V, crate_T = building((4.0, 4.0, 2.0), 40)
    room = write_ply(folder / "room.ply", crate_V, crate_T)
    (folder / "empty.stl").write_bytes(b"")
    (folder / "points.xyz").write_text("0 0 0\n")
    (folder / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    tiles = [floor * 0.25 + [x, y, 0] for x in (-1.5, -0.5, 0.5, 1.5) for y in (-1.5, -0.5, 0.5)]
    tiles += [floor * 0.25 + [x, 1.5, 0] for x in (-1.5, -0.5, 1.5)]
    tiles.append(floor * 0.25 + [0.5, 1.5, -0.08])  # a pit 8 cm deep at (0.5, 1.5)
    write_ply(folder / "pit.ply", np.concatenate(tiles),
              np.concatenate([quad + 4 * k for k in range(len(tiles))]))  # fmt: skip
    doc = {"format": "eace-world", "version": 1, "bounds": {"min": [-2, -2, -0.1],
           "max": [2, 2, 2]}, "start": [0.5, 1.5], "meshes": [{"path": "pit.ply"}]}  # fmt: skip
    (folder / "pit.json").write_text(json.dumps(doc))
    doc = {"format": "eace-world", "version": 1, "meshes": [{"path": "room.ply", "colour": 1}]}
    (folder / "unknown-key.json").write_text(json.dumps(doc))
    doc = {"format": "eace-world", "version": 1, "bounds": {"min": [-2, -2, -0.1],
           "max": [2, 2, 2]}, "start": [1, 1], "meshes": [{"path": "crate.ply"}]}  # fmt: skip
    write_ply(folder / "crate.ply", *_box((0.0, 0.0, 0.0), (0.5, 0.5, 0.6)))
    (folder / "no-floor.json").write_text(json.dumps(doc))
    evil = folder / "<script>alert(1)</script>.ply"
    write_ply(evil, crate_V, crate_T)
    check = ["world", "check"]
    return [
        ("missing mesh", [*check, str(folder / "gone.ply")]),
        ("empty mesh file", [*check, str(folder / "empty.stl")]),
        ("unknown format", [*check, str(folder / "points.xyz")]),
        ("non-finite coordinate", [*check, str(folder / "nan.obj")]),
        ("absurd coordinates (unit error)", [*check, str(room), "--scale", "1e6"]),
        ("start inside an obstacle", [*check, str(room), "--start", "3.0,3.0"]),
        ("start outside the bounds", [*check, str(room), "--start", "9,0"]),
        ("no floor under the start", [*check, str(folder / "no-floor.json")]),
        ("start on floor the UGV cannot drive", [*check, str(folder / "pit.json")]),
        ("crop box that leaves nothing", [*check, str(room), "--crop", "10,10,0,11,11,1"]),
        ("too large for memory", [*check, str(room), "--max-memory-gb", "0.0001"]),
        ("world file with an unknown key", [*check, str(folder / "unknown-key.json")]),
        ("a model named <script>", [*check, str(evil), "--start", "9,0"]),
    ]  # fmt: skip


def _box(lo: Sequence[float], hi: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """A closed box: 8 corners (bit 0: x, 1: y, 2: z at ``hi``) and 12 outward triangles."""
    c = np.array([[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)], float)
    f = [[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3],
         [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]]  # fmt: skip
    return c, np.array(f, dtype=np.int64)


def bad_input(work: Path) -> list[str]:
    """Section 4: each bad input's exit status and the one line ``eace`` prints."""
    import contextlib
    import io

    from eace_opt.cli import main as eace

    rows = []
    for case, argv in _bad_cases(work / "bad"):
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = eace(argv)
        lines = err.getvalue().strip().splitlines()
        line = (lines[-1] if lines else "(nothing)").replace(str(work / "bad") + os.sep, "")
        one = "yes" if len(lines) == 1 and not out.getvalue().strip() else f"no ({len(lines)})"
        rows.append([md_text(case), code, one, md_text(line)])
    return [
        "## Bad input",
        "",
        "`eace world check` (in this process) on bad inputs built by the benchmark (the same "
        "cases are in `tests/worlds/test_world_cli.py` and `test_traversability.py`); the "
        "folder name is cut from the messages.",
        "",
        *md_table(["case", "exit", "one line", "message"], rows),
        "",
    ]


def _command(args: argparse.Namespace, argv: list[str] | None) -> str:
    """The arguments as given, with the work folder as ``WORK`` and paths in the repository
    relative to it."""
    text = " ".join(sys.argv[1:] if argv is None else argv)
    if args.work is not None:
        text = text.replace(str(args.work), "WORK")
    return text.replace(str(ROOT) + os.sep, "")


# ----------------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    from real_models import MODELS

    from eace_opt.cli._common import positive_float

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", default="env1,env2,env3,lab", help="round-trip worlds ('' none)")
    ap.add_argument("--methods", default="ours,terra,uav-only", help="round-trip methods")
    ap.add_argument("--seeds", type=int, default=3, help="round-trip seeds 0..N-1")
    ap.add_argument("--max-tours", type=int, default=None, help="round-trip tours per mission")
    ap.add_argument(
        "--round-trip-from", type=Path, default=None, metavar="REPORT.md",
        help="take the round-trip section from an earlier report of this benchmark",
    )  # fmt: skip
    names = ",".join(m.name for m in MODELS)
    ap.add_argument("--models", default=names, help=f"real models ('' none; of {names})")
    ap.add_argument("--model-cache", type=Path, default=Path.home() / ".cache/eace-opt/models")
    ap.add_argument("--model-methods", default="ours,terra,uav-only")
    ap.add_argument("--model-seeds", type=int, default=5)
    ap.add_argument("--model-max-tours", type=int, default=None)
    ap.add_argument("--screenshots", default=MODELS[0].name, help="models with a viewer shot")
    ap.add_argument("--sizes", default=DEFAULT_SIZES, help="scale cases XxYxZ:TRIANGLES ('' none)")
    ap.add_argument("--resolution", type=positive_float, default=0.1, help="scale voxel size")
    ap.add_argument("--scale-tours", type=int, default=2, help="tours on the largest (0: none)")
    ap.add_argument("--max-memory-gb", type=positive_float, default=None)
    ap.add_argument("--no-bad-input", action="store_true", help="skip the bad-input table")
    ap.add_argument("--jobs", type=int, default=1, help="missions in parallel")
    ap.add_argument("--work", type=Path, default=None, help="folder for the runs (default: temp)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/worlds.md")
    ap.add_argument("--scale-one", type=Path, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.scale_one is not None:
        print(json.dumps(scale_one(args.scale_one, args.resolution)))
        return 0
    from eace_opt import __version__

    before = uptime()
    with tempfile.TemporaryDirectory(prefix="eace-file-worlds-") as tmp:
        work = args.work or Path(tmp)
        os.environ.setdefault("EACE_CACHE", str(work / "cache"))
        sections: list[str] = []
        if args.round_trip_from is not None:
            sections += round_trip_from(args.round_trip_from)
        elif args.envs:
            sections += round_trip(args, work)
        if args.models:
            sections += real_models(args, work, args.out)
        if args.sizes:
            sections += scale(args, work)
        if not args.no_bad_input:
            sections += bad_input(work)
    lines = [
        "# Worlds from files: round trip, real building models, loading scale, bad input",
        "",
        f"eace-opt {__version__}, Python {platform.python_version()}, {os.cpu_count()} CPUs; "
        "python benchmarks/file_worlds.py " + md_text(_command(args, argv)),
        "",
        f"- uptime before: `{before}`",
        f"- uptime after: `{uptime()}`",
        "",
        *sections,
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    from eace_opt.atomic import atomic_write_text

    atomic_write_text(args.out, "\n".join(lines))
    print("\n".join(lines))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
