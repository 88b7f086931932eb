"""Instance and solution readers and writers.

:func:`read_instance` detects the format of a file: the classic OP text format (Tsiligirides,
Chao), the Chao team orienteering format (``n`` / ``m`` / ``tmax`` header), OPLib
(TSPLIB-like), eace JSON (``"format": "eace-op"``) or a coupled UAV/UGV instance
(``"format": "eace-coupled"``). Writers never overwrite a file unless ``force=True``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from eace_opt.errors import InstanceFormatError, OutputExistsError
from eace_opt.instance import OPInstance
from eace_opt.io.classic import read_classic, write_classic
from eace_opt.io.common import PathLike, is_number, read_lines
from eace_opt.io.json_format import (
    instance_from_dict,
    instance_to_dict,
    load_json,
    read_json_instance,
    write_json_instance,
)
from eace_opt.io.oplib import read_oplib, read_oplib_solution, write_oplib
from eace_opt.io.solution import (
    read_solution,
    result_from_dict,
    route_from_ids,
    solution_to_dict,
    write_solution,
)
from eace_opt.io.top import looks_like_top, read_top, write_top

if TYPE_CHECKING:
    from eace_opt.coupled.instance import CoupledInstance

__all__ = [
    "FORMATS",
    "OutputExistsError",
    "detect_format",
    "instance_from_dict",
    "instance_to_dict",
    "read_classic",
    "read_instance",
    "read_json_instance",
    "read_oplib",
    "read_oplib_solution",
    "read_solution",
    "read_top",
    "result_from_dict",
    "route_from_ids",
    "solution_to_dict",
    "write_classic",
    "write_instance",
    "write_json_instance",
    "write_oplib",
    "write_solution",
    "write_top",
]

FORMATS = ("classic", "top", "oplib", "json", "coupled")
"""Format names accepted by :func:`read_instance` / :func:`write_instance`."""

_SUFFIXES = {".txt": "classic", ".op": "classic", ".oplib": "oplib", ".json": "json"}


def detect_format(path: PathLike) -> str:
    """The format of an instance file: ``classic``, ``top``, ``oplib``, ``json`` or ``coupled``.

    The content decides (the suffix is not trusted): JSON starts with ``{``; a TSPLIB-like
    header starts with ``KEY :`` or a section name; a first line of two numbers is the
    classic format (so is a first line starting with a digit, whose numbers the classic reader
    then checks); a first line ``n <count>`` opens the Chao TOP format. JSON objects with
    ``"format": "eace-coupled"`` are coupled instances.
    """
    lines = read_lines(path)
    first_line, first = next((i + 1, s.strip()) for i, s in enumerate(lines) if s.strip())
    if first.startswith(("{", "[")):
        data = load_json(path)
        if isinstance(data, dict) and data.get("format") == "eace-coupled":
            return "coupled"
        return "json"
    head = first.split()[0].rstrip(":")
    if ":" in first or (head.isupper() and head.isidentifier()):
        return "oplib"
    fields = first.split()
    if looks_like_top(fields):
        return "top"
    if all(is_number(t) for t in fields) or fields[0][:1].isdigit() or fields[0][:1] in "+-.":
        return "classic"
    raise InstanceFormatError(
        f"unknown instance format (first line {first[:40]!r} is neither JSON, an OPLib "
        "header nor 'budget paths')",
        path=str(path),
        line=first_line,
    )


def read_instance(path: PathLike) -> OPInstance | CoupledInstance:
    """Read an instance file of any supported format (detected from its content)."""
    fmt = detect_format(path)
    if fmt == "classic":
        return read_classic(path)
    if fmt == "top":
        return read_top(path)
    if fmt == "oplib":
        return read_oplib(path)
    if fmt == "coupled":
        from eace_opt.io.coupled_json import read_coupled_json

        return read_coupled_json(Path(path))
    return read_json_instance(path)


def write_instance(
    instance: Any, path: PathLike, *, format: str | None = None, force: bool = False
) -> Path:
    """Write ``instance`` to ``path`` in ``format`` (default: from the suffix, else JSON).

    ``.txt`` / ``.op`` -> classic (the TOP format for an instance read from one), ``.oplib``
    -> OPLib, anything else -> JSON. A
    :class:`~eace_opt.coupled.instance.CoupledInstance` is always written as coupled JSON.
    Never overwrites an existing file unless ``force``.
    """
    if not isinstance(instance, OPInstance):
        from eace_opt.io.coupled_json import write_coupled_json

        return write_coupled_json(instance, Path(path), force=force)
    fmt = format or _SUFFIXES.get(Path(path).suffix.lower(), "json")
    if fmt == "classic" and format is None and instance.metadata.get("format") == "top":
        fmt = "top"
    if fmt == "top":
        return write_top(instance, path, force=force)
    if fmt == "classic":
        return write_classic(instance, path, force=force)
    if fmt == "oplib":
        return write_oplib(instance, path, force=force)
    if fmt == "json":
        return write_json_instance(instance, path, force=force)
    raise ValueError(f"unknown format {fmt!r}; known: classic, top, oplib, json")
