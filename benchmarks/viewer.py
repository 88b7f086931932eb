"""Viewer benchmark: how large the ``eace view`` page of a run is and how fast it opens.

Builds the viewer page of RUN_DIR with :func:`eace_opt.plotting.viewer.write_viewer` in a
temporary folder (``--repeats`` times, timed; plotly is imported before timing), states its
file size, then opens it ``--repeats`` times in the distribution's headless Chromium, a fresh
browser and profile folder each time, viewport 1600 × 1000. Each open is timed in the page,
from navigation start (``performance.now()`` of the new document) until the page is drawn:

    drawn = the first ``plotly_afterplot`` event of the plot, then the 3-D scene's WebGL
            canvas present (non-zero size), then two more animation frames

(the listener is attached by a script the browser runs before the page's own, wrapping
``Plotly.newPlot`` as plotly.js defines it). Console errors and network requests are
collected (there must be none). After the last open, a screenshot of the viewport is saved
and the scene's pixels are checked for content. Writes a Markdown table with the file size,
the open times per repeat and their median, the errors, the browser version and the load
average before and after; exits 1 if a console error or network request was seen or the
scene looks blank.

    .venv/bin/python benchmarks/viewer.py RUN_DIR
    .venv/bin/python benchmarks/viewer.py RUN_DIR --out /tmp/viewer.md \\
        --screenshot /tmp/viewer.png --repeats 2
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from cdp import CHROMIUM, CHROMIUM_FLAGS, DevTools, console_errors, network_requests
from PIL import Image

from eace_opt.plotting.viewer import DIV_ID, write_viewer

WIDTH, HEIGHT = 1600, 1000
"""Viewport of every open (CSS pixels, device scale 1)."""

DRAW_LIMIT_S = 60.0
"""An open that is not drawn within this time fails."""

HOOK = f"""(() => {{
  const times = {{}};
  window.__eaceTimes = times;
  const mark = k => {{ if (!(k in times)) times[k] = performance.now(); }};
  const frames = (n, then) => n ? requestAnimationFrame(() => frames(n - 1, then)) : then();
  const drawn = gd => {{
    mark('afterplot');
    const canvas = gd.querySelector('.gl-container canvas');
    if (canvas && canvas.width && canvas.height) frames(2, () => mark('drawn'));
    else requestAnimationFrame(() => drawn(gd));
  }};
  let plotly;
  Object.defineProperty(window, 'Plotly', {{
    configurable: true,
    get: () => plotly,
    set: p => {{
      plotly = p;
      const newPlot = p.newPlot;
      p.newPlot = function (target, ...rest) {{
        mark('newplot');
        const result = newPlot.call(this, target, ...rest);
        const gd = typeof target === 'string' ? document.getElementById(target) : target;
        if (gd.id === '{DIV_ID}') gd.once('plotly_afterplot', () => drawn(gd));
        return result;
      }};
    }},
  }});
}})()"""
"""Runs before the page's scripts: marks newPlot, the first afterplot and the drawn frame."""

WAIT_DRAWN = f"""new Promise((ok, fail) => {{
  const t = window.__eaceTimes;
  if (!t) return fail(new Error('the timing hook did not run'));
  const poll = () => t.drawn !== undefined ? ok(t)
    : performance.now() > {DRAW_LIMIT_S * 1000:.0f}
      ? fail(new Error('not drawn in {DRAW_LIMIT_S:.0f} s: ' + JSON.stringify(t)))
      : setTimeout(poll, 10);
  poll();
}})"""

LOAD_EVENT = "performance.getEntriesByType('navigation')[0].loadEventEnd"

MAP_TRACE = f"""document.getElementById('{DIV_ID}').data
  .map(t => t.name || '').find(n => n.startsWith('occupied voxels')) || 'no map'"""

SCENE_RECT = """(r => ({x: r.x, y: r.y, width: r.width, height: r.height}))(
  document.querySelector('.gl-container canvas').getBoundingClientRect())"""


@dataclass
class Open:
    """One open of the page: in-page times (ms from navigation start) and what went wrong."""

    load_ms: float
    newplot_ms: float
    afterplot_ms: float
    drawn_ms: float
    errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)


