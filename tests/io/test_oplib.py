"""OPLib files: every distance type, explicit matrix formats, solutions, round trips."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from eace_opt.errors import InvalidInstanceError, OutputExistsError
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance, read_oplib, read_oplib_solution, write_oplib


def test_euc_2d_tour_with_ids_scores_and_ignored_keys(io_data: Path) -> None:
    inst = read_oplib(io_data / "tiny_euc.oplib")
    assert inst.is_tour and inst.start == 0
    assert inst.node_ids == (1, 2, 3, 4, 5)
    assert inst.rewards.tolist() == [2, 10, 20, 10, 1]
    assert inst.budget == 10
    # (0,0)-(3,4) = 5; (0,0)-(1.5,0.5) = 1.58 -> 2; (3,4)-(1.5,0.5) = 3.81 -> 4
    assert inst.dist[0, 1] == 5 and inst.dist[0, 4] == 2 and inst.dist[1, 4] == 4
    assert inst.metadata["edge_weight_type"] == "EUC_2D"
    assert inst.metadata["header"]["TSPSOL"] == "17"
    assert inst.metadata["tsplib_name"] == "tiny"


def test_ceil_2d(io_data: Path) -> None:
    inst = read_oplib(io_data / "tiny_ceil.oplib")
    assert inst.dist[0, 4] == math.ceil(math.hypot(1.5, 0.5))
    assert inst.dist[1, 4] == math.ceil(math.hypot(1.5, 3.5))


def test_the_matrix_read_is_read_only_and_shared_with_the_instance(io_data: Path) -> None:
    inst = read_oplib(io_data / "tiny_ceil.oplib")
    assert not inst.dist.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        inst.dist[0, 1] = 0.0


def test_att_and_geo_are_integers(io_data: Path) -> None:
    for name in ("tiny_att.oplib", "tiny_geo.oplib"):
        inst = read_oplib(io_data / name)
        assert np.array_equal(inst.dist, np.round(inst.dist))
        assert np.all(inst.dist[~np.eye(5, dtype=bool)] > 0)
    assert read_oplib(io_data / "tiny_att.oplib").dist[0, 1] == 16


def test_explicit_formats_agree(io_data: Path) -> None:
    m = np.array([[0, 3, 5, 4], [3, 0, 2, 6], [5, 2, 0, 1], [4, 6, 1, 0]], dtype=float)
    for name in ("tiny_full.oplib", "tiny_lower.oplib", "tiny_upper.oplib"):
        inst = read_oplib(io_data / name)
        assert np.array_equal(inst.dist, m), name
        assert inst.node_ids == (1, 2, 3, 4)
        assert inst.rewards.tolist() == [0, 4, 7, 5]


def test_depot_score_counts(io_data: Path) -> None:
    inst = read_oplib(io_data / "tiny_euc.oplib")
    assert inst.route_objective([0, 1, 0]) == 12


@pytest.mark.parametrize(
    "name", ["tiny_euc.oplib", "tiny_geo.oplib", "tiny_att.oplib", "tiny_lower.oplib"]
)
def test_round_trip(tmp_path: Path, io_data: Path, name: str) -> None:
    inst = read_oplib(io_data / name)
    write_oplib(inst, tmp_path / name)
    back = read_instance(tmp_path / name)
    assert np.array_equal(back.dist, inst.dist)
    assert np.array_equal(back.rewards, inst.rewards)
    assert back.node_ids == inst.node_ids and back.start == inst.start
    assert back.budget == inst.budget


def test_writer_falls_back_to_an_explicit_matrix(tmp_path: Path) -> None:
    d = np.array([[0, 2, 7], [2, 0, 4], [7, 4, 0]])
    inst = OPInstance.from_matrix(d, [1, 2, 3], start=1, budget=9, coords=[[0, 0], [1, 0], [0, 1]])
    write_oplib(inst, tmp_path / "m.oplib")
    text = (tmp_path / "m.oplib").read_text()
    assert "FULL_MATRIX" in text and "DISPLAY_DATA_SECTION" in text
    back = read_oplib(tmp_path / "m.oplib")
    assert np.array_equal(back.dist, d) and back.start == 1
    assert back.coords is not None and back.coords.tolist() == [[0, 0], [1, 0], [0, 1]]


def test_writer_refuses_open_paths_real_distances_and_overwrites(
    tmp_path: Path, line_path: OPInstance, square_tour: OPInstance, io_data: Path
) -> None:
    with pytest.raises(InvalidInstanceError, match="closed tours"):
        write_oplib(line_path, tmp_path / "a.oplib")
    with pytest.raises(InvalidInstanceError, match="integer"):
        write_oplib(square_tour, tmp_path / "b.oplib")
    inst = read_oplib(io_data / "tiny_euc.oplib")
    write_oplib(inst, tmp_path / "c.oplib")
    with pytest.raises(OutputExistsError):
        write_oplib(inst, tmp_path / "c.oplib")


def test_reads_an_ea4op_solution(tmp_path: Path) -> None:
    p = tmp_path / "x.sol"
    p.write_text(
        "NAME : x\nTYPE : OP\nROUTE_SCORE : 12\nNODE_SEQUENCE_SECTION\n1\n3\n2\n-1\n"
        "DEPOT_SECTION\n1\n-1\nEOF\n"
    )
    sol = read_oplib_solution(p)
    assert sol["route_ids"] == [1, 3, 2, 1]
    assert sol["header"]["ROUTE_SCORE"] == "12"


def test_explicit_matrix_coordinates_follow_the_node_ids(tmp_path: Path) -> None:
    p = tmp_path / "x.oplib"
    p.write_text(
        "NAME : x\nDIMENSION : 3\nCOST_LIMIT : 9\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
        "EDGE_WEIGHT_FORMAT : UPPER_ROW\nEDGE_WEIGHT_SECTION\n2 7\n4\n"
        "DISPLAY_DATA_SECTION\n3 0 1\n1 0 0\n2 1 0\n"
        "NODE_SCORE_SECTION\n1 0\n2 1\n3 2\nDEPOT_SECTION\n1\n-1\nEOF\n"
    )
    inst = read_oplib(p)
    assert inst.node_ids == (1, 2, 3)
    assert inst.coords is not None and inst.coords.tolist() == [[0, 0], [1, 0], [0, 1]]
    assert inst.dist.tolist() == [[0, 2, 7], [2, 0, 4], [7, 4, 0]]
