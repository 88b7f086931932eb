"""Save and load a :class:`~eace_opt.roadmap.prm.DualLayerPRM` as one JSON file.

The file holds the parameters, both layers (node id, position, reward, best yaw; edges
with their length), the projection π, the next node id and the random generator state, so
a loaded roadmap continues exactly as the saved one would have. The map snapshot used to
find changed voxels is not stored: the first update after a load re-checks every node and
edge against the map it is given.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from eace_opt.atomic import atomic_write_text
from eace_opt.errors import InstanceFormatError
from eace_opt.roadmap.prm import DualLayerPRM

__all__ = ["load_prm", "prm_from_dict", "prm_to_dict", "save_prm"]

FORMAT = "eace-dual-prm"
VERSION = 1


def prm_to_dict(prm: DualLayerPRM) -> dict[str, Any]:
    """JSON-able dictionary of a roadmap: the format tag and :meth:`DualLayerPRM.to_state`."""
    return {"format": FORMAT, "version": VERSION, **prm.to_state()}


def prm_from_dict(d: dict[str, Any], path: str | None = None) -> DualLayerPRM:
    """Rebuild a roadmap from :func:`prm_to_dict` output; bad content raises with the path."""
    if d.get("format") != FORMAT or d.get("version") != VERSION:
        raise InstanceFormatError(f"not an {FORMAT} v{VERSION} file", path=path)
    return DualLayerPRM.from_state(d, source=path)


def save_prm(prm: DualLayerPRM, path: str | Path) -> Path:
    """Write ``prm`` to ``path`` (JSON); returns the path."""
    return atomic_write_text(path, json.dumps(prm_to_dict(prm)))


def load_prm(path: str | Path) -> DualLayerPRM:
    """Read a roadmap written by :func:`save_prm`."""
    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InstanceFormatError(f"cannot read roadmap: {exc}", path=str(p)) from exc
    return prm_from_dict(d, path=str(p))
