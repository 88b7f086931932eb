"""The eace JSON instance format (``"format": "eace-op"``, ``"version": 1``).

One JSON object describes one instance of one of three kinds (see ``docs/formats.md``)::

    {"format": "eace-op", "version": 1, "name": "...", "kind": "coordinates",
     "distance": "euclidean", "coords": [[x, y], ...], "rewards": [...],
     "start": 0, "end": 1, "budget": 10.0, "node_ids": [...], "metadata": {...}}

``kind`` is ``"coordinates"`` (distances computed by the ``distance`` convention: real
``euclidean`` or a TSPLIB type), ``"matrix"`` (an explicit ``dist`` matrix, optional
``coords`` for plots) or ``"roadmap"`` (a graph with node rewards; ``start``/``end`` are
roadmap node ids and the instance is its metric closure). ``vehicles`` (coordinates and
matrix kinds, default 1) is the number of vehicles of a team orienteering instance, each with
its own route within ``budget``; it is written only when it is not 1, so single-vehicle files
are unchanged.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from eace_opt.errors import InfeasibleInstanceError, InstanceFormatError, InvalidInstanceError
from eace_opt.instance import OPInstance, euclidean_matrix
from eace_opt.io.common import PathLike, check_node_count, read_text, write_text
from eace_opt.io.tsplib import COORD_TYPES, coord_distances
from eace_opt.jsonable import dumps, to_jsonable

__all__ = [
    "FORMAT",
    "KEYS",
    "VERSION",
    "dumps_by_key",
    "instance_from_dict",
    "instance_to_dict",
    "load_json",
    "read_json_instance",
    "unknown_key_error",
    "write_json_instance",
]

FORMAT = "eace-op"
VERSION = 1
KINDS = ("coordinates", "matrix", "roadmap")
DISTANCES = ("euclidean", *COORD_TYPES)
_COMMON_KEYS = ("format", "version", "name", "kind", "budget", "start", "end", "metadata")
KEYS = {
    "coordinates": (*_COMMON_KEYS, "coords", "distance", "rewards", "node_ids", "vehicles"),
    "matrix": (*_COMMON_KEYS, "dist", "coords", "rewards", "node_ids", "vehicles"),
    "roadmap": (*_COMMON_KEYS, "graph"),
}
"""The keys an ``eace-op`` object of each kind may hold; any other key is an error."""


class _DuplicateKeyError(ValueError):
    """A JSON object repeats a key (raised while parsing, turned into a format error)."""

    def __init__(self, key: str) -> None:
        self.key = key
        super().__init__(key)


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKeyError(key)
        out[key] = value
    return out


def load_json(path: PathLike) -> Any:
    """Parse a JSON file (UTF-8, a BOM accepted); every problem is an InstanceFormatError.

    Syntax errors carry the line; a key given twice in one object, nesting too deep to parse
    and files that :func:`~eace_opt.io.common.read_text` refuses are errors too.
    """
    text = read_text(path)
    try:
        return json.loads(text, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise InstanceFormatError(
            f"invalid JSON: {exc.msg}", path=str(path), line=exc.lineno
        ) from None
    except _DuplicateKeyError as exc:
        raise InstanceFormatError(
            f"invalid JSON: key {exc.key!r} appears twice in one object", path=str(path)
        ) from None
    except RecursionError:
        raise InstanceFormatError("invalid JSON: nested too deeply", path=str(path)) from None


def unknown_key_error(
    keys: Any, known: tuple[str, ...], path: PathLike | None, prefix: str = ""
) -> InstanceFormatError | None:
    """The error for the first key of ``keys`` not in ``known`` (with a close match), if any."""
    unknown = [k for k in keys if k not in known]
    if not unknown:
        return None
    key = unknown[0]
    close = difflib.get_close_matches(str(key), known, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else f" (known: {', '.join(known)})"
    return InstanceFormatError(
        f"field '{prefix}{key}': unknown key{hint}", path=None if path is None else str(path)
    )


class _Fields:
    """Typed access to the fields of a JSON object; errors name the field and the file."""

    def __init__(self, data: Mapping[str, Any], path: PathLike | None, prefix: str = "") -> None:
        self.data = data
        self.path = None if path is None else str(path)
        self.prefix = prefix

    def error(self, field: str, message: str) -> InstanceFormatError:
        return InstanceFormatError(f"field '{self.prefix}{field}': {message}", path=self.path)

    def get(self, field: str, default: Any = ...) -> Any:
        if field not in self.data:
            if default is ...:
                raise self.error(field, "missing")
            return default
        return self.data[field]

    def number(self, field: str, default: Any = ...) -> float:
        v = self.get(field, default)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.error(field, f"{v!r} is not a finite number")
        return float(v)

    def array(self, field: str, ndim: int, default: Any = ...) -> np.ndarray | None:
        v = self.get(field, default)
        if v is None:
            if default is ...:
                raise self.error(field, f"must be a {ndim}-D array of numbers, got null")
            return None
        bad_at = _non_number(v, ndim)
        if bad_at is not None:
            item = v
            for i in bad_at:
                item = item[i]
            where = "".join(f"[{i}]" for i in bad_at)
            raise self.error(f"{field}{where}", f"{item!r} is not a number")
        try:
            a = np.array(v, dtype=float)
        except (TypeError, ValueError):
            raise self.error(field, "must hold numbers only") from None
        if a.ndim != ndim:
            raise self.error(field, f"expected a {ndim}-D array, got shape {a.shape}")
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            where = "][".join(str(int(i)) for i in bad[0])
            raise self.error(f"{field}[{where}]", "is not a finite number")
        return a


def _non_number(v: Any, ndim: int) -> tuple[int, ...] | None:
    """The index of the first entry of a nested list that is not a JSON number, if any.

    ``np.array(..., dtype=float)`` alone would accept strings such as ``"3"`` and booleans.
    """
    if ndim == 0:
        return None if isinstance(v, int | float) and not isinstance(v, bool) else ()
    if not isinstance(v, list):
        return None
    for i, item in enumerate(v):
        if isinstance(item, list) and ndim > 1:
            inner = _non_number(item, ndim - 1)
            if inner is not None:
                return (i, *inner)
        elif not isinstance(item, list) and _non_number(item, 0) is not None:
            return (i,)
    return None


def instance_from_dict(data: Any, path: PathLike | None = None) -> OPInstance:
    """Build an instance from a parsed ``eace-op`` JSON object."""
    if not isinstance(data, Mapping):
        raise InstanceFormatError(
            "expected a JSON object", path=None if path is None else str(path)
        )
    f = _Fields(data, path)
    if f.get("format") != FORMAT:
        raise f.error("format", f"expected {FORMAT!r}, got {data.get('format')!r}")
    version = f.get("version")
    if version != VERSION:
        raise f.error("version", f"unsupported version {version!r} (this reader knows {VERSION})")
    kind = f.get("kind")
    if kind not in KINDS:
        raise f.error("kind", f"{kind!r} is not one of {', '.join(KINDS)}")
    unknown = unknown_key_error(data, KEYS[kind], path)
    if unknown is not None:
        raise unknown
    name = f.get("name", Path(path).stem if path is not None else "instance")
    if not isinstance(name, str):
        raise f.error("name", "must be a string")
    budget = f.number("budget")
    if budget < 0:
        raise f.error("budget", f"{budget:g} is negative")
    metadata = f.get("metadata", {})
    if not isinstance(metadata, Mapping):
        raise f.error("metadata", "must be an object")
    try:
        if kind == "roadmap":
            return _roadmap_from_dict(f, name, budget, dict(metadata))
        return _table_from_dict(f, kind, name, budget, dict(metadata))
    except InvalidInstanceError as exc:
        raise f.error(exc.field or "instance", str(exc).removeprefix(f"{exc.field}: ")) from exc
    except InfeasibleInstanceError as exc:
        raise f.error("end", str(exc).removeprefix("end: ")) from exc


def _index(f: _Fields, field: str, n: int, default: Any = ...) -> int:
    v = f.get(field, default)
    if isinstance(v, bool) or not isinstance(v, int):
        raise f.error(field, f"{v!r} is not an integer index")
    if not 0 <= v < n:
        raise f.error(field, f"{v} is out of range 0..{n - 1}")
    return v


def _table_from_dict(
    f: _Fields, kind: str, name: str, budget: float, metadata: dict[str, Any]
) -> OPInstance:
    rewards = f.array("rewards", 1)
    assert rewards is not None
    bad = np.flatnonzero(rewards < 0)
    if bad.size:
        raise f.error(f"rewards[{bad[0]}]", f"{rewards[bad[0]]:g} is negative")
    n = rewards.size
    if n == 0:
        raise f.error("rewards", "is empty")
    check_node_count(n, path=f.path)
    coords = f.array("coords", 2, None if kind == "matrix" else ...)
    if coords is not None and (coords.shape[0] != n or coords.shape[1] not in (2, 3)):
        raise f.error("coords", f"expected shape ({n}, 2) or ({n}, 3), got {coords.shape}")
    if kind == "coordinates":
        assert coords is not None
        distance = f.get("distance", "euclidean")
        if distance not in DISTANCES:
            raise f.error("distance", f"{distance!r} is not one of {', '.join(DISTANCES)}")
        if distance != "euclidean" and coords.shape[1] != 2:
            raise f.error("coords", f"{distance} needs 2-D coordinates")
        with np.errstate(all="ignore"):
            if distance == "euclidean":
                dist = euclidean_matrix(coords)
            else:
                dist = coord_distances(coords, distance)
        if distance != "euclidean":
            metadata.setdefault("edge_weight_type", distance)
        _check_finite_distances(f, dist)
        metadata["distance"] = distance
    else:
        table = f.array("dist", 2)
        assert table is not None
        dist = table
        if dist.shape != (n, n):
            raise f.error(
                "dist", f"expected shape ({n}, {n}) to match {n} rewards, got {dist.shape}"
            )
        neg = np.argwhere(dist < 0)
        if neg.size:
            raise f.error(f"dist[{neg[0][0]}][{neg[0][1]}]", "is negative")
    start = _index(f, "start", n)
    end = _index(f, "end", n, start)
    node_ids = f.get("node_ids", None)
    if node_ids is not None:
        if not isinstance(node_ids, list) or len(node_ids) != n:
            raise f.error("node_ids", f"expected a list of {n} ids")
        bad_ids = [i for i in node_ids if isinstance(i, bool) or not isinstance(i, int | str)]
        if bad_ids:
            raise f.error("node_ids", f"{bad_ids[0]!r} is neither an integer nor a string")
        if len({json.dumps(i) for i in node_ids}) != n:
            raise f.error("node_ids", "ids must be unique")
        node_ids = tuple(node_ids)
    metadata.setdefault("format", "json")
    vehicles = f.get("vehicles", 1)
    if isinstance(vehicles, bool) or not isinstance(vehicles, int) or vehicles < 1:
        raise f.error("vehicles", f"{vehicles!r} is not an integer >= 1")
    return OPInstance(
        rewards=rewards,
        dist=dist,
        start=start,
        end=end,
        budget=budget,
        name=name,
        vehicles=vehicles,
        coords=coords,
        node_ids=node_ids,
        metadata=metadata,
    )


def _check_finite_distances(f: _Fields, dist: np.ndarray) -> None:
    """Coordinates so large that a distance overflows are an error naming the pair."""
    bad = np.argwhere(~np.isfinite(dist))
    if bad.size:
        i, j = (int(x) for x in bad[0])
        raise f.error(
            "coords", f"coordinates too large: the distance of nodes {i} and {j} overflows"
        )


def _roadmap_from_dict(
    f: _Fields, name: str, budget: float, metadata: dict[str, Any]
) -> OPInstance:
    graph_data = f.get("graph")
    if not isinstance(graph_data, Mapping):
        raise f.error("graph", "must be an object with 'nodes' and 'edges'")
    g = _Fields(graph_data, f.path, "graph.")
    nodes = g.get("nodes")
    edges = g.get("edges")
    if not isinstance(nodes, list) or not nodes:
        raise g.error("nodes", "must be a non-empty list")
    if not isinstance(edges, list):
        raise g.error("edges", "must be a list")
    unknown = unknown_key_error(graph_data, ("nodes", "edges"), f.path, "graph.")
    if unknown is not None:
        raise unknown
    import networkx as nx  # only graph instances need it (start-up)

    graph = nx.Graph()
    for k, node in enumerate(nodes):
        nf = _Fields(node, f.path, f"graph.nodes[{k}].") if isinstance(node, Mapping) else None
        if nf is None:
            raise g.error(f"nodes[{k}]", "must be an object with 'id' and 'reward'")
        nid = nf.get("id")
        if isinstance(nid, bool) or not isinstance(nid, int | str):
            raise nf.error("id", f"{nid!r} must be an integer or a string")
        if nid in graph:
            raise nf.error("id", f"duplicate node id {nid!r}")
        unknown = unknown_key_error(node, ("id", "reward", "pos"), f.path, f"graph.nodes[{k}].")
        if unknown is not None:
            raise unknown
        reward = nf.number("reward", 0.0)
        if reward < 0:
            raise nf.error("reward", f"{reward:g} is negative")
        attrs: dict[str, Any] = {"reward": reward}
        pos = nf.array("pos", 1, None)
        if pos is not None:
            attrs["pos"] = pos
        graph.add_node(nid, **attrs)
    first: dict[tuple[Any, Any], int] = {}
    for k, edge in enumerate(edges):
        if not isinstance(edge, list) or len(edge) != 3:
            raise g.error(f"edges[{k}]", "must be [u, v, length]")
        u, v, length = edge
        for end_id in (u, v):
            if isinstance(end_id, bool) or end_id not in graph:
                raise g.error(f"edges[{k}]", f"unknown node id {end_id!r}")
        if isinstance(length, bool) or not isinstance(length, int | float):
            raise g.error(f"edges[{k}]", f"length {length!r} is not a number")
        if not math.isfinite(length) or length < 0:
            raise g.error(f"edges[{k}]", f"length {length!r} must be finite and >= 0")
        if u == v:
            raise g.error(f"edges[{k}]", f"self-loop at node {u!r}")
        if graph.has_edge(u, v):
            raise g.error(f"edges[{k}]", f"duplicate edge {u!r}-{v!r} (edges[{first[u, v]}])")
        first[u, v] = first[v, u] = k
        graph.add_edge(u, v, length=float(length))
    rewarded = sum(1 for _, r in graph.nodes(data="reward") if r > 0)
    check_node_count(rewarded + 2, path=f.path)
    start = f.get("start")
    end = f.get("end", start)
    for label, node in (("start", start), ("end", end)):
        if isinstance(node, bool) or not isinstance(node, int | str) or node not in graph:
            raise f.error(label, f"{node!r} is not a node id of the graph")
    return OPInstance.from_roadmap(
        graph,
        "reward",
        start=start,
        end=end,
        budget=budget,
        weight="length",
        name=name,
        metadata=metadata,
    )


def instance_to_dict(instance: OPInstance) -> dict[str, Any]:
    """The ``eace-op`` JSON object of ``instance`` (roadmap, coordinates or matrix kind)."""
    out: dict[str, Any] = {"format": FORMAT, "version": VERSION, "name": instance.name}
    meta = {k: v for k, v in instance.metadata.items() if k not in ("format", "header")}
    if instance.roadmap is not None:
        rm = instance.roadmap
        for u in rm.graph.nodes:
            if isinstance(u, bool) or not isinstance(u, int | str):
                raise InvalidInstanceError(
                    f"roadmap node id {u!r} is neither an int nor a str", field="roadmap"
                )
        nodes = []
        for u, d in rm.graph.nodes(data=True):
            item: dict[str, Any] = {"id": u, "reward": float(rm.node_rewards.get(u, 0.0))}
            if d.get("pos") is not None:
                item["pos"] = [float(x) for x in np.asarray(d["pos"]).ravel()]
            nodes.append(item)
        edges = [[u, v, rm.edge_length(u, v)] for u, v in rm.graph.edges]
        out.update(
            kind="roadmap",
            graph={"nodes": nodes, "edges": edges},
            start=rm.closure_nodes[instance.start],
            end=rm.closure_nodes[instance.end],
        )
    else:
        distance = _coordinate_convention(instance)
        if distance is not None:
            assert instance.coords is not None
            out.update(kind="coordinates", distance=distance, coords=instance.coords.tolist())
        else:
            out.update(kind="matrix", dist=instance.dist.tolist())
            if instance.coords is not None:
                out["coords"] = instance.coords.tolist()
        out.update(rewards=instance.rewards.tolist(), start=instance.start, end=instance.end)
        if instance.node_ids is not None:
            out["node_ids"] = [_json_id(i) for i in instance.node_ids]
    out["budget"] = instance.budget
    if instance.is_team:
        out["vehicles"] = instance.vehicles
    out["metadata"] = to_jsonable(meta)
    return out


def _coordinate_convention(instance: OPInstance) -> str | None:
    """The distance convention that reproduces the matrix from the coordinates, if any."""
    coords = instance.coords
    if coords is None:
        return None
    declared = str(instance.metadata.get("distance", "euclidean"))
    candidates = [declared] + [d for d in DISTANCES if d != declared]
    for distance in candidates:
        if distance == "euclidean":
            if np.allclose(euclidean_matrix(coords), instance.dist, rtol=1e-12, atol=1e-9):
                return distance
        elif (
            distance in COORD_TYPES
            and coords.shape[1] == 2
            and np.array_equal(coord_distances(coords, distance), instance.dist)
        ):
            return distance
    return None


def _json_id(i: Any) -> Any:
    if isinstance(i, np.integer):
        return int(i)
    if isinstance(i, bool) or not isinstance(i, int | str):
        raise InvalidInstanceError(f"node id {i!r} is neither an int nor a str", field="node_ids")
    return i


def read_json_instance(path: PathLike) -> OPInstance:
    """Read an ``eace-op`` JSON instance file."""
    return instance_from_dict(load_json(path), path)


def write_json_instance(instance: OPInstance, path: PathLike, *, force: bool = False) -> Path:
    """Write ``instance`` as ``eace-op`` JSON; refuses to overwrite unless ``force``."""
    return write_text(path, dumps_by_key(instance_to_dict(instance)), force=force)


def dumps_by_key(data: Mapping[str, Any]) -> str:
    """JSON text with one top-level key per line (values compact): diff-friendly, small."""
    body = ",\n".join(f" {dumps(k)}: {dumps(v)}" for k, v in data.items())
    return "{\n" + body + "\n}\n"
