"""Solution files: a :class:`~eace_opt.result.Result` as JSON, plus EA4OP ``.sol`` reading.

A solution file is ``Result.to_dict()`` with ``"format": "eace-solution"``, ``"version": 1``,
the instance name and, for instances with external node ids (OPLib), ``route_ids``. A
coupled solution is the record ``eace solve`` writes (``CoupledResult.to_dict()`` with the
instance name). Readers refuse claims they cannot check: a wrong format, version or instance
name, a non-finite or missing number, ``route_ids`` that contradict ``route``. A team
solution (several vehicles) has ``"route": []`` and ``"routes"``, one list of node indices per
vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from eace_opt.errors import InstanceFormatError
from eace_opt.instance import OPInstance
from eace_opt.io.common import PathLike, write_text
from eace_opt.io.json_format import dumps_by_key, load_json
from eace_opt.jsonable import to_jsonable
from eace_opt.result import Result, Status

if TYPE_CHECKING:  # the coupled package is imported only to read a coupled solution
    from eace_opt.coupled.instance import CoupledInstance
    from eace_opt.coupled.result import CoupledResult

__all__ = [
    "SOLUTION_FORMAT",
    "coupled_result_from_dict",
    "read_solution",
    "result_from_dict",
    "route_from_ids",
    "solution_to_dict",
    "write_solution",
]

SOLUTION_FORMAT = "eace-solution"
SOLUTION_VERSION = 1
_COUPLED_NUMBERS = (
    "objective",
    "uav_reward",
    "ugv_reward",
    "uav_length_m",
    "ugv_length_m",
    "uav_time_s",
    "ugv_time_s",
)


def solution_to_dict(result: Result, instance: OPInstance | None = None) -> dict[str, Any]:
    """The solution file object of ``result`` (with ``instance`` name and ``route_ids``)."""
    out: dict[str, Any] = {"format": SOLUTION_FORMAT, "version": SOLUTION_VERSION}
    if instance is not None:
        out["instance"] = instance.name
    out.update(result.to_dict())
    if (
        instance is not None
        and instance.node_ids is not None
        and instance.roadmap is None
        and not result.is_team
    ):
        out["route_ids"] = [to_jsonable(instance.node_ids[i]) for i in result.route]
    return out


def write_solution(
    result: Result,
    path: PathLike,
    *,
    force: bool = False,
    instance: OPInstance | None = None,
) -> Path:
    """Write ``result`` as a solution JSON file; refuses to overwrite unless ``force``."""
    return write_text(path, dumps_by_key(solution_to_dict(result, instance)), force=force)


def read_solution(path: PathLike) -> dict[str, Any]:
    """Read a solution file: eace JSON, or an EA4OP ``.sol`` file (``route_ids`` only).

    The dict has at least ``route`` (node indices) or ``route_ids`` (external ids).
    """
    if Path(path).suffix.lower() == ".sol":
        from eace_opt.io.oplib import read_oplib_solution

        return read_oplib_solution(path)
    data = load_json(path)
    if isinstance(data, list):
        data = {"route": data}
    if not isinstance(data, Mapping):
        raise InstanceFormatError("expected a JSON object with a 'route'", path=str(path))
    if "format" in data and data["format"] != SOLUTION_FORMAT:
        raise InstanceFormatError(
            f"field 'format': expected {SOLUTION_FORMAT!r}, got {data['format']!r}", path=str(path)
        )
    if "version" in data and (
        isinstance(data["version"], bool) or data["version"] != SOLUTION_VERSION
    ):
        raise InstanceFormatError(
            f"field 'version': unsupported version {data['version']!r} "
            f"(this reader knows {SOLUTION_VERSION})",
            path=str(path),
        )
    if "instance" in data and not isinstance(data["instance"], str):
        raise InstanceFormatError("field 'instance': must be a string", path=str(path))
    if not {"route", "route_ids", "uav_walk", "routes"} & set(data):
        raise InstanceFormatError("field 'route': missing", path=str(path))
    if "routes" in data:
        routes = data["routes"]
        if not isinstance(routes, list) or not all(
            isinstance(r, list) and all(isinstance(i, int) and not isinstance(i, bool) for i in r)
            for r in routes
        ):
            raise InstanceFormatError(
                "field 'routes': must be a list of routes of integer indices", path=str(path)
            )
    for key in ("route", "route_ids"):
        if key in data and not isinstance(data[key], list):
            raise InstanceFormatError(f"field '{key}': must be a list", path=str(path))
    if "route" in data and not all(
        isinstance(i, int) and not isinstance(i, bool) for i in data["route"]
    ):
        raise InstanceFormatError("field 'route': must hold integer indices", path=str(path))
    return dict(data)


def route_from_ids(
    instance: OPInstance, ids: Sequence[Hashable], *, path: PathLike | None = None
) -> list[int]:
    """Instance indices of a route given by external node ids (``node_ids``, else 1-based)."""
    if instance.node_ids is not None:
        index = {i: k for k, i in enumerate(instance.node_ids)}
        index.update({str(i): k for k, i in enumerate(instance.node_ids) if str(i) not in index})
    else:
        index = {k + 1: k for k in range(instance.num_nodes)}
    try:
        return [index[i] for i in ids]
    except KeyError as exc:
        raise InstanceFormatError(
            f"field 'route_ids': unknown node id {exc.args[0]!r}",
            path=None if path is None else str(path),
        ) from None


def result_from_dict(
    data: Mapping[str, Any], instance: OPInstance, *, path: PathLike | None = None
) -> Result | list[int] | list[list[int]]:
    """The :class:`Result` a solution dict claims, or the bare route when it claims nothing.

    A dict with only ``route`` / ``route_ids`` gives the route (to validate on its own); one
    with ``objective`` gives a Result whose claimed objective, length and bound the
    validator checks too.
    """
    where = None if path is None else str(path)
    _check_instance_name(data, instance.name, where)
    if data.get("routes") is not None:
        return _team_result(data, where)
    if "route" in data:
        route = [int(i) for i in data["route"]]
        huge = [i for i in route if abs(i) >= 2**63]
        if huge:
            raise InstanceFormatError(
                f"field 'route': index {huge[0]} is not a node index", path=where
            )
        if "route_ids" in data and route_from_ids(instance, data["route_ids"], path=path) != route:
            raise InstanceFormatError(
                "field 'route_ids': the ids name another route than 'route'", path=where
            )
    else:
        route = route_from_ids(instance, data["route_ids"], path=path)
    if "objective" not in data:
        return route
    status = _claimed_status(data, where)
    walk = data.get("walk")
    if walk is not None and not (isinstance(walk, list) and all(_is_node_id(u) for u in walk)):
        raise InstanceFormatError("field 'walk': must be a list of node ids or null", path=where)
    return Result(
        route=tuple(route),
        objective=float(data["objective"]),
        status=status,
        solver=str(data.get("solver", "?")),
        runtime_s=float(data.get("runtime_s") or 0.0),
        bound=data.get("bound"),
        length=float(data["length"])
        if data.get("length") is not None
        else instance.route_length(route),
        walk=None if walk is None else tuple(walk),
        stats=dict(data.get("stats") or {}),
    )


def _team_result(data: Mapping[str, Any], where: str | None) -> Result | list[list[int]]:
    """A team solution's routes, or the Result it claims (objective, length, bound)."""
    routes = [[int(i) for i in r] for r in data["routes"]]
    huge = [i for r in routes for i in r if abs(i) >= 2**63]
    if huge:
        raise InstanceFormatError(
            f"field 'routes': index {huge[0]} is not a node index", path=where
        )
    if "objective" not in data:
        return routes
    status = _claimed_status(data, where)
    return Result(
        route=(),
        objective=float(data["objective"]),
        status=status,
        solver=str(data.get("solver", "?")),
        runtime_s=float(data.get("runtime_s") or 0.0),
        bound=data.get("bound"),
        length=float(data.get("length") or 0.0),
        stats=dict(data.get("stats") or {}),
        routes=tuple(tuple(r) for r in routes),
    )


