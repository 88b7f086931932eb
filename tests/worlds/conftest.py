"""Fixtures of the world tests: small meshes written in the test's own folder."""

from pathlib import Path

import pytest

pytest.importorskip("open3d")

from worlds.meshes import room, write_mesh


@pytest.fixture
def room_file(tmp_path) -> Path:
    """The room of :func:`worlds.meshes.room` as a binary PLY file."""
    return write_mesh(tmp_path / "room.ply", *room())
