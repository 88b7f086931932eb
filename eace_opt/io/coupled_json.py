"""The coupled instance JSON format (``"format": "eace-coupled"``, version 1).

One file holds one :class:`~eace_opt.coupled.instance.CoupledInstance`; the layout is
documented in ``docs/coupled-format.md``. Node ids are JSON integers or strings. Extra node
attributes (e.g. ``best_yaw``) are kept. Readers name the offending field in every error;
writers never overwrite a file unless ``force=True``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Hashable, Mapping
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from eace_opt.atomic import atomic_write_text
from eace_opt.coupled.instance import TEAM_PARAMS, CoupledInstance
from eace_opt.errors import InstanceFormatError, InvalidInstanceError, OutputExistsError
from eace_opt.io.common import check_node_count
from eace_opt.io.json_format import load_json, unknown_key_error
from eace_opt.pair import Pair

__all__ = [
    "FORMAT",
    "KEYS",
    "VERSION",
    "OutputExistsError",
    "coupled_from_dict",
    "coupled_to_dict",
    "dumps_coupled",
    "is_coupled_dict",
    "read_coupled_json",
    "write_coupled_json",
]

FORMAT = "eace-coupled"
VERSION = 1
PARAMS = ("max_flight_time_s", "v_uav", "v_ugv", "lambda_", "charge_time_s")
KEYS = (
    "format",
    "version",
    "name",
    "params",
    "release",
    "candidates",
    "uav",
    "ugv",
    "projection",
    "metadata",
    "uavs",
    "team",
)
"""The top-level keys of a coupled instance object; any other key is an error. ``uavs`` and
``team`` are written only with several UAVs (a one-UAV file is unchanged)."""


def is_coupled_dict(d: Any) -> bool:
    """True when ``d`` is a parsed JSON object that declares the coupled format."""
    return isinstance(d, dict) and d.get("format") == FORMAT


def _json_value(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return [_json_value(v) for v in x.tolist()]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, list | tuple):
        return [_json_value(v) for v in x]
    if isinstance(x, dict):
        return {str(k): _json_value(v) for k, v in x.items()}
    return x


def _node_id(u: Hashable, where: str) -> int | str:
    if isinstance(u, np.integer):
        u = int(u)
    if isinstance(u, bool) or not isinstance(u, int | str):
        raise InvalidInstanceError(f"node id {u!r} is not an integer or a string", field=where)
    return u


def _layer_to_dict(g: nx.Graph, label: str) -> dict[str, Any]:
    nodes = []
    for u, d in g.nodes(data=True):
        entry: dict[str, Any] = {"id": _node_id(u, f"{label}.nodes")}
        pos = d.get("pos")
        entry["pos"] = None if pos is None else [float(v) for v in np.asarray(pos).ravel()]
        entry["reward"] = float(d.get("reward", 0.0))
        for k, val in d.items():
            if k not in ("pos", "reward"):
                entry[k] = _json_value(val)
        nodes.append(entry)
    edges = [
        [_node_id(u, f"{label}.edges"), _node_id(v, f"{label}.edges"), float(w)]
        for u, v, w in g.edges(data="length")
    ]
    return {"nodes": nodes, "edges": edges}


def coupled_to_dict(instance: CoupledInstance) -> dict[str, Any]:
    """The JSON-ready dict of ``instance`` (candidates written explicitly)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": instance.name,
        "params": {p: float(getattr(instance, p)) for p in PARAMS},
        "release": {
            "ground": _node_id(instance.release[0], "release.ground"),
            "air": _node_id(instance.release[1], "release.air"),
        },
        "candidates": [_node_id(a, "candidates") for a in instance.candidates or ()],
        "uav": _layer_to_dict(instance.uav_graph, "uav"),
        "ugv": _layer_to_dict(instance.ugv_graph, "ugv"),
        "projection": [
            [_node_id(a, "projection"), _node_id(g, "projection")]
            for a, g in instance.projection.items()
        ],
        "metadata": _json_value(dict(instance.metadata)),
    } | (
        {
            "uavs": instance.uavs,
            "team": {
                "charging": instance.charging,
                "separation_m": float(instance.separation_m),
                "takeoff_interval_s": float(instance.takeoff_interval_s),
            },
        }
        if instance.is_team
        else {}
    )


