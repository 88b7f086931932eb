"""The classic OP text format of the Tsiligirides (1984) and Chao et al. (1996) sets.

::

    Tmax  P        budget of each path and number of paths (1: the single-vehicle OP; more:
                   the team OP, one vehicle per path)
    x  y  S        one line per point: coordinates and score
    ...

The first point is the start, the second the end; the instance keeps the file order, so the
start is index 0 and the end index 1. Distances are real-valued Euclidean distances. Fields
are separated by any whitespace; blank lines are skipped; LF and CRLF line ends are accepted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from eace_opt.errors import InstanceFormatError, InvalidInstanceError
from eace_opt.instance import OPInstance, euclidean_matrix
from eace_opt.io.common import (
    PathLike,
    check_node_count,
    format_number,
    parse_float,
    parse_int,
    parse_score,
    read_lines,
    write_text,
)

__all__ = ["read_classic", "read_points", "write_classic"]


def read_points(
    points: list[tuple[int, list[str]]], path: PathLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coordinates, scores and real Euclidean distances of ``x y score`` point lines given as
    (line number, fields); errors name the file and the line (shared with the TOP format)."""
    check_node_count(len(points), path=path)
    coords = np.empty((len(points), 2))
    scores = np.empty(len(points))
    for k, (line, fields) in enumerate(points):
        if len(fields) != 3:
            raise InstanceFormatError(
                f"point line must be 'x y score' (3 fields), got {len(fields)}",
                path=str(path),
                line=line,
            )
        coords[k, 0] = parse_float(fields[0], path=path, line=line, what="x")
        coords[k, 1] = parse_float(fields[1], path=path, line=line, what="y")
        scores[k] = parse_score(fields[2], path=path, line=line)
    with np.errstate(all="ignore"):
        dist = euclidean_matrix(coords)
    too_far = np.argwhere(~np.isfinite(dist))
    if too_far.size:
        i, j = (int(x) for x in too_far[0])
        raise InstanceFormatError(
            f"coordinates too large: the distance of points {i} and {j} overflows",
            path=str(path),
            line=points[i][0],
        )
    return coords, scores, dist


def read_classic(path: PathLike, *, name: str | None = None) -> OPInstance:
    """Read a classic OP file; errors name the file and the line."""
    lines = read_lines(path)
    rows = [(i + 1, s.split()) for i, s in enumerate(lines) if s.strip()]
    head_line, head = rows[0]
    if len(head) != 2:
        raise InstanceFormatError(
            f"first line must be 'budget paths' (2 fields), got {len(head)} fields",
            path=str(path),
            line=head_line,
        )
    budget = parse_float(head[0], path=path, line=head_line, what="budget")
    if budget < 0:
        raise InstanceFormatError(f"budget: {head[0]} is negative", path=str(path), line=head_line)
    paths = parse_int(head[1], path=path, line=head_line, what="number of paths")
    if paths < 1:
        raise InstanceFormatError(
            f"number of paths: {paths} (at least 1)", path=str(path), line=head_line
        )
    points = rows[1:]
    if len(points) < 2:
        raise InstanceFormatError(
            f"needs a start and an end point, found {len(points)} point line(s)",
            path=str(path),
            line=points[-1][0] if points else head_line,
        )
    label = name or Path(path).stem
    coords, scores, dist = read_points(points, path)
    try:
        return OPInstance(
            rewards=scores,
            dist=dist,
            start=0,
            end=1,
            budget=budget,
            name=label,
            vehicles=paths,
            coords=coords,
            metadata={"format": "classic", "distance": "euclidean"},
        )
    except InvalidInstanceError as exc:
        raise InstanceFormatError(str(exc), path=str(path)) from exc


def write_classic(instance: OPInstance, path: PathLike, *, force: bool = False) -> Path:
    """Write an open-path instance with 2-D Euclidean coordinates in the classic format.

    The start is written first and the end second, the other points in index order, so an
    instance with ``start=0, end=1`` reads back with the same node order. Tours
    (start = end), instances without 2-D coordinates and instances whose distances are not
    the real Euclidean ones cannot be written in this format.
    """
    if instance.is_tour:
        raise InvalidInstanceError(
            "the classic OP format holds open paths (start != end); use OPLib or JSON",
            field="end",
        )
    coords = instance.coords
    if coords is None or coords.shape[1] != 2:
        raise InvalidInstanceError("the classic OP format needs 2-D coordinates", field="coords")
    if not np.allclose(euclidean_matrix(coords), instance.dist, rtol=1e-12, atol=1e-9):
        raise InvalidInstanceError(
            "distances are not the real Euclidean distances of the coordinates", field="dist"
        )
    s, t = instance.start, instance.end
    order = [s, t, *(k for k in range(instance.num_nodes) if k not in (s, t))]
    lines = [f"{format_number(instance.budget)}\t{instance.vehicles}"]
    lines += [
        "\t".join(
            (
                format_number(coords[k, 0]),
                format_number(coords[k, 1]),
                format_number(instance.rewards[k]),
            )
        )
        for k in order
    ]
    return write_text(path, "\n".join(lines) + "\n", force=force)