@dataclass
class Shot:
    """The screenshot after the last open, the content of its 3-D scene and the map drawn."""

    png: bytes
    browser: str
    colours: int
    background: float
    map_trace: str

    @property
    def blank(self) -> bool:
        """The scene looks empty (the browser test's thresholds: few colours or background)."""
        return self.colours <= 200 or self.background >= 0.9


def build_page(run_dir: Path, folder: Path, repeats: int) -> tuple[Path, list[float]]:
    """Write the viewer of ``run_dir`` into ``folder`` ``repeats`` times; the page and times."""
    import plotly.subplots  # noqa: F401  (imported before timing)

    page = folder / "viewer.html"
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        write_viewer(run_dir, page, force=True)
        times.append(time.perf_counter() - t0)
    return page, times


def open_page(page: Path, shoot: bool) -> tuple[Open, Shot | None]:
    """Open ``page`` in a fresh headless Chromium; time it, and take the screenshot if asked."""
    with (
        tempfile.TemporaryDirectory(prefix="chromium-") as profile,
        DevTools(Path(profile), timeout=DRAW_LIMIT_S + 10) as browser,
    ):
        for domain in ("Runtime", "Log", "Network", "Page"):
            browser.send(f"{domain}.enable")
        browser.send(
            "Emulation.setDeviceMetricsOverride",
            width=WIDTH,
            height=HEIGHT,
            deviceScaleFactor=1,
            mobile=False,
        )
        browser.send("Page.addScriptToEvaluateOnNewDocument", source=HOOK)
        browser.events.clear()
        browser.send("Page.navigate", url=page.resolve().as_uri())
        browser.wait_event("Page.loadEventFired", timeout=DRAW_LIMIT_S)
        times = browser.js(WAIT_DRAWN)
        result = Open(
            load_ms=float(browser.js(LOAD_EVENT)),
            newplot_ms=float(times["newplot"]),
            afterplot_ms=float(times["afterplot"]),
            drawn_ms=float(times["drawn"]),
        )
        shot = _screenshot(browser) if shoot else None
        result.errors = console_errors(browser.events)
        result.requests = network_requests(browser.events)
    return result, shot


def _screenshot(browser: DevTools) -> Shot:
    """The viewport's PNG and the number of colours and background share of the scene."""
    png = browser.screenshot_png()
    scene = browser.js(SCENE_RECT)
    box = [round(scene[k]) for k in ("x", "y")]
    box += [box[0] + round(scene["width"]), box[1] + round(scene["height"])]
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB").crop(tuple(box)))
    flat = pixels.reshape(-1, 3)
    return Shot(
        png=png,
        browser=browser.version(),
        colours=len(np.unique(flat, axis=0)),
        background=float((flat == flat[0]).all(axis=1).mean()),
        map_trace=str(browser.js(MAP_TRACE)),
    )


def run_title(run_dir: Path) -> str:
    """World, method, seed and tour count from the run's ``tours.json``."""
    log = json.loads((run_dir / "tours.json").read_text())
    cfg = log.get("config", {})
    tours = [t for t in log.get("tours", []) if t.get("kind") != "idle"]
    return (
        f"{log.get('world', '?')} · {cfg.get('method', '?')} · seed {cfg.get('seed', '?')} · "
        f"{len(tours)} tours"
    )


def plotly_js_version(page: Path) -> str:
    """The embedded plotly.js version, read from the page's licence header."""
    head = page.read_text(encoding="utf-8", errors="replace")[:4000]
    start = head.find("plotly.js v")
    return head[start + len("plotly.js ") :].split()[0] if start >= 0 else "?"


def _load() -> str:
    return " / ".join(f"{x:.2f}" for x in os.getloadavg())


def _s(ms: float) -> str:
    return f"{ms / 1000:.2f}"


