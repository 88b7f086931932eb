"""OPLib instances (TSPLIB-like ``.oplib`` files, Kobeaga et al.) and EA4OP ``.sol`` files.

An OPLib instance is a closed tour from the depot whose score counts. Header lines are
``KEY : value`` (split on the first ``:``; unknown keys are kept in ``metadata['header']``
and otherwise ignored). Sections: ``NODE_COORD_SECTION``, ``EDGE_WEIGHT_SECTION``,
``DISPLAY_DATA_SECTION`` (drawing coordinates only), ``NODE_SCORE_SECTION``,
``DEPOT_SECTION``, ``EOF``. Distances are TSPLIB integers (see :mod:`eace_opt.io.tsplib`).
Instance nodes keep the file order (coordinate order; ids ``1..n`` for explicit matrices)
and the file ids are kept in ``node_ids``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from eace_opt.errors import InstanceFormatError, InvalidInstanceError
from eace_opt.instance import OPInstance
from eace_opt.io.common import (
    PathLike,
    check_node_count,
    format_number,
    is_number,
    parse_float,
    parse_int,
    parse_score,
    read_lines,
    write_text,
)
from eace_opt.io.tsplib import (
    COORD_TYPES,
    EXPLICIT_FORMATS,
    coord_distances,
    expected_weight_count,
    matrix_from_weights,
)

__all__ = ["read_oplib", "read_oplib_solution", "write_oplib"]

SECTIONS = (
    "NODE_COORD_SECTION",
    "EDGE_WEIGHT_SECTION",
    "DISPLAY_DATA_SECTION",
    "NODE_SCORE_SECTION",
    "DEPOT_SECTION",
    "NODE_SEQUENCE_SECTION",
)


@dataclass
class _Parsed:
    """Raw content of a TSPLIB-like file: header values (with lines) and section rows."""

    header: dict[str, tuple[str, int]] = field(default_factory=dict)
    sections: dict[str, tuple[int, list[tuple[int, list[str]]]]] = field(default_factory=dict)
    last_line: int = 0


def _parse(path: PathLike) -> _Parsed:
    lines = read_lines(path)
    out = _Parsed(last_line=len(lines))
    current: list[tuple[int, list[str]]] | None = None
    for i, raw in enumerate(lines, start=1):
        s = raw.strip()
        if not s:
            continue
        token = s.split()[0].rstrip(":").upper()
        if token == "EOF":
            break
        if token in SECTIONS and (s.upper() == token or s.split(":", 1)[-1].strip() == ""):
            if token in out.sections:
                raise InstanceFormatError(f"{token} appears twice", path=str(path), line=i)
            current = []
            out.sections[token] = (i, current)
            continue
        if current is not None and is_number(token):
            current.append((i, s.split()))
            continue
        if ":" not in s:
            raise InstanceFormatError(
                f"expected 'KEY : value' or a section name, got {s[:40]!r}",
                path=str(path),
                line=i,
            )
        key, value = s.split(":", 1)
        key = key.strip().upper()
        if key in out.header:
            raise InstanceFormatError(f"{key} appears twice", path=str(path), line=i)
        out.header[key] = (value.strip(), i)
        current = None
    return out


def _require(p: _Parsed, key: str, path: PathLike) -> tuple[str, int]:
    if key not in p.header:
        raise InstanceFormatError(f"missing {key}", path=str(path))
    return p.header[key]


def _section(p: _Parsed, name: str, path: PathLike) -> tuple[int, list[tuple[int, list[str]]]]:
    if name not in p.sections:
        raise InstanceFormatError(f"missing {name}", path=str(path))
    return p.sections[name]


def _node_rows(
    p: _Parsed, name: str, path: PathLike, n: int, width: int, what: tuple[str, ...]
) -> tuple[list[int], np.ndarray]:
    """Rows ``id v1 .. v{width}`` of a section: ids and values (n, width), in file order."""
    start_line, rows = _section(p, name, path)
    dim_line = p.header["DIMENSION"][1]
    if len(rows) != n:
        at = rows[n][0] if len(rows) > n else (rows[-1][0] if rows else start_line)
        raise InstanceFormatError(
            f"DIMENSION is {n} (line {dim_line}) but {name} has {len(rows)} rows",
            path=str(path),
            line=at,
        )
    ids: list[int] = []
    values = np.empty((n, width))
    seen: dict[int, int] = {}
    for k, (line, fields) in enumerate(rows):
        if len(fields) != width + 1:
            raise InstanceFormatError(
                f"{name} row must be 'id {' '.join(what)}' ({width + 1} fields), got {len(fields)}",
                path=str(path),
                line=line,
            )
        node = parse_int(fields[0], path=path, line=line, what="node id")
        _note_id(node, seen, name, path, line)
        ids.append(node)
        for c in range(width):
            values[k, c] = parse_float(fields[c + 1], path=path, line=line, what=what[c])
    return ids, values


def read_oplib(path: PathLike, *, name: str | None = None) -> OPInstance:
    """Read an OPLib instance (closed tour from the depot); errors name file and line."""
    p = _parse(path)
    dim_text, dim_line = _require(p, "DIMENSION", path)
    n = parse_int(dim_text, path=path, line=dim_line, what="DIMENSION")
    if n < 1:
        raise InstanceFormatError(f"DIMENSION: {n} must be >= 1", path=str(path), line=dim_line)
    check_node_count(n, path=path, line=dim_line)
    if "TYPE" in p.header:
        type_text, type_line = p.header["TYPE"]
        if type_text.upper() != "OP":
            raise InstanceFormatError(
                f"TYPE: {type_text!r} is not an orienteering instance (expected 'OP')",
                path=str(path),
                line=type_line,
            )
    cost_text, cost_line = _require(p, "COST_LIMIT", path)
    budget = parse_float(cost_text, path=path, line=cost_line, what="COST_LIMIT")
    if budget < 0:
        raise InstanceFormatError(
            f"COST_LIMIT: {cost_text} is negative", path=str(path), line=cost_line
        )
    ewt_text, ewt_line = _require(p, "EDGE_WEIGHT_TYPE", path)
    ewt = ewt_text.upper()
    coords: np.ndarray | None = None
    if ewt in COORD_TYPES:
        ids, coords = _node_rows(p, "NODE_COORD_SECTION", path, n, 2, ("x", "y"))
        with np.errstate(all="ignore"):
            dist = coord_distances(coords, ewt)
        if not np.isfinite(dist.max()):
            i, j = (int(x) for x in np.argwhere(~np.isfinite(dist))[0])
            raise InstanceFormatError(
                f"coordinates too large: the distance of nodes {ids[i]} and {ids[j]} overflows",
                path=str(path),
                line=p.sections["NODE_COORD_SECTION"][1][i][0],
            )
        ewf = None
    elif ewt == "EXPLICIT":
        ewf, dist = _explicit(p, path, n)
        ids = list(range(1, n + 1))
        if "NODE_COORD_SECTION" in p.sections:
            coords = _coords_by_id(p, "NODE_COORD_SECTION", path, n)
    else:
        raise InstanceFormatError(
            f"EDGE_WEIGHT_TYPE: unsupported value {ewt_text!r} "
            f"(supported: {', '.join((*COORD_TYPES, 'EXPLICIT'))})",
            path=str(path),
            line=ewt_line,
        )
    if coords is None and "DISPLAY_DATA_SECTION" in p.sections:
        coords = _coords_by_id(p, "DISPLAY_DATA_SECTION", path, n)
    index = {node: k for k, node in enumerate(ids)}
    rewards = _scores(p, path, n, index)
    depot = _depot(p, path, index)
    if np.any(np.diag(dist) != 0):
        dist = dist.copy()
        np.fill_diagonal(dist, 0.0)
    dist.setflags(write=False)  # the instance takes this fresh matrix without a copy
    header = {k: v for k, (v, _) in p.header.items()}
    metadata: dict[str, Any] = {
        "format": "oplib",
        "distance": ewt,
        "edge_weight_type": ewt,
        "tsplib_name": header.get("NAME", ""),
        "header": header,
    }
    if ewf is not None:
        metadata["edge_weight_format"] = ewf
    try:
        return OPInstance(
            rewards=rewards,
            dist=dist,
            start=depot,
            end=depot,
            budget=budget,
            name=name or Path(path).stem,
            coords=coords,
            node_ids=tuple(ids),
            metadata=metadata,
        )
    except InvalidInstanceError as exc:
        raise InstanceFormatError(str(exc), path=str(path)) from exc


def _coords_by_id(p: _Parsed, section: str, path: PathLike, n: int) -> np.ndarray:
    """Coordinates of an explicit-matrix instance, reordered to the matrix order ``1..n``."""
    ids, values = _node_rows(p, section, path, n, 2, ("x", "y"))
    if sorted(ids) != list(range(1, n + 1)):
        bad = sorted(set(ids) - set(range(1, n + 1)))
        raise InstanceFormatError(
            f"{section}: node ids must be 1..{n} for an explicit matrix, found {bad[:3]}",
            path=str(path),
            line=p.sections[section][0],
        )
    return values[np.argsort(np.asarray(ids))]


def _explicit(p: _Parsed, path: PathLike, n: int) -> tuple[str, np.ndarray]:
    fmt_text, fmt_line = _require(p, "EDGE_WEIGHT_FORMAT", path)
    fmt = fmt_text.upper()
    if fmt not in EXPLICIT_FORMATS:
        raise InstanceFormatError(
            f"EDGE_WEIGHT_FORMAT: unsupported value {fmt_text!r} "
            f"(supported: {', '.join(EXPLICIT_FORMATS)})",
            path=str(path),
            line=fmt_line,
        )
    start_line, rows = _section(p, "EDGE_WEIGHT_SECTION", path)
    values: list[float] = []
    for line, fields in rows:
        for tok in fields:
            w = parse_float(tok, path=path, line=line, what="edge weight")
            if w < 0:
                raise InstanceFormatError(
                    f"edge weight: {tok} is negative", path=str(path), line=line
                )
            values.append(w)
    need = expected_weight_count(n, fmt)
    if len(values) != need:
        raise InstanceFormatError(
            f"EDGE_WEIGHT_SECTION has {len(values)} numbers; {fmt} with DIMENSION {n} needs {need}",
            path=str(path),
            line=rows[-1][0] if rows else start_line,
        )
    return fmt, matrix_from_weights(np.asarray(values), n, fmt)


def _note_id(node: int, seen: dict[int, int], section: str, path: PathLike, line: int) -> None:
    """Record that ``node`` is given on ``line`` of ``section``; a second time is an error."""
    if node in seen:
        raise InstanceFormatError(
            f"duplicate node id {node} in {section} (first on line {seen[node]})",
            path=str(path),
            line=line,
        )
    seen[node] = line


def _scores(p: _Parsed, path: PathLike, n: int, index: dict[int, int]) -> np.ndarray:
    start_line, rows = _section(p, "NODE_SCORE_SECTION", path)
    rewards = np.full(n, np.nan)
    first: dict[int, int] = {}
    for line, fields in rows:
        if len(fields) != 2:
            raise InstanceFormatError(
                f"NODE_SCORE_SECTION row must be 'id score' (2 fields), got {len(fields)}",
                path=str(path),
                line=line,
            )
        node = parse_int(fields[0], path=path, line=line, what="node id")
        if node not in index:
            raise InstanceFormatError(
                f"NODE_SCORE_SECTION: unknown node id {node}", path=str(path), line=line
            )
        _note_id(node, first, "NODE_SCORE_SECTION", path, line)
        rewards[index[node]] = parse_score(fields[1], path=path, line=line, node=node)
    missing = [node for node, k in index.items() if np.isnan(rewards[k])]
    if missing:
        raise InstanceFormatError(
            f"DIMENSION is {n} but NODE_SCORE_SECTION has no score for node(s) {missing[:5]}",
            path=str(path),
            line=rows[-1][0] if rows else start_line,
        )
    return rewards


def _listed_ids(
    rows: list[tuple[int, list[str]]], path: PathLike, what: str
) -> Iterator[tuple[int, int]]:
    """``(line, id)`` of the ids listed in a section's rows, in order; ``-1`` ends a row."""
    for line, fields in rows:
        for tok in fields:
            node = parse_int(tok, path=path, line=line, what=what)
            if node == -1:
                break
            yield line, node


