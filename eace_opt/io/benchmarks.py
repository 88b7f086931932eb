"""The public OP benchmark folder: where it is, its files, best-known values, verified routes.

The folder is ``$EACE_BENCHMARKS`` when set, else ``../shared/benchmarks/op`` next to the
repository root. It holds the Tsiligirides and Chao sets, the OPLib gen1-3 instances,
``best_known.csv`` and ``verified_routes.csv`` (see the folder's README). The team
orienteering set of Chao, Golden & Wasil (387 files, ``Set_*/p*.txt``, with its own
``best_known.csv``) lies beside it in ``top/`` (:func:`top_benchmark_dir`).
"""

from __future__ import annotations

import csv
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TypeVar

from eace_opt.errors import InstanceFormatError
from eace_opt.instance import OPInstance

__all__ = [
    "BENCHMARK_SETS",
    "BestKnown",
    "TopBestKnown",
    "VerifiedRoute",
    "benchmark_dir",
    "benchmark_set",
    "iter_benchmark_files",
    "load_all_best_known",
    "load_best_known",
    "load_top_best_known",
    "load_verified_routes",
    "top_benchmark_dir",
]

BENCHMARK_SETS = {
    "tsiligirides_1": "tsiligirides/set_1/*.txt",
    "tsiligirides_2": "tsiligirides/set_2/*.txt",
    "tsiligirides_3": "tsiligirides/set_3/*.txt",
    "chao_64": "chao/set_64/*.txt",
    "chao_66": "chao/set_66/*.txt",
    "oplib_gen1": "oplib/instances/gen1/*.oplib",
    "oplib_gen2": "oplib/instances/gen2/*.oplib",
    "oplib_gen3": "oplib/instances/gen3/*.oplib",
}
"""Set name (as in ``best_known.csv``) -> glob of its instance files in the folder."""


@dataclass(frozen=True)
class BestKnown:
    """One row of ``best_known.csv``."""

    set: str
    instance_file: str
    n_nodes: int
    budget: float
    best_known: float
    proven_optimal: bool
    source: str


@dataclass(frozen=True)
class VerifiedRoute:
    """One row of ``verified_routes.csv``: a route attaining ``best_known``.

    ``route`` holds the file's node numbers: 1-based file order for the classic sets, the
    node ids for OPLib (depot repeated at the end).
    """

    instance_file: str
    score: float
    length: float
    route: tuple[int, ...]

    def indices(self, instance: OPInstance) -> list[int]:
        """The route as instance indices."""
        if instance.node_ids is not None:
            index = {i: k for k, i in enumerate(instance.node_ids)}
            return [index[i] for i in self.route]
        return [i - 1 for i in self.route]


def benchmark_dir() -> Path | None:
    """The benchmark folder, or None when it is absent."""
    env = os.environ.get("EACE_BENCHMARKS")
    if env:
        p = Path(env)
    else:
        p = Path(__file__).resolve().parents[2].parent / "shared" / "benchmarks" / "op"
    return p if p.is_dir() else None


def top_benchmark_dir() -> Path | None:
    """The team orienteering folder (``top/`` beside the OP folder), or None when absent."""
    env = os.environ.get("EACE_BENCHMARKS")
    shared = Path(__file__).resolve().parents[2].parent / "shared" / "benchmarks"
    p = (Path(env).parent if env else shared) / "top"
    return p if p.is_dir() else None


@dataclass(frozen=True)
class TopBestKnown:
    """One row of the team orienteering ``best_known.csv``."""

    set: str
    instance_file: str
    n_nodes: int
    vehicles: int
    tmax: float
    best_known: float
    proven_optimal: bool
    source: str


def load_top_best_known(root: Path) -> dict[str, TopBestKnown]:
    """The team orienteering ``best_known.csv`` keyed by ``instance_file``."""
    return _keyed_rows(Path(root) / "best_known.csv", _top_best_known)


