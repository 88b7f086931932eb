"""The team orienteering text format of Chao, Golden & Wasil (1996).

::

    n 32           number of points, start and end included
    m 2            number of vehicles
    tmax 7.5       time budget of each vehicle
    x  y  S        one line per point: coordinates and score
    ...

The first point is the start and the last point the end of every vehicle's path; the instance
keeps the file order (start index 0, end index ``n - 1``). Travel times are real-valued
Euclidean distances. Fields are separated by any whitespace (TAB in the published files);
blank lines are skipped; LF and CRLF line ends are accepted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from eace_opt.errors import InstanceFormatError, InvalidInstanceError
from eace_opt.instance import OPInstance, euclidean_matrix
from eace_opt.io.classic import read_points
from eace_opt.io.common import (
    PathLike,
    format_number,
    parse_float,
    parse_int,
    read_lines,
    write_text,
)

__all__ = ["HEADER", "looks_like_top", "read_top", "write_top"]

HEADER = ("n", "m", "tmax")
"""The three header keys, in file order."""


def looks_like_top(first_fields: list[str]) -> bool:
    """Whether a file's first non-blank line (split) opens the TOP format (``n <count>``)."""
    return len(first_fields) == 2 and first_fields[0] == "n"


def read_top(path: PathLike, *, name: str | None = None) -> OPInstance:
    """Read a Chao TOP file; errors name the file and the line."""
    rows = [(i + 1, s.split()) for i, s in enumerate(read_lines(path)) if s.strip()]
    if len(rows) < 3:
        raise InstanceFormatError(
            "needs the header lines 'n N', 'm M' and 'tmax T'",
            path=str(path),
            line=rows[-1][0] if rows else 1,
        )
    values: dict[str, float] = {}
    for (line, fields), key in zip(rows[:3], HEADER, strict=True):
        if len(fields) != 2 or fields[0] != key:
            raise InstanceFormatError(
                f"header line must be '{key} <number>', got {' '.join(fields)[:40]!r}",
                path=str(path),
                line=line,
            )
        values[key] = (
            parse_float(fields[1], path=path, line=line, what=key)
            if key == "tmax"
            else parse_int(fields[1], path=path, line=line, what=key)
        )
    n, m, tmax = int(values["n"]), int(values["m"]), values["tmax"]
    points = rows[3:]
    if n < 2:
        raise InstanceFormatError(
            f"n: {n} points (a start and an end needed)", path=str(path), line=rows[0][0]
        )
    if m < 1:
        raise InstanceFormatError(f"m: {m} vehicles (at least 1)", path=str(path), line=rows[1][0])
    if tmax < 0:
        raise InstanceFormatError(f"tmax: {tmax:g} is negative", path=str(path), line=rows[2][0])
    if len(points) != n:
        raise InstanceFormatError(
            f"n says {n} points, the file has {len(points)} point lines",
            path=str(path),
            line=points[-1][0] if points else rows[2][0],
        )
    coords, scores, dist = read_points(points, path)
    try:
        return OPInstance(
            rewards=scores,
            dist=dist,
            start=0,
            end=n - 1,
            budget=tmax,
            name=name or Path(path).stem,
            vehicles=m,
            coords=coords,
            metadata={"format": "top", "distance": "euclidean"},
        )
    except InvalidInstanceError as exc:
        raise InstanceFormatError(str(exc), path=str(path)) from exc


def write_top(instance: OPInstance, path: PathLike, *, force: bool = False) -> Path:
    """Write an instance with 2-D real Euclidean coordinates in the Chao TOP format.

    The start is written first and the end last, the other points in index order between,
    so an instance read from a TOP file writes back byte-equivalent numbers. Tours (start =
    end), instances without 2-D coordinates and instances whose distances are not the real
    Euclidean ones cannot be written in this format. Lines end with LF.
    """
    if instance.is_tour:
        raise InvalidInstanceError(
            "the TOP format holds open paths (start != end); use JSON", field="end"
        )
    coords = instance.coords
    if coords is None or coords.shape[1] != 2:
        raise InvalidInstanceError("the TOP format needs 2-D coordinates", field="coords")
    if not np.allclose(euclidean_matrix(coords), instance.dist, rtol=1e-12, atol=1e-9):
        raise InvalidInstanceError(
            "distances are not the real Euclidean distances of the coordinates", field="dist"
        )
    s, t = instance.start, instance.end
    order = [s, *(k for k in range(instance.num_nodes) if k not in (s, t)), t]
    lines = [
        f"n {instance.num_nodes}",
        f"m {instance.vehicles}",
        f"tmax {format_number(instance.budget)}",
    ]
    lines += [
        "\t".join(format_number(x) for x in (coords[k, 0], coords[k, 1], instance.rewards[k]))
        for k in order
    ]
    return write_text(path, "\n".join(lines) + "\n", force=force)
