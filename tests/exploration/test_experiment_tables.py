"""Experiment tables and the explored-voxel counter (no mission needed)."""

import numpy as np

from eace_opt.exploration.experiment import format_cell, markdown_table, table3_rows
from eace_opt.exploration.mission import ExploredCounter
from eace_opt.plotting.exploration import topview_image


def _runs():
    rows = []
    for seed in range(3):
        rows.append(
            dict(
                env=1,
                method="ours",
                seed=seed,
                t_exp80_min=5.0 + seed,
                t_exp95_min=10.0 + seed,
                t_comp95_s=2.0,
                n_tours=8,
                exp_at_30_pct=96.0,
            )
        )
        rows.append(
            dict(
                env=1,
                method="uav-only",
                seed=seed,
                t_exp80_min=9.0,
                t_exp95_min=None if seed else 29.0,
                t_comp95_s=None,
                n_tours=20,
                exp_at_30_pct=90.0 + seed,
            )
        )
    return rows


def test_format_cell():
    assert format_cell([1.0, 3.0]) == "2.00 ± 1.41"
    assert format_cell([None, None]) == "—"
    assert format_cell([2.0, None]) == "2.00 ± 0.00 (1/2)"


def test_table3_marks_missed_target():
    rows = table3_rows(_runs(), [1], ["ours", "uav-only"])
    head, body = rows[0], rows[1]
    cell = dict(zip(head, body, strict=True))
    assert cell["ours t_exp^95% (min)"] == "11.00 ± 1.00"
    assert cell["ours Exp@30 (%)"] == "—"
    assert cell["uav-only t_exp^95% (min)"] == "29.00 ± 0.00 (1/3)"
    assert cell["uav-only Exp@30 (%)"] == "91.5 ± 0.7 (2/3)"
    md = markdown_table(rows)
    assert md.count("\n") == 3 and md.startswith("| Env |")


def test_explored_counter_counts_only_new_explorable_voxels():
    explorable = np.zeros((4, 4, 2), dtype=bool)
    explorable[:2] = True
    grid = np.zeros((4, 4, 2), dtype=np.int8)
    grid[0, 0, 0] = 1
    c = ExploredCounter(explorable, grid)
    assert c.total == 16 and c.count == 1
    grid[0, 1, 0] = 2
    grid[3, 3, 1] = 1  # not explorable
    flat = np.ravel_multi_index(([0, 3, 0], [1, 3, 0], [0, 1, 0]), grid.shape)
    assert c.update(grid, np.array(list(flat) + list(flat))) == 1
    assert c.fraction == 2 / 16


def test_topview_image_ignores_floor_layer():
    grid = np.zeros((3, 3, 3), dtype=np.int8)
    grid[:, :, 0] = 2  # floor
    grid[0, 0, 1] = 1
    grid[1, 1, 2] = 2
    img = topview_image(grid)
    assert img[0, 0] == 1 and img[1, 1] == 2 and img[2, 2] == 0