def _claimed_status(data: Mapping[str, Any], where: str | None) -> Status:
    """The status a solution claims, after checking its numbers are finite where given."""
    try:
        status = Status(data.get("status", "feasible"))
    except ValueError:
        raise InstanceFormatError(
            f"field 'status': unknown status {data.get('status')!r}", path=where
        ) from None
    _finite(data, "objective", where, required=True)
    for key in ("length", "bound", "runtime_s"):
        _finite(data, key, where)
    return status


def _is_node_id(u: Any) -> bool:
    """A JSON node id: an integer (not a boolean) or a string."""
    return isinstance(u, int | str) and not isinstance(u, bool)


def _check_instance_name(data: Mapping[str, Any], name: str, where: str | None) -> None:
    """A JSON solution that names its instance must name this one."""
    if not ("format" in data or "kind" in data) or "instance" not in data:
        return
    if data["instance"] != name:
        raise InstanceFormatError(
            f"field 'instance': the solution is for {data['instance']!r}, not {name!r}",
            path=where,
        )


def _finite(
    data: Mapping[str, Any], key: str, where: str | None, *, required: bool = False
) -> None:
    """``data[key]`` is a finite JSON number (or absent / null unless ``required``)."""
    v = data.get(key)
    if v is None:
        if required:
            what = "missing" if key not in data else "null; a claim needs a number"
            raise InstanceFormatError(f"field '{key}': {what}", path=where)
        return
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise InstanceFormatError(f"field '{key}': {v!r} is not a number", path=where)
    if not math.isfinite(v):
        raise InstanceFormatError(f"field '{key}': {v!r} is not a finite number", path=where)