class _Reader:
    """Field access that turns every problem into an error naming the field."""

    def __init__(self, path: str | None) -> None:
        self.path = path

    def fail(self, field: str, msg: str) -> InstanceFormatError:
        return InstanceFormatError(f"{field}: {msg}", path=self.path)

    def get(self, d: Mapping[str, Any], key: str, field: str, kind: type | tuple[type, ...]) -> Any:
        if not isinstance(d, Mapping) or key not in d:
            raise self.fail(field, "missing")
        val = d[key]
        if not isinstance(val, kind) or (isinstance(val, bool) and kind is not bool):
            names = kind.__name__ if isinstance(kind, type) else "/".join(k.__name__ for k in kind)
            raise self.fail(field, f"expected {names}, got {type(val).__name__}")
        return val

    def number(self, val: Any, field: str) -> float:
        if isinstance(val, bool) or not isinstance(val, int | float) or not math.isfinite(val):
            raise self.fail(field, f"expected a finite number, got {val!r}")
        return float(val)

    def node_id(self, val: Any, field: str) -> int | str:
        if isinstance(val, bool) or not isinstance(val, int | str):
            raise self.fail(field, f"expected an integer or string node id, got {val!r}")
        return val

    def layer(self, d: Mapping[str, Any], label: str) -> nx.Graph:
        body = self.get(d, label, label, dict)
        unknown = unknown_key_error(body, ("nodes", "edges"), self.path, f"{label}.")
        if unknown is not None:
            raise unknown
        g = nx.Graph()
        nodes = self.get(body, "nodes", f"{label}.nodes", list)
        check_node_count(len(nodes), path=self.path)
        first: dict[tuple[Hashable, Hashable], int] = {}
        for i, node in enumerate(nodes):
            where = f"{label}.nodes[{i}]"
            if not isinstance(node, dict):
                raise self.fail(where, "expected an object")
            u = self.node_id(node.get("id"), f"{where}.id")
            if u in g:
                raise self.fail(f"{where}.id", f"duplicate node id {u!r}")
            attrs = {k: v for k, v in node.items() if k not in ("id", "pos", "reward")}
            pos = node.get("pos")
            if pos is not None:
                if not isinstance(pos, list) or len(pos) != 3:
                    raise self.fail(f"{where}.pos", f"expected [x, y, z], got {pos!r}")
                attrs["pos"] = np.array([self.number(p, f"{where}.pos") for p in pos])
            attrs["reward"] = self.number(node.get("reward", 0.0), f"{where}.reward")
            if attrs["reward"] < 0:
                raise self.fail(f"{where}.reward", f"must be >= 0, got {attrs['reward']!r}")
            g.add_node(u, **attrs)
        for i, edge in enumerate(self.get(body, "edges", f"{label}.edges", list)):
            where = f"{label}.edges[{i}]"
            if not isinstance(edge, list) or len(edge) != 3:
                raise self.fail(where, f"expected [u, v, length], got {edge!r}")
            u = self.node_id(edge[0], f"{where}[0]")
            v = self.node_id(edge[1], f"{where}[1]")
            for end in (u, v):
                if end not in g:
                    raise self.fail(where, f"node {end!r} is not a {label} node")
            w = self.number(edge[2], f"{where}[2]")
            if w < 0:
                raise self.fail(f"{where}[2]", f"length must be >= 0, got {w!r}")
            if u == v:
                raise self.fail(where, f"self-loop at node {u!r}")
            if (u, v) in first:
                raise self.fail(where, f"duplicate edge {u!r}-{v!r} ({label}.edges[{first[u, v]}])")
            first[u, v] = first[v, u] = i
            g.add_edge(u, v, length=w)
        return g


