"""World files: export of every built-in world, exact read-back, and one test per field rule."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main
from eace_opt.errors import InstanceFormatError, OutputExistsError
from eace_opt.exploration.world_file import (
    parse_world_spec,
    read_world_file,
    spec_to_dict,
    write_world_file,
)
from eace_opt.exploration.world_loader import env_spec, load_world
from eace_opt.exploration.worlds import ENV_NAMES, make_world

SCHEMA = Path(__file__).resolve().parents[2] / "docs" / "world-format.schema.json"


@pytest.mark.parametrize("env", ENV_NAMES)
def test_export_reads_back_identical(tmp_path, env, capsys):
    path = tmp_path / f"{env}.json"
    assert main(["world", "export", env, "-o", str(path)]) == 0
    assert "wrote" in capsys.readouterr().out
    want = make_world(env, explorable=False)
    got = load_world(path)
    assert got.name == want.name
    assert np.array_equal(got.occupied, want.occupied)
    assert np.array_equal(got.bounds_min, want.bounds_min)
    assert np.array_equal(got.bounds_max, want.bounds_max)
    assert np.array_equal(got.start_xy, want.start_xy)
    assert got.scenario == want.scenario
    assert got.boxes == want.boxes
    assert got.key() == want.key()  # same explorable cache entry
    assert got.occupied_boxes == want.boxes and got.collision_triangles is None


def test_exported_file_follows_the_schema(tmp_path):
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(SCHEMA.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    path = write_world_file(env_spec("lab"), tmp_path / "lab.json")
    data = json.loads(path.read_text())
    jsonschema.validate(data, schema)
    bad = dict(data, colour="red")
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)


def test_writer_refuses_an_existing_file_and_leaves_no_temporary(tmp_path):
    path = write_world_file(env_spec("env3"), tmp_path / "w.json")
    before = path.read_text()
    with pytest.raises(OutputExistsError):
        write_world_file(env_spec("lab"), path)
    assert path.read_text() == before
    write_world_file(env_spec("lab"), path, force=True)
    assert read_world_file(path).name == "lab"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.json"]
    assert main(["world", "export", "lab", "-o", str(path)]) == 2


def test_spec_round_trips_through_its_dict(tmp_path):
    spec = parse_world_spec(_mesh_doc(), "w.json", tmp_path)
    again = parse_world_spec(spec_to_dict(spec), "w.json", tmp_path)
    assert again == spec


def _mesh_doc() -> dict:
    return {
        "format": "eace-world",
        "version": 1,
        "name": "room",
        "scenario": "simulation",
        "resolution": 0.1,
        "bounds": {"min": [-2.0, -2.0, -0.1], "max": [2.0, 2.0, 2.0]},
        "start": [-1.0, 0.0],
        "frame": True,
        "boxes": [{"lo": [1.0, -1.0, 0.0], "hi": [1.4, -0.6, 0.5], "kind": "clutter"}],
        "meshes": [
            {"path": "room.ply", "scale": 1.0, "up": "z", "translation": [0.0, 0.0, 0.0]},
            {"path": "sofa.obj", "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
        ],
        "crop": {"min": [-2.0, -2.0, -0.1], "max": [2.0, 2.0, 2.0]},
        "metadata": {"source": "test"},
    }


def _set(doc: dict, path: str, value) -> dict:
    doc = copy.deepcopy(doc)
    keys = path.split(".")
    node = doc
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node[k]
    last = keys[-1]
    if value is _DELETE:
        if isinstance(node, list):
            del node[int(last)]
        else:
            del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return doc


_DELETE = object()

CORRUPTIONS = [
    ("colour", "red", "colour: unknown key"),
    ("bounds.mid", [0, 0, 0], "bounds.mid: unknown key"),
    ("boxes.0.color", "red", "boxes[0].color: unknown key"),
    ("meshes.0.units", "cm", "meshes[0].units: unknown key"),
    ("crop.lo", [0, 0, 0], "crop.lo: unknown key"),
    ("format", "eace-op", "format: must be 'eace-world'"),
    ("version", 2, "version: unsupported version 2"),
    ("version", _DELETE, "version: missing"),
    ("name", "", "name: must be a non-empty string"),
    ("scenario", "mars", "scenario: unknown scenario"),
    ("resolution", 0, "resolution: must be > 0"),
    ("resolution", "fine", "resolution: must be a number"),
    ("resolution", float("nan"), "resolution: must be finite"),
    ("resolution", True, "resolution: must be a number"),
    ("bounds.min", [0, 0], "bounds.min: must be a list of 3 numbers"),
    ("bounds.max", [2.0, -3.0, 2.0], "bounds: max y -3 must exceed min y -2"),
    ("bounds.min", [-2.0, -2.0, 0.5], "bounds: the floor is at z = 0"),
    ("bounds.max", _DELETE, "bounds.max: missing"),
    ("start", [1.0], "start: must be a list of 2 numbers"),
    ("start", [1.0, float("inf")], "start[1]: must be finite"),
    ("frame", "yes", "frame: must be true or false"),
    ("boxes", {}, "boxes: must be a list"),
    ("boxes.0.hi", [0.0, 0.0, 0.0], "boxes[0]: hi"),
    ("boxes.0.lo", _DELETE, "boxes[0].lo: missing"),
    ("boxes.0.kind", 3, "boxes[0].kind: must be a non-empty string"),
    ("meshes", "room.ply", "meshes: must be a list"),
    ("meshes.0.path", _DELETE, "meshes[0].path: missing"),
    ("meshes.0.path", "/abs/room.ply", "meshes[0].path: must be relative"),
    ("meshes.0.scale", -1, "meshes[0].scale: must be > 0"),
    ("meshes.0.up", "x", "meshes[0].up: must be one of z, y"),
    ("meshes.0.translation", [0, 0], "meshes[0].translation: must be a list of 3 numbers"),
    ("meshes.1.rotation", [[1, 0, 0], [0, 1, 0]], "meshes[1].rotation: must be 3 rows"),
    ("meshes.1.rotation", [[2, 0, 0], [0, 1, 0], [0, 0, 1]], "must be a rotation"),
    ("meshes.1.rotation", [[-1, 0, 0], [0, 1, 0], [0, 0, 1]], "must be a rotation"),
    ("meshes.1.up", "y", "meshes[1].rotation: give either rotation or up"),
    ("crop.max", [1.0, 1.0, -1.0], "crop: max z -1 must exceed min z -0.1"),
    ("metadata", [], "metadata: must be an object"),
]


@pytest.mark.parametrize(("where", "value", "message"), CORRUPTIONS)
def test_every_field_rule_refuses_a_corrupted_file(where, value, message):
    doc = _set(_mesh_doc(), where, value)
    with pytest.raises(InstanceFormatError) as err:
        parse_world_spec(doc, "w.json")
    text = str(err.value)
    assert text.startswith("w.json: ") and message in text and "\n" not in text


def test_the_original_document_is_valid():
    spec = parse_world_spec(_mesh_doc(), "w.json")
    assert spec.name == "room" and len(spec.meshes) == 2 and spec.frame


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ([], "must be an object"),
        ({"format": "eace-world", "version": 1, "resolution": 0.1}, "at least one box or mesh"),
        (
            {"format": "eace-world", "version": 1, "boxes": [{"lo": [0, 0, 0], "hi": [1, 1, 1]}]},
            "bounds: missing",
        ),
    ],
)
def test_structural_errors(doc, message):
    with pytest.raises(InstanceFormatError, match=message):
        parse_world_spec(doc, "w.json")


def test_unreadable_files_name_the_file_and_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{\n "format": "eace-world",\n "version": 1,,\n}')
    with pytest.raises(InstanceFormatError, match=r"bad\.json:3: not JSON"):
        read_world_file(bad)
    binary = tmp_path / "bin.json"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InstanceFormatError, match="not a UTF-8 text file"):
        read_world_file(binary)


SCHEMA_EXPRESSES = ("unknown key", "must be 'eace-world'", "unsupported version", "missing",
                    "must be > 0", "must be a number", "must be a list", "must be true or false",
                    "must be an object", "must be one of z, y", "give either rotation or up",
                    "must be a non-empty string", "unknown scenario", "must be 3 rows")  # fmt: skip


@pytest.mark.parametrize(
    ("where", "value", "message"),
    [c for c in CORRUPTIONS if any(k in c[2] for k in SCHEMA_EXPRESSES)],
)
def test_the_schema_refuses_what_it_can_express(where, value, message):
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(SCHEMA.read_text())
    jsonschema.validate(_mesh_doc(), schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(_set(_mesh_doc(), where, value), schema)