def _depot(p: _Parsed, path: PathLike, index: dict[int, int]) -> int:
    start_line, rows = _section(p, "DEPOT_SECTION", path)
    depots: list[int] = []
    for line, node in _listed_ids(rows, path, "depot"):
        if node not in index:
            raise InstanceFormatError(
                f"DEPOT_SECTION: depot {node} is not a node id of this file",
                path=str(path),
                line=line,
            )
        depots.append(node)
    if len(depots) != 1:
        raise InstanceFormatError(
            f"DEPOT_SECTION must list exactly one depot, found {len(depots)}",
            path=str(path),
            line=start_line,
        )
    return index[depots[0]]


def read_oplib_solution(path: PathLike) -> dict[str, Any]:
    """Read an EA4OP ``.sol`` file as a solution dict with ``route_ids`` (depot repeated).

    The file lists the cycle from the depot without repeating it; the returned route closes
    it. Header values (``ROUTE_SCORE``, ``ROUTE_COST``, ...) are kept under ``header``.
    """
    p = _parse(path)
    _, rows = _section(p, "NODE_SEQUENCE_SECTION", path)
    ids = [node for _, node in _listed_ids(rows, path, "node id")]
    if not ids:
        raise InstanceFormatError("NODE_SEQUENCE_SECTION is empty", path=str(path))
    header = {k: v for k, (v, _) in p.header.items()}
    return {"instance": header.get("NAME", ""), "route_ids": [*ids, ids[0]], "header": header}