def coupled_from_dict(d: Mapping[str, Any], path: str | Path | None = None) -> CoupledInstance:
    """Build an instance from a parsed coupled JSON object; errors name the field."""
    r = _Reader(None if path is None else str(path))
    if not isinstance(d, Mapping):
        raise r.fail("<root>", "expected a JSON object")
    fmt = r.get(d, "format", "format", str)
    if fmt != FORMAT:
        raise r.fail("format", f"expected {FORMAT!r}, got {fmt!r}")
    version = r.get(d, "version", "version", int)
    if version != VERSION:
        raise r.fail("version", f"unsupported version {version} (this reader knows {VERSION})")
    extra = unknown_key_error(d, KEYS, r.path)
    if extra is not None:
        raise extra
    params = r.get(d, "params", "params", dict) if "params" in d else {}
    kwargs: dict[str, Any] = {p: r.number(params[p], f"params.{p}") for p in PARAMS if p in params}
    unknown = sorted(set(params) - set(PARAMS))
    if unknown:
        raise r.fail(f"params.{unknown[0]}", "unknown parameter")
    rel = r.get(d, "release", "release", dict)
    extra = unknown_key_error(rel, ("ground", "air"), r.path, "release.")
    if extra is not None:
        raise extra
    release = Pair(
        r.node_id(rel.get("ground"), "release.ground"),
        r.node_id(rel.get("air"), "release.air"),
    )
    uav = r.layer(d, "uav")
    ugv = r.layer(d, "ugv")
    projection: dict[Hashable, Hashable] = {}
    for i, pair in enumerate(r.get(d, "projection", "projection", list)):
        if not isinstance(pair, list) or len(pair) != 2:
            raise r.fail(f"projection[{i}]", f"expected [air, ground], got {pair!r}")
        a = r.node_id(pair[0], f"projection[{i}][0]")
        if a in projection:
            raise r.fail(f"projection[{i}][0]", f"air node {a!r} projected twice")
        projection[a] = r.node_id(pair[1], f"projection[{i}][1]")
    cand_raw = d.get("candidates")
    candidates = None
    if cand_raw is not None:
        if not isinstance(cand_raw, list):
            raise r.fail("candidates", "expected a list of air node ids or null")
        candidates = tuple(r.node_id(a, f"candidates[{i}]") for i, a in enumerate(cand_raw))
    name = d.get("name", "coupled")
    if not isinstance(name, str):
        raise r.fail("name", f"expected a string, got {name!r}")
    metadata = d.get("metadata") or {}
    if not isinstance(metadata, dict):
        raise r.fail("metadata", "expected an object")
    kwargs.update(_team_kwargs(r, d))
    try:
        instance = CoupledInstance(
            uav,
            ugv,
            projection,
            release,
            candidates=candidates,
            name=name,
            metadata=metadata,
            **kwargs,
        )
    except InvalidInstanceError as exc:
        raise InstanceFormatError(str(exc), path=r.path) from exc
    for robot, budget in (("uav", instance.uav_budget_m), ("ugv", instance.ugv_budget_m)):
        if not math.isfinite(budget):
            raise r.fail(
                f"params.v_{robot}",
                f"the budget max_flight_time_s * v_{robot} = {budget} is not finite",
            )
    return instance


def _team_kwargs(r: _Reader, d: Mapping[str, Any]) -> dict[str, Any]:
    """``uavs`` and the ``team`` object's fields as instance keywords (absent: one UAV)."""
    out: dict[str, Any] = {}
    if "uavs" in d:
        k = d["uavs"]
        if isinstance(k, bool) or not isinstance(k, int) or k < 1:
            raise r.fail("uavs", f"expected an integer >= 1, got {k!r}")
        out["uavs"] = k
    if "team" in d:
        team = r.get(d, "team", "team", dict)
        extra = unknown_key_error(team, TEAM_PARAMS, r.path, "team.")
        if extra is not None:
            raise extra
        if "charging" in team:
            out["charging"] = r.get(team, "charging", "team.charging", str)
        for key in ("separation_m", "takeoff_interval_s"):
            if key in team:
                out[key] = r.number(team[key], f"team.{key}")
    return out


def read_coupled_json(path: str | Path) -> CoupledInstance:
    """Read a coupled instance file; :class:`InstanceFormatError` names file and field.

    The file is read like every JSON input (:func:`~eace_opt.io.json_format.load_json`): a
    UTF-8 BOM is accepted, keys given twice and non-regular or oversized files are refused.
    """
    return coupled_from_dict(load_json(path), path=Path(path))


def write_coupled_json(instance: CoupledInstance, path: str | Path, *, force: bool = False) -> Path:
    """Write ``instance`` atomically; refuses to overwrite an existing file unless ``force``."""
    return atomic_write_text(path, dumps_coupled(coupled_to_dict(instance)), force=force)


def dumps_coupled(d: Mapping[str, Any]) -> str:
    """JSON text with one node, edge or projection pair per line (small, diff-friendly)."""

    def one(x: Any) -> str:
        return json.dumps(x, separators=(",", ":"))

    def items(xs: list[Any], indent: str) -> str:
        if not xs:
            return "[]"
        return "[\n" + ",\n".join(indent + "  " + one(x) for x in xs) + "\n" + indent + "]"

    parts = []
    for key, val in d.items():
        if key in ("uav", "ugv"):
            body = ",\n".join(f'    "{k}": {items(val[k], "    ")}' for k in ("nodes", "edges"))
            parts.append(f'  "{key}": {{\n{body}\n  }}')
        elif key == "projection":
            parts.append(f'  "{key}": {items(val, "  ")}')
        else:
            parts.append(f"  {json.dumps(key)}: {one(val)}")
    return "{\n" + ",\n".join(parts) + "\n}\n"
