"""Save and load a :class:`~eace_opt.roadmap.prm.DualLayerPRM` as one JSON file.

The file holds the parameters, both layers (node id, position, reward, best yaw; edges
with their length), the projection π, the next node id and the random generator state, so
a loaded roadmap continues exactly as the saved one would have. The map snapshot used to
find changed voxels is not stored: the first update after a load re-checks every node and
edge against the map it is given.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from eace_opt.errors import InstanceFormatError
from eace_opt.roadmap.params import PRMParams
from eace_opt.robots import MissionParams, UAVParams, UGVParams

if TYPE_CHECKING:
    from eace_opt.roadmap.prm import DualLayerPRM

__all__ = ["load_prm", "prm_from_dict", "prm_to_dict", "save_prm"]

FORMAT = "eace-dual-prm"
VERSION = 1


def prm_to_dict(prm: DualLayerPRM) -> dict[str, Any]:
    """JSON-able dictionary of a roadmap."""

    def nodes(g: Any) -> list[list[float]]:
        return [
            [int(u), *(float(x) for x in d["pos"]), float(d["reward"]), float(d["best_yaw"])]
            for u, d in g.nodes(data=True)
        ]

    def edges(g: Any) -> list[list[float]]:
        return [[int(u), int(v), float(d["length"])] for u, v, d in g.edges(data=True)]

    return {
        "format": FORMAT,
        "version": VERSION,
        "uav": dataclasses.asdict(prm.uav),
        "ugv": dataclasses.asdict(prm.ugv),
        "mission": dataclasses.asdict(prm.mission),
        "params": dataclasses.asdict(prm.params),
        "seed": prm.seed,
        "next_id": prm._next_id,
        "rng_state": prm._rng.bit_generator.state,
        "air_nodes": nodes(prm.uav_graph),
        "ground_nodes": nodes(prm.ugv_graph),
        "air_edges": edges(prm.uav_graph),
        "ground_edges": edges(prm.ugv_graph),
        "projection": [[int(a), int(g)] for a, g in prm.projection.items()],
    }


def prm_from_dict(d: dict[str, Any], path: str | None = None) -> DualLayerPRM:
    """Rebuild a roadmap from :func:`prm_to_dict` output; bad content raises with the path."""
    from eace_opt.roadmap.prm import DualLayerPRM

    if d.get("format") != FORMAT or d.get("version") != VERSION:
        raise InstanceFormatError(f"not an {FORMAT} v{VERSION} file", path=path)
    try:
        prm = DualLayerPRM(
            UAVParams(**d["uav"]),
            UGVParams(**d["ugv"]),
            MissionParams(**d["mission"]),
            seed=int(d["seed"]),
            params=PRMParams(**d["params"]),
        )
        for g, key in ((prm.uav_graph, "air_nodes"), (prm.ugv_graph, "ground_nodes")):
            for u, x, y, z, reward, yaw in d[key]:
                g.add_node(
                    int(u), pos=np.array([x, y, z], dtype=float), reward=reward, best_yaw=yaw
                )
        for g, key in ((prm.uav_graph, "air_edges"), (prm.ugv_graph, "ground_edges")):
            for u, v, length in d[key]:
                if int(u) not in g or int(v) not in g:
                    raise InstanceFormatError(
                        f"{key}: edge ({u}, {v}) has a missing node", path=path
                    )
                g.add_edge(int(u), int(v), length=float(length))
        for a, gid in d["projection"]:
            if int(a) not in prm.uav_graph or int(gid) not in prm.ugv_graph:
                raise InstanceFormatError(f"projection: ({a}, {gid}) has a missing node", path=path)
            prm.projection[int(a)] = int(gid)
        prm._next_id = int(d["next_id"])
        prm._rng.bit_generator.state = d["rng_state"]
    except (KeyError, TypeError, ValueError) as exc:
        raise InstanceFormatError(f"malformed roadmap file: {exc!r}", path=path) from exc
    return prm


def save_prm(prm: DualLayerPRM, path: str | Path) -> Path:
    """Write ``prm`` to ``path`` (JSON); returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(prm_to_dict(prm)))
    return p


def load_prm(path: str | Path) -> DualLayerPRM:
    """Read a roadmap written by :func:`save_prm`."""
    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InstanceFormatError(f"cannot read roadmap: {exc}", path=str(p)) from exc
    return prm_from_dict(d, path=str(p))