def coupled_result_from_dict(
    data: Mapping[str, Any], instance: CoupledInstance, *, path: PathLike | None = None
) -> CoupledResult:
    """The :class:`CoupledResult` a coupled solution dict claims; bad fields name themselves.

    Every claimed number must be finite, ``fallback`` a JSON boolean, the walks lists and
    ``collect`` null or ``{"ground": .., "air": ..}``.
    """
    where = None if path is None else str(path)
    _check_instance_name(data, instance.name, where)
    for key in _COUPLED_NUMBERS:
        _finite(data, key, where, required=True)
    for key in ("bound", "runtime_s"):
        _finite(data, key, where)
    if "fallback" in data and not isinstance(data["fallback"], bool):
        raise InstanceFormatError(
            f"field 'fallback': {data['fallback']!r} is not a JSON boolean (true or false)",
            path=where,
        )
    for key in ("uav_walk", "ugv_walk"):
        walk = data.get(key)
        if not isinstance(walk, list) or not all(_is_node_id(u) for u in walk):
            raise InstanceFormatError(f"field '{key}': must be a list of node ids", path=where)
    collect = data.get("collect", ...)
    if collect is ...:
        raise InstanceFormatError("field 'collect': missing", path=where)
    if collect is not None and not (
        isinstance(collect, Mapping)
        and set(collect) == {"ground", "air"}
        and all(_is_node_id(u) for u in collect.values())
    ):
        raise InstanceFormatError(
            'field \'collect\': expected null or {"ground": id, "air": id}', path=where
        )
    if "stats" in data and not isinstance(data["stats"], Mapping | None):
        raise InstanceFormatError("field 'stats': must be an object", path=where)
    from eace_opt.coupled.result import CoupledResult

    try:
        return CoupledResult.from_dict(data)
    except KeyError as exc:
        raise InstanceFormatError(f"not a coupled solution: {exc.args[0]}", path=where) from None
    except (TypeError, ValueError) as exc:
        raise InstanceFormatError(f"not a coupled solution: {exc}", path=where) from None
