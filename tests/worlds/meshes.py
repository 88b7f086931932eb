"""Small meshes written in every supported format, built in the test's own folder."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest

o3d = pytest.importorskip("open3d")

FORMATS = ("ply", "obj", "stl", "off", "gltf", "glb")

_UNIT = np.array(
    [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1]],
    dtype=np.float64,
)
_FACES = np.array(
    [
        [0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
        [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5],
    ],
    dtype=np.int64,
)  # fmt: skip


def cube(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """A closed box (12 triangles)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return lo + _UNIT * (hi - lo), _FACES.copy()


def quad(a, b, c, d) -> tuple[np.ndarray, np.ndarray]:
    """A zero-thickness rectangle ``a b c d`` (two triangles)."""
    return np.array([a, b, c, d], dtype=np.float64), np.array([[0, 1, 2], [0, 2, 3]])


def join(*parts) -> tuple[np.ndarray, np.ndarray]:
    """Several meshes as one."""
    V, T, n = [], [], 0
    for v, t in parts:
        V.append(v)
        T.append(t + n)
        n += len(v)
    return np.concatenate(V), np.concatenate(T)


def room() -> tuple[np.ndarray, np.ndarray]:
    """A 4 x 4 m open room: floor quad at z = 0, a thin wall at x = 0.33 with a door, a crate."""
    floor = quad((-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0))
    wall_a = quad((0.33, -2, 0), (0.33, -0.5, 0), (0.33, -0.5, 1.5), (0.33, -2, 1.5))
    wall_b = quad((0.33, 0.5, 0), (0.33, 2, 0), (0.33, 2, 1.5), (0.33, 0.5, 1.5))
    crate = cube((1.0, 1.0, 0.0), (1.5, 1.5, 0.6))
    return join(floor, wall_a, wall_b, crate)


def _write_glb(path: Path, V: np.ndarray, T: np.ndarray) -> None:
    """A minimal binary glTF 2.0 file (one mesh, positions and indices)."""
    idx = T.astype("<u4").tobytes()
    pos = V.astype("<f4").tobytes()
    blob = idx + pos
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 1}, "indices": 0, "mode": 4}]}],
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(idx), "target": 34963},
            {"buffer": 0, "byteOffset": len(idx), "byteLength": len(pos), "target": 34962},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5125, "count": int(T.size), "type": "SCALAR"},
            {
                "bufferView": 1,
                "componentType": 5126,
                "count": len(V),
                "type": "VEC3",
                "min": V.min(axis=0).tolist(),
                "max": V.max(axis=0).tolist(),
            },
        ],
    }
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    blob += b"\0" * (-len(blob) % 4)
    total = 12 + 8 + len(js) + 8 + len(blob)
    data = struct.pack("<III", 0x46546C67, 2, total)
    data += struct.pack("<II", len(js), 0x4E4F534A) + js
    data += struct.pack("<II", len(blob), 0x004E4942) + blob
    path.write_bytes(data)


def write_mesh(path: Path, V: np.ndarray, T: np.ndarray) -> Path:
    """Write a mesh in the format its suffix names."""
    path = Path(path)
    if path.suffix == ".glb":
        _write_glb(path, V, T)
        return path
    mesh = o3d.geometry.TriangleMesh()
    mesh.vertices = o3d.utility.Vector3dVector(np.asarray(V, float))
    mesh.triangles = o3d.utility.Vector3iVector(np.asarray(T, np.int32))
    mesh.compute_triangle_normals()
    mesh.compute_vertex_normals()
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        ok = o3d.io.write_triangle_mesh(str(path), mesh)
    assert ok, path
    return path
