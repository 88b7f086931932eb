"""The classic OP text format (Tsiligirides, Chao): reading, writing, round trips."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from eace_opt.errors import InvalidInstanceError, OutputExistsError
from eace_opt.instance import OPInstance
from eace_opt.io import read_classic, read_instance, write_classic


def test_reads_file_order_start_0_end_1(io_data: Path) -> None:
    inst = read_classic(io_data / "classic_tiny.txt")
    assert inst.num_nodes == 6
    assert (inst.start, inst.end) == (0, 1)
    assert inst.budget == 6
    assert inst.rewards.tolist() == [0, 0, 5, 3, 4, 9]
    assert inst.coords is not None and inst.coords[3].tolist() == [2, -1]
    assert inst.name == "classic_tiny"
    assert inst.metadata["format"] == "classic"


def test_distances_are_real_euclidean(io_data: Path) -> None:
    inst = read_classic(io_data / "classic_tiny.txt")
    assert inst.dist[0, 2] == pytest.approx(math.sqrt(2), abs=1e-15)
    assert inst.dist[2, 5] == pytest.approx(math.sqrt(8), abs=1e-15)
    assert inst.dist[0, 1] == 4


def test_crlf_blank_lines_and_missing_final_newline(io_data: Path) -> None:
    a = read_classic(io_data / "classic_tiny.txt")
    b = read_classic(io_data / "classic_crlf.txt")
    assert np.array_equal(a.dist, b.dist)
    assert np.array_equal(a.rewards, b.rewards)
    assert a.budget == b.budget


def test_round_trip_is_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    coords = rng.uniform(-10, 10, size=(8, 2))
    inst = OPInstance.from_coords(coords, rng.integers(0, 9, 8), start=0, end=1, budget=17.25)
    write_classic(inst, tmp_path / "a.txt")
    back = read_instance(tmp_path / "a.txt")
    assert np.array_equal(back.coords, inst.coords)
    assert np.array_equal(back.dist, inst.dist)
    assert np.array_equal(back.rewards, inst.rewards)
    assert back.budget == inst.budget


def test_writer_puts_start_and_end_first(tmp_path: Path) -> None:
    inst = OPInstance.from_coords(
        [[0, 0], [1, 0], [2, 0], [3, 0]], [1, 2, 3, 4], start=2, end=3, budget=5
    )
    write_classic(inst, tmp_path / "b.txt")
    back = read_classic(tmp_path / "b.txt")
    assert back.coords[:2].tolist() == [[2, 0], [3, 0]]
    assert back.rewards.tolist() == [3, 4, 1, 2]


def test_writer_never_overwrites_without_force(tmp_path: Path, line_path: OPInstance) -> None:
    p = tmp_path / "c.txt"
    write_classic(line_path, p)
    with pytest.raises(OutputExistsError, match="exists"):
        write_classic(line_path, p)
    write_classic(line_path.replace(budget=9.0), p, force=True)
    assert read_classic(p).budget == 9


def test_writer_rejects_what_the_format_cannot_hold(
    tmp_path: Path, square_tour: OPInstance, matrix_path: OPInstance
) -> None:
    with pytest.raises(InvalidInstanceError, match="open paths"):
        write_classic(square_tour, tmp_path / "t.txt")
    with pytest.raises(InvalidInstanceError, match="coordinates"):
        write_classic(matrix_path, tmp_path / "m.txt")