def write_oplib(
    instance: OPInstance, path: PathLike, *, force: bool = False, comment: str = ""
) -> Path:
    """Write a closed-tour instance as an OPLib file.

    Coordinates are written with the instance's TSPLIB ``edge_weight_type`` when its distance
    matrix is exactly what that type computes; otherwise the integer matrix is written
    ``EXPLICIT`` / ``FULL_MATRIX``. Node ids are the instance's integer ``node_ids`` or
    ``1..n``. Raises :class:`InvalidInstanceError` for open paths and non-integer distances.
    """
    if not instance.is_tour:
        raise InvalidInstanceError(
            "OPLib holds closed tours (start = end); use the classic format or JSON",
            field="end",
        )
    n = instance.num_nodes
    given = [i for i in instance.node_ids or () if isinstance(i, int | np.integer) and i > 0]
    ids = tuple(int(i) for i in given) if len(given) == n else tuple(range(1, n + 1))
    ewt = str(instance.metadata.get("edge_weight_type", "EUC_2D")).upper()
    coords = instance.coords
    use_coords = (
        coords is not None
        and coords.shape[1] == 2
        and ewt in COORD_TYPES
        and np.array_equal(coord_distances(coords, ewt), instance.dist)
    )
    if not use_coords and not np.array_equal(np.round(instance.dist), instance.dist):
        raise InvalidInstanceError(
            "OPLib needs integer distances (TSPLIB rounding); use JSON instead", field="dist"
        )
    explicit_ids = ids == tuple(range(1, n + 1))
    if not use_coords and not explicit_ids:
        ids = tuple(range(1, n + 1))
    lines = [
        f"NAME : {instance.name}",
        *([f"COMMENT : {comment}"] if comment else []),
        "TYPE : OP",
        f"DIMENSION : {n}",
        f"COST_LIMIT : {format_number(instance.budget)}",
    ]
    if use_coords:
        assert coords is not None
        lines.append(f"EDGE_WEIGHT_TYPE : {ewt}")
        lines.append("NODE_COORD_SECTION")
        lines += [
            f"{i} {format_number(x)} {format_number(y)}"
            for i, (x, y) in zip(ids, coords, strict=True)
        ]
    else:
        lines += ["EDGE_WEIGHT_TYPE : EXPLICIT", "EDGE_WEIGHT_FORMAT : FULL_MATRIX"]
        lines.append("EDGE_WEIGHT_SECTION")
        lines += [" ".join(format_number(w) for w in row) for row in instance.dist]
        if coords is not None and coords.shape[1] == 2:
            lines.append("DISPLAY_DATA_SECTION")
            lines += [
                f"{i} {format_number(x)} {format_number(y)}"
                for i, (x, y) in zip(ids, coords, strict=True)
            ]
    lines.append("NODE_SCORE_SECTION")
    lines += [f"{i} {format_number(r)}" for i, r in zip(ids, instance.rewards, strict=True)]
    lines += ["DEPOT_SECTION", str(ids[instance.start]), "-1", "EOF"]
    return write_text(path, "\n".join(lines) + "\n", force=force)
