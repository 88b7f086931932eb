"""Layouts of the test worlds: boxes and bounds of every environment, by name.

Conventions (see :mod:`eace_opt.exploration.worlds`): metres, z up, a one-voxel floor slab
below ``z = 0``, 0.2 m bounding walls, no ceiling, both robots start at the origin (free).
Heights that matter, from Table I: the UAV flies with its centre in [1.0 m, world top -
0.2 m] and needs ``min_flight_z_m + body_half_m = 1.2 m`` of clearance; the UGV body is
0.5 m tall; its LiDAR sees nothing above ``0.4 m + 5 m · tan 15° = 1.74 m``.

- **env1** (14 × 14 × 3 m): a 6 m tunnel hall 0.8 m high (the UGV drives in, the UAV
  cannot) entered by two 1.2 m mouths on opposite sides with a baffle between them, so the
  UAV's camera sees only the first metre or so through a mouth; scaffolding platforms at
  1.9 m and 2.2 m with objects on top (above the LiDAR's reach, below the UAV's ceiling);
  shelves, crates, an occluding wall with a door, pillars, an open centre.
- **env2** (14 × 11.2 × 3 m): six rooms around a 1.8 m corridor, each with a 1.8-2.0 m
  door from it under a 2.0-2.2 m lintel, and a door through every 2.4 m room divider, so
  neighbouring rooms and the corridor form loops; a mezzanine, shelves along a
  cross-aisle, pillars, tables the UGV drives under, an L-shaped 1.5 m partition, a low
  skirted stage whose crawl space only the UGV enters. The corridor stays wider than the
  UGV end to end.
- **env3** (12 × 12 × 3 m): one small cluttered room.
- **env1-large** (20 × 20 × 4 m) and **env2-large** (30 × 25 × 4 m): the earlier, larger
  versions of Env 1 and 2 (4-8 times the paper's scale), kept for a scaling study.
- **lab** (6 × 6 × 3 m): the hardware experiment; tree-like obstacles (trunks, canopies at
  the UAV's height, bushes at the UGV's) occlude both planar sensors.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from eace_opt.boxes import Box

__all__ = ["ENVIRONMENTS", "EnvSpec"]


@dataclass(frozen=True)
class EnvSpec:
    """One environment: its layout builder (resolution -> boxes and bounds) and scenario."""

    build: Callable[[float], dict[str, Any]]
    scenario: str = "simulation"
    description: str = ""


def _frame(x0: float, y0: float, x1: float, y1: float, h: float, r: float) -> list[Box]:
    """Floor slab (one voxel thick, below z = 0) and 0.2 m bounding walls of height ``h``."""
    t = 0.2
    return [
        Box((x0, y0, -r), (x1, y1, 0.0), "floor"),
        Box((x0, y0, 0.0), (x1, y0 + t, h), "wall"),
        Box((x0, y1 - t, 0.0), (x1, y1, h), "wall"),
        Box((x0, y0 + t, 0.0), (x0 + t, y1 - t, h), "wall"),
        Box((x1 - t, y0 + t, 0.0), (x1, y1 - t, h), "wall"),
    ]


def _platform(
    x0: float, y0: float, x1: float, y1: float, z: float, kind: str = "scaffold"
) -> list[Box]:
    """Slab ``[x0, x1] × [y0, y1]`` of 0.1 m at height ``z`` on four 0.2 m posts."""
    p = 0.2
    posts = [
        Box((x0, y0, 0.0), (x0 + p, y0 + p, z), kind),
        Box((x1 - p, y0, 0.0), (x1, y0 + p, z), kind),
        Box((x0, y1 - p, 0.0), (x0 + p, y1, z), kind),
        Box((x1 - p, y1 - p, 0.0), (x1, y1, z), kind),
    ]
    return [*posts, Box((x0, y0, z), (x1, y1, z + 0.1), kind)]


def _table(x0: float, y0: float, x1: float, y1: float, z: float) -> list[Box]:
    """Table top at height ``z`` on 0.1 m legs (free space underneath)."""
    return _platform(x0, y0, x1, y1, z, kind="clutter")


def _wall_x(
    y: float, x0: float, x1: float, h: float, doors: Sequence[tuple[float, float]], lintel: float
) -> list[Box]:
    """Wall along x at ``y`` (0.2 m thick) with door gaps ``[a, b]`` up to ``lintel``."""
    out, cur = [], x0
    for a, b in sorted(doors):
        if a > cur:
            out.append(Box((cur, y - 0.1, 0.0), (a, y + 0.1, h), "wall"))
        if lintel < h:
            out.append(Box((a, y - 0.1, lintel), (b, y + 0.1, h), "wall"))
        cur = b
    if x1 > cur:
        out.append(Box((cur, y - 0.1, 0.0), (x1, y + 0.1, h), "wall"))
    return out


def _wall_y(
    x: float, y0: float, y1: float, h: float, doors: Sequence[tuple[float, float]], lintel: float
) -> list[Box]:
    """Wall along y at ``x`` (0.2 m thick) with door gaps ``[a, b]`` up to ``lintel``."""
    out, cur = [], y0
    for a, b in sorted(doors):
        if a > cur:
            out.append(Box((x - 0.1, cur, 0.0), (x + 0.1, a, h), "wall"))
        if lintel < h:
            out.append(Box((x - 0.1, a, lintel), (x + 0.1, b, h), "wall"))
        cur = b
    if y1 > cur:
        out.append(Box((x - 0.1, cur, 0.0), (x + 0.1, y1, h), "wall"))
    return out


def _env1_large(r: float) -> dict[str, Any]:
    H = 4.0
    boxes = _frame(-10.0, -10.0, 10.0, 10.0, H, r)
    # Tunnel block x in [1, 8.4]: passage y in [-6.6, -5.4], 0.8 m high, roof up to 2 m.
    boxes += [
        Box((1.0, -7.6, 0.0), (8.4, -6.6, 2.0), "tunnel"),
        Box((1.0, -5.4, 0.0), (8.4, -4.4, 2.0), "tunnel"),
        Box((1.0, -6.6, 0.8), (8.4, -5.4, 2.0), "tunnel"),
        Box((3.5, -6.6, 0.0), (3.9, -6.3, 0.4), "object"),
        Box((6.0, -5.7, 0.0), (6.4, -5.4, 0.5), "object"),
    ]
    # Scaffolding: platforms at 2.2 m and 2.6 m with objects on top, a crate underneath.
    boxes += _platform(-8.5, 4.5, -5.5, 7.5, 2.2)
    boxes += _platform(-4.5, 5.5, -2.5, 8.5, 2.6)
    boxes += [
        Box.at(-7.6, 5.4, 0.6, 0.6, 0.5, "object", z=2.3),
        Box.at(-6.3, 6.6, 0.8, 0.4, 0.3, "object", z=2.3),
        Box.at(-3.5, 7.0, 0.6, 0.6, 0.4, "object", z=2.7),
        Box.at(-7.0, 6.0, 0.8, 0.8, 0.6, "clutter"),
    ]
    # Cluttered north-east: shelves, crates, a low obstacle the UAV flies over.
    boxes += [
        Box((3.0, 3.0, 0.0), (3.4, 6.0, 2.4), "clutter"),
        Box((5.6, 4.0, 0.0), (6.0, 8.0, 2.4), "clutter"),
        Box.at(7.6, 3.0, 1.0, 1.0, 0.8),
        Box.at(7.8, 6.6, 0.8, 0.8, 1.2),
        Box.at(4.4, 7.8, 0.8, 0.8, 0.5),
        Box.at(7.2, 8.8, 1.6, 1.0, 0.4),
    ]
    # Occluding wall in the west with a 1.2 m door, pillars and crates in the south-west.
    boxes += [
        Box((-9.8, -2.1, 0.0), (-7.0, -1.9, 2.6), "wall"),
        Box((-5.8, -2.1, 0.0), (-3.0, -1.9, 2.6), "wall"),
        Box.at(-6.0, -6.0, 0.4, 0.4, H),
        Box.at(-3.6, -7.6, 0.4, 0.4, H),
        Box.at(-7.6, -4.6, 1.2, 0.8, 1.0),
        Box.at(-4.6, -4.6, 1.0, 1.0, 0.9),
    ]
    # A few objects in the open centre.
    boxes += [Box.at(2.0, -2.0, 0.6, 0.6, 0.6), Box.at(-2.0, 2.6, 0.6, 1.2, 1.5)]
    return {"boxes": boxes, "bounds_min": (-10.0, -10.0, -r), "bounds_max": (10.0, 10.0, H)}


def _env2_large(r: float) -> dict[str, Any]:
    H = 4.0
    x0, y0, x1, y1 = -5.0, -5.0, 25.0, 20.0
    boxes = _frame(x0, y0, x1, y1, H, r)
    inner = (x0 + 0.2, x1 - 0.2)
    # Corridor y in [6.6, 8.4] with doors to every room (lintels at 2.2 m).
    boxes += _wall_x(6.5, *inner, H, [(1.0, 2.4), (9.0, 10.4), (19.0, 20.4)], 2.2)
    boxes += _wall_x(8.5, *inner, H, [(-1.0, 0.4), (11.0, 12.4), (17.0, 18.4)], 2.2)
    # Room dividers: low (2.4 m) in the south block, full height in the north block.
    boxes += _wall_y(5.0, y0 + 0.2, 6.4, 2.4, [(1.0, 2.4)], 2.2)
    boxes += _wall_y(15.0, y0 + 0.2, 6.4, 2.4, [], 2.2)
    boxes += _wall_y(5.0, 8.6, y1 - 0.2, H, [], 2.2)
    boxes += _wall_y(15.0, 8.6, y1 - 0.2, H, [(13.0, 14.4)], 2.2)
    # Room 1 (start): crate, table, shelf.
    boxes += [Box.at(-3.0, -3.0, 1.0, 1.0, 1.0), Box((-4.6, 1.0, 0.0), (-4.2, 5.0, 2.0))]
    boxes += _table(1.8, 3.0, 3.4, 3.8, 0.8)
    # Room 2: pillars, crate, pallet.
    boxes += [Box.at(px, py, 0.4, 0.4, H) for px in (8.0, 12.0) for py in (-2.0, 3.0)]
    boxes += [Box.at(10.0, 0.6, 1.0, 1.0, 1.0), Box.at(13.4, 4.6, 1.2, 1.2, 0.3)]
    # Room 3: aisle of shelves.
    boxes += [Box((17.0, yy - 0.2, 0.0), (21.0, yy + 0.2, 2.2)) for yy in (-2.0, 1.6, 4.4)]
    boxes += [Box.at(23.0, -3.0, 1.0, 1.0, 1.4)]
    # Room 4: L-shaped partition, crates, table.
    boxes += [
        Box((-2.0, 12.0, 0.0), (3.0, 12.2, 2.5), "wall"),
        Box((2.8, 12.2, 0.0), (3.0, 16.0, 2.5), "wall"),
        Box.at(-3.0, 17.0, 0.8, 0.8, 0.8),
        Box.at(1.0, 18.6, 1.2, 0.8, 1.6),
    ]
    boxes += _table(-0.8, 10.0, 0.8, 10.8, 0.8)
    # Room 5: central stack and a mezzanine at 2.4 m with an object on top.
    boxes += [Box.at(10.0, 14.0, 2.0, 2.0, 3.0)]
    boxes += _platform(11.0, 17.0, 14.6, 19.6, 2.4)
    boxes += [Box.at(12.6, 18.4, 0.8, 0.8, 0.5, "object", z=2.5)]
    # Room 6: crates of mixed heights and a table the UGV can pass under.
    boxes += [
        Box.at(17.0, 11.0, 0.8, 0.8, 0.6),
        Box.at(19.6, 11.6, 1.0, 0.8, 1.8),
        Box.at(22.0, 10.6, 0.8, 0.8, 1.0),
        Box.at(18.0, 16.0, 1.2, 1.2, 1.2),
        Box.at(21.0, 17.6, 0.8, 1.6, 0.8),
        Box.at(23.4, 14.0, 0.8, 0.8, 1.6),
    ]
    boxes += _table(20.0, 13.0, 22.4, 14.2, 0.7)
    # Corridor obstacle.
    boxes += [Box.at(12.0, 7.5, 0.6, 0.6, 0.9)]
    return {"boxes": boxes, "bounds_min": (x0, y0, -r), "bounds_max": (x1, y1, H)}


def _tunnel_hall(x0: float, x1: float, y0: float, y1: float) -> list[Box]:
    """Low hall ``[x0, x1] × [y0, y1]`` (0.8 m inside, roof to 1.4 m) against the south wall.

    Mouths: 1.2 m at the north of both ends; a baffle in the middle leaves a 1.2 m gap at
    the south, so the way through is a slalom and no straight line joins the two mouths.
    """
    t, roof, top = 0.2, 0.8, 1.4
    mid = (x0 + x1) / 2
    return [
        Box((x0, y0, roof), (x1, y1, top), "tunnel"),
        Box((x0, y1 - t, 0.0), (x1, y1, roof), "tunnel"),
        Box((x0, y0, 0.0), (x0 + t, y1 - t - 1.2, roof), "tunnel"),
        Box((x1 - t, y0, 0.0), (x1, y1 - t - 1.2, roof), "tunnel"),
        Box((mid - 0.1, y0 + 1.2, 0.0), (mid + 0.1, y1 - t, roof), "tunnel"),
        Box.at(x0 + 1.4, y0 + 0.6, 0.4, 0.4, 0.4, "object"),
        Box.at(x1 - 1.6, y1 - 0.8, 0.4, 0.4, 0.5, "object"),
    ]


def _env1(r: float) -> dict[str, Any]:
    H = 3.0
    boxes = _frame(-7.0, -7.0, 7.0, 7.0, H, r)
    boxes += _tunnel_hall(0.4, 6.4, -6.8, -3.0)
    # Scaffolding: platforms at 1.9 m and 2.2 m with objects on top, a crate underneath.
    boxes += _platform(-6.0, 2.4, -3.0, 5.4, 1.9)
    boxes += _platform(-2.4, 4.0, 0.0, 6.6, 2.2)
    boxes += [
        Box.at(-5.2, 3.2, 0.6, 0.6, 0.4, "object", z=2.0),
        Box.at(-3.9, 4.6, 0.8, 0.4, 0.3, "object", z=2.0),
        Box.at(-1.2, 5.8, 0.6, 0.6, 0.2, "object", z=2.3),
        Box.at(-4.6, 4.0, 0.8, 0.8, 0.6, "clutter"),
    ]
    # Cluttered north-east: shelves above the LiDAR's reach, crates, a low box.
    boxes += [
        Box((1.8, 1.8, 0.0), (2.2, 4.2, 2.2), "clutter"),
        Box((3.8, 2.6, 0.0), (4.2, 5.6, 2.2), "clutter"),
        Box.at(5.6, 2.0, 1.0, 1.0, 0.8),
        Box.at(5.6, 5.0, 0.8, 0.8, 1.2),
        Box.at(3.0, 5.8, 0.8, 0.8, 0.5),
    ]
    # Occluding wall in the west with a 1.2 m door, pillars and crates in the south-west.
    boxes += [
        Box((-6.8, -1.4, 0.0), (-4.6, -1.2, 2.4), "wall"),
        Box((-3.4, -1.4, 0.0), (-1.8, -1.2, 2.4), "wall"),
        Box.at(-4.4, -4.4, 0.4, 0.4, H),
        Box.at(-2.2, -5.6, 0.4, 0.4, H),
        Box.at(-5.6, -3.4, 1.2, 0.8, 1.0),
        Box.at(-3.2, -3.2, 1.0, 1.0, 0.9),
    ]
    # A few objects in the open centre.
    boxes += [Box.at(1.4, -1.6, 0.6, 0.6, 0.6), Box.at(-1.6, 1.8, 0.6, 1.2, 1.5)]
    return {"boxes": boxes, "bounds_min": (-7.0, -7.0, -r), "bounds_max": (7.0, 7.0, H)}


def _stage(x0: float, y0: float, x1: float, y1: float, mouth: tuple[float, float]) -> list[Box]:
    """Low stage ``[x0, x1] × [y0, y1]`` 0.8 m high (top 0.1 m thick) skirted on all sides
    but a mouth ``[a, b]`` in x on its north side: a crawl space only the UGV drives into."""
    t, top = 0.1, 0.8
    a, b = mouth
    return [
        Box((x0, y0, top - t), (x1, y1, top), "clutter"),
        Box((x0, y0, 0.0), (x1, y0 + t, top - t), "clutter"),
        Box((x0, y0 + t, 0.0), (x0 + t, y1, top - t), "clutter"),
        Box((x1 - t, y0 + t, 0.0), (x1, y1, top - t), "clutter"),
        Box((x0 + t, y1 - t, 0.0), (a, y1, top - t), "clutter"),
        Box((b, y1 - t, 0.0), (x1 - t, y1, top - t), "clutter"),
        Box.at(x0 + 0.6, y0 + 0.5, 0.4, 0.4, 0.4, "object"),
    ]


def _env2(r: float) -> dict[str, Any]:
    H = 3.0
    x0, y0, x1, y1 = -3.0, -1.8, 11.0, 9.4
    boxes = _frame(x0, y0, x1, y1, H, r)
    inner = (x0 + 0.2, x1 - 0.2)
    # Corridor y in [3.6, 5.4]; doors to every room (lintels at 2.2 m south, 2.0 m north).
    boxes += _wall_x(3.5, *inner, H, [(0.0, 2.0), (3.8, 5.8), (8.8, 10.6)], 2.2)
    boxes += _wall_x(5.5, *inner, H, [(0.0, 1.8), (4.8, 6.8), (7.8, 9.8)], 2.0)
    # Room dividers 2.4 m high, each with a door between its two rooms.
    boxes += _wall_y(2.0, y0 + 0.2, 3.4, 2.4, [(-0.4, 1.6)], 2.2)
    boxes += _wall_y(7.0, y0 + 0.2, 3.4, 2.4, [(0.1, 1.5)], 2.2)
    boxes += _wall_y(2.0, 5.6, y1 - 0.2, 2.4, [(7.8, 9.0)], 2.0)
    boxes += _wall_y(7.0, 5.6, y1 - 0.2, 2.4, [(7.0, 9.0)], 2.0)
    # Room 1 (start): crate, shelf, table.
    boxes += [Box.at(-2.0, -0.8, 0.8, 0.8, 1.0), Box((-2.8, 0.6, 0.0), (-2.4, 3.0, 2.0))]
    boxes += _table(0.4, 1.8, 1.8, 2.6, 0.8)
    # Room 2: pillars, crate, a low stage the UAV cannot get under.
    boxes += [Box.at(px, py, 0.4, 0.4, H) for px in (3.4, 5.6) for py in (1.0, 2.6)]
    boxes += [Box.at(4.5, 2.0, 1.0, 1.0, 1.0)]
    boxes += _stage(3.0, -1.6, 6.8, -0.1, (4.0, 5.2))
    # Room 3: shelves along x, their aisles open onto a cross-aisle under the door.
    boxes += [Box((7.4, yy - 0.2, 0.0), (9.0, yy + 0.2, 2.2)) for yy in (-0.2, 1.8)]
    boxes += [Box.at(10.3, -1.1, 0.6, 0.6, 1.4)]
    # Room 4: L-shaped partition, crate, table.
    boxes += [
        Box((-1.6, 7.4, 0.0), (1.0, 7.6, 1.5), "wall"),
        Box((-1.6, 7.6, 0.0), (-1.4, 8.6, 1.5), "wall"),
        Box.at(-2.2, 8.7, 0.8, 0.8, 0.8),
    ]
    boxes += _table(-2.4, 6.0, -1.0, 6.8, 0.8)
    # Room 5: central stack and a mezzanine at 2.2 m with an object on top.
    boxes += [Box.at(3.6, 7.2, 1.2, 1.2, 2.6)]
    boxes += _platform(4.4, 7.6, 6.8, 9.2, 2.2)
    boxes += [Box.at(5.6, 8.4, 0.8, 0.8, 0.4, "object", z=2.3)]
    # Room 6: crates of mixed heights and a table the UGV can pass under.
    boxes += [
        Box.at(7.8, 6.3, 0.6, 0.6, 0.6),
        Box.at(9.2, 7.0, 1.0, 0.8, 1.8),
        Box.at(10.4, 6.3, 0.6, 0.6, 1.0),
        Box.at(7.9, 8.6, 0.8, 0.8, 1.2),
        Box.at(10.4, 8.6, 0.6, 1.0, 1.6),
    ]
    boxes += _table(8.8, 7.8, 10.0, 8.6, 0.7)
    # Corridor obstacle.
    boxes += [Box.at(3.0, 5.1, 0.6, 0.6, 0.9)]
    return {"boxes": boxes, "bounds_min": (x0, y0, -r), "bounds_max": (x1, y1, H)}


def _env3(r: float) -> dict[str, Any]:
    H = 3.0
    boxes = _frame(-6.0, -6.0, 6.0, 6.0, H, r)
    boxes += [
        Box((-5.8, 2.0, 0.0), (-1.6, 2.2, 2.2), "wall"),
        Box.at(2.6, 2.6, 1.0, 1.0, 1.0),
        Box.at(4.0, -1.0, 0.8, 1.6, 1.4),
        Box.at(-3.6, -3.6, 1.2, 0.8, 0.6),
        Box.at(1.6, -4.0, 0.6, 0.6, 2.0),
        Box((3.8, 3.0, 0.0), (4.2, 5.6, 2.0)),
        Box.at(-1.0, -2.0, 0.4, 0.4, H),
    ]
    boxes += _table(-4.6, 3.4, -2.4, 4.6, 0.7)
    boxes += _platform(-1.0, 4.6, 1.0, 5.8, 1.9)
    boxes += [Box.at(0.0, 5.2, 0.6, 0.6, 0.4, "object", z=2.0)]
    return {"boxes": boxes, "bounds_min": (-6.0, -6.0, -r), "bounds_max": (6.0, 6.0, H)}


def _tree(x: float, y: float, canopy: tuple[float, float, float, float], bush: float) -> list[Box]:
    """A tree: 0.2 m trunk to 1.6 m, a canopy ``(dx, dy, sx, sy)`` from 0.8 to 1.5 m
    offset from the trunk, and a bush of width ``bush`` (0 for none) up to 0.5 m."""
    dx, dy, sx, sy = canopy
    out = [
        Box.at(x, y, 0.2, 0.2, 1.6, "object"),
        Box.at(x + dx, y + dy, sx, sy, 0.7, "clutter", z=0.8),
    ]
    if bush > 0:
        out.append(Box.at(x - dx / 2, y - dy / 2, bush, bush, 0.5, "clutter"))
    return out


def _lab(r: float) -> dict[str, Any]:
    H = 3.0
    boxes = _frame(-3.0, -3.0, 3.0, 3.0, H, r)
    boxes += _tree(-1.4, 1.2, (0.2, 0.0, 0.8, 0.6), 0.6)
    boxes += _tree(1.2, 1.6, (-0.2, 0.2, 0.6, 0.8), 0.0)
    boxes += _tree(1.6, -1.0, (0.0, -0.2, 0.8, 0.8), 0.6)
    boxes += _tree(-1.2, -1.6, (0.2, 0.2, 0.6, 0.6), 0.4)
    boxes += _tree(0.2, 2.2, (0.0, 0.0, 0.6, 0.4), 0.4)
    boxes += [Box.at(-2.4, 0.0, 0.4, 0.8, 0.4, "clutter"), Box.at(2.4, 0.4, 0.4, 0.4, 1.3)]
    return {"boxes": boxes, "bounds_min": (-3.0, -3.0, -r), "bounds_max": (3.0, 3.0, H)}


ENVIRONMENTS: dict[str, EnvSpec] = {
    "env1": EnvSpec(_env1, description="14 x 14 x 3 m: tunnel hall, scaffolding"),
    "env2": EnvSpec(_env2, description="14 x 11.2 x 3 m: six rooms around a corridor"),
    "env3": EnvSpec(_env3, description="12 x 12 x 3 m: one cluttered room"),
    "env1-large": EnvSpec(_env1_large, description="20 x 20 x 4 m: earlier Env 1"),
    "env2-large": EnvSpec(_env2_large, description="30 x 25 x 4 m: earlier Env 2"),
    "lab": EnvSpec(_lab, scenario="lab", description="6 x 6 x 3 m: trees, planar sensors"),
}
"""Environment name -> layout and scenario (:data:`eace_opt.robots.SCENARIOS`)."""
