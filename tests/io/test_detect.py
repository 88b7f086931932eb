"""Format detection by content, and the coupled-instance hand-off."""

from __future__ import annotations

import json
import sys
import types
from pathlib import Path

import pytest

from eace_opt.errors import InstanceFormatError
from eace_opt.io import detect_format, read_instance


@pytest.mark.parametrize(
    ("name", "fmt"),
    [
        ("classic_tiny.txt", "classic"),
        ("classic_crlf.txt", "classic"),
        ("tiny_euc.oplib", "oplib"),
        ("tiny_lower.oplib", "oplib"),
        ("tiny_coords.json", "json"),
        ("tiny_roadmap.json", "json"),
    ],
)
def test_detects_by_content(io_data: Path, tmp_path: Path, name: str, fmt: str) -> None:
    assert detect_format(io_data / name) == fmt
    renamed = tmp_path / "instance.dat"
    renamed.write_bytes((io_data / name).read_bytes())
    assert detect_format(renamed) == fmt


def test_unknown_content(tmp_path: Path) -> None:
    p = tmp_path / "x.txt"
    p.write_text("hello world\n")
    with pytest.raises(InstanceFormatError, match=r"x\.txt:1: unknown instance format"):
        read_instance(p)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InstanceFormatError, match="no such file"):
        read_instance(tmp_path / "nope.txt")


def test_coupled_json_goes_to_the_coupled_reader(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    p = tmp_path / "c.json"
    p.write_text(json.dumps({"format": "eace-coupled", "version": 1}))
    seen: list[Path] = []
    fake = types.ModuleType("eace_opt.io.coupled_json")
    fake.read_coupled_json = lambda path: seen.append(Path(path)) or "coupled"  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "eace_opt.io.coupled_json", fake)
    assert detect_format(p) == "coupled"
    assert read_instance(p) == "coupled"
    assert seen == [p]