def _table(opens: list[Open]) -> list[str]:
    """The Markdown table of the opens (seconds) and their medians."""
    lines = [
        "| open | load event (s) | newPlot (s) | afterplot (s) | drawn (s) | console errors "
        "| requests |",
        "|---|---|---|---|---|---|---|",
    ]
    rows: list[tuple[str, list[Open]]] = [(str(k), [o]) for k, o in enumerate(opens, start=1)]
    for label, group in [*rows, ("median", opens)]:
        times = [
            statistics.median(getattr(o, f"{name}_ms") for o in group)
            for name in ("load", "newplot", "afterplot", "drawn")
        ]
        errors = sum(len(o.errors) for o in group)
        requests = sum(len(o.requests) for o in group)
        cells = [label, *(f"{t / 1000:.2f}" for t in times), str(errors), str(requests)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def report(
    args: argparse.Namespace,
    page: Path,
    writes: list[float],
    opens: list[Open],
    shot: Shot,
    loads: tuple[str, str],
) -> str:
    """The Markdown report."""
    size = page.stat().st_size
    drawn = statistics.median(o.drawn_ms for o in opens)
    errors = [e for o in opens for e in o.errors]
    requests = [r for o in opens for r in o.requests]
    shot_link = os.path.relpath(args.screenshot, args.out.parent)
    command = (
        f"python benchmarks/viewer.py {args.run_dir} --out {args.out} "
        f"--screenshot {args.screenshot} --repeats {args.repeats}"
    )
    lines = [
        "# The 3-D viewer in headless Chromium",
        "",
        f"Run: `{args.run_dir}` ({run_title(args.run_dir)}).",
        f"Command: `{command}`.",
        f"Machine: {os.cpu_count()} cores, {platform.machine()}, Python "
        f"{platform.python_version()}; load average (1 / 5 / 15 min, as `uptime`) "
        f"before {loads[0]}, after {loads[1]}.",
        f"Browser: {shot.browser} (`{CHROMIUM}` {' '.join(CHROMIUM_FLAGS)}), a fresh browser "
        f"and profile folder for every open, viewport {WIDTH} × {HEIGHT}.",
        "",
        f"Page: {size:,} bytes ({size / 2**20:.1f} MiB), plotly.js {plotly_js_version(page)} "
        f"embedded, map trace: {shot.map_trace}; `write_viewer` took "
        f"{statistics.median(writes):.2f} s (median of {len(writes)}: "
        f"{', '.join(f'{w:.2f}' for w in writes)} s, wall clock).",
        "",
        "Open times are measured in the page, from navigation start (`performance.now()` of "
        "the new document; the browser's own start is not counted) to: the load event; the "
        "call of `Plotly.newPlot` (plotly.js parsed and run); the first `plotly_afterplot`; "
        "drawn = after that event, the scene's WebGL canvas present and two more animation "
        "frames.",
        "",
        *_table(opens),
        "",
        f"Median drawn under 3 s: {'yes' if drawn < 3000 else 'no'}. Console errors: "
        + ("none." if not errors else "; ".join(f"`{e}`" for e in errors))
        + " Network requests: "
        + ("none." if not requests else ", ".join(requests)),
        "",
        f"Screenshot after open {len(opens)} (scene: {shot.colours:,} colours, "
        f"{100 * shot.background:.0f} % background"
        + ("; it looks blank" if shot.blank else "")
        + "):",
        "",
        f"![viewer]({shot_link})",
        "",
    ]
    return "\n".join(lines)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a folder of 'eace explore'")
    p.add_argument("--out", type=Path, default=Path("benchmarks/results/viewer.md"))
    p.add_argument("--screenshot", type=Path, default=Path("benchmarks/results/viewer-env1.png"))
    p.add_argument("--repeats", type=int, default=5, help="page builds and opens (default 5)")
    args = p.parse_args(argv)
    if args.repeats < 1:
        p.error("--repeats must be >= 1")
    if not Path(CHROMIUM).exists():
        p.error(f"no Chromium at {CHROMIUM} (Debian package 'chromium')")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    load_before = _load()
    with tempfile.TemporaryDirectory(prefix="viewer-") as folder:
        page, writes = build_page(args.run_dir, Path(folder), args.repeats)
        print(f"page {page.stat().st_size:,} bytes; write_viewer {statistics.median(writes):.2f} s")
        opens: list[Open] = []
        shot: Shot | None = None
        for k in range(args.repeats):
            result, taken = open_page(page, shoot=k == args.repeats - 1)
            opens.append(result)
            shot = taken or shot
            print(f"open {k + 1}: drawn {_s(result.drawn_ms)} s, {len(result.errors)} errors")
        assert shot is not None
        text = report(args, page, writes, opens, shot, (load_before, _load()))
    args.screenshot.parent.mkdir(parents=True, exist_ok=True)
    args.screenshot.write_bytes(shot.png)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(f"wrote {args.out} and {args.screenshot}")
    return 1 if shot.blank or any(o.errors or o.requests for o in opens) else 0


if __name__ == "__main__":
    sys.exit(main())