def _top_best_known(row: dict[str, str]) -> TopBestKnown:
    return TopBestKnown(
        set=row["set"],
        instance_file=row["instance_file"],
        n_nodes=int(row["n_nodes"]),
        vehicles=int(row["vehicles"]),
        tmax=float(row["tmax"]),
        best_known=float(row["best_known"]),
        proven_optimal=row["proven_optimal"].strip().lower() == "true",
        source=row["source"],
    )


def benchmark_set(root: Path, path: Path) -> str | None:
    """The set name of an instance file under ``root``, or None."""
    rel = Path(path).resolve().relative_to(Path(root).resolve())
    for name, pattern in BENCHMARK_SETS.items():
        if rel.match(pattern):
            return name
    return None


def iter_benchmark_files(root: Path, sets: Iterable[str] | None = None) -> Iterator[Path]:
    """Instance files of the given sets (all sets by default), sorted within each set."""
    names = list(BENCHMARK_SETS) if sets is None else list(sets)
    for name in names:
        if name not in BENCHMARK_SETS:
            raise KeyError(f"unknown benchmark set {name!r}; known: {', '.join(BENCHMARK_SETS)}")
        yield from sorted(Path(root).glob(BENCHMARK_SETS[name]))


_Row = TypeVar("_Row")


def _keyed_rows(path: Path, make: Callable[[dict[str, str]], _Row]) -> dict[str, _Row]:
    """``make(row)`` for every row of the CSV file ``path``, keyed by its ``instance_file``;
    a missing file, a missing field or a bad value is an :class:`InstanceFormatError`."""
    if not path.is_file():
        raise InstanceFormatError("no such file", path=str(path))
    with path.open(newline="", encoding="utf-8") as fh:
        rows = [(i + 2, row) for i, row in enumerate(csv.DictReader(fh))]
    out: dict[str, _Row] = {}
    for line, row in rows:
        try:
            out[row["instance_file"]] = make(row)
        except (KeyError, ValueError, AttributeError) as exc:
            raise InstanceFormatError(f"bad row: {exc}", path=str(path), line=line) from None
    return out


def _best_known(row: dict[str, str]) -> BestKnown:
    return BestKnown(
        set=row["set"],
        instance_file=row["instance_file"],
        n_nodes=int(row["n_nodes"]),
        budget=float(row["budget"]),
        best_known=float(row["best_known"]),
        proven_optimal=row["proven_optimal"].strip().lower() == "true",
        source=row["source"],
    )


def _verified_route(row: dict[str, str]) -> VerifiedRoute:
    return VerifiedRoute(
        instance_file=row["instance_file"],
        score=float(row["score"]),
        length=float(row["length"]),
        route=tuple(int(x) for x in row["route"].split("-")),
    )


def load_best_known(root: Path) -> dict[str, BestKnown]:
    """``best_known.csv`` keyed by ``instance_file`` (path relative to ``root``)."""
    return _keyed_rows(Path(root) / "best_known.csv", _best_known)


LARGE_OPLIB = "oplib-large"
"""The sub-folder of the OP benchmark folder with the OPLib instances above 400 nodes and their
own ``best_known.csv`` (paths relative to that sub-folder)."""


def load_all_best_known(root: Path) -> dict[str, BestKnown]:
    """``best_known.csv`` of ``root`` and of its ``oplib-large`` sub-folder (when present) in one
    table keyed by the path relative to ``root``, so every instance of the folder has one key."""
    out = load_best_known(root)
    large = Path(root) / LARGE_OPLIB
    if (large / "best_known.csv").is_file():
        for key, row in load_best_known(large).items():
            full = f"{LARGE_OPLIB}/{key}"
            out[full] = replace(row, instance_file=full)
    return out


def load_verified_routes(root: Path) -> dict[str, VerifiedRoute]:
    """``verified_routes.csv`` keyed by ``instance_file``."""
    return _keyed_rows(Path(root) / "verified_routes.csv", _verified_route)
