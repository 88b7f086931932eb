"""Coverage trace metrics (Tables II and III)."""

import numpy as np
import pytest

from eace_opt.exploration.metrics import (
    Clocks,
    TracePoint,
    mean_sd,
    read_trace_csv,
    run_metrics,
    trace_on_grid,
    write_trace_csv,
)


def _trace() -> list[TracePoint]:
    # (mission, active, comp, explored)
    rows = [(0, 0, 0, 0.2), (100, 90, 2, 0.5), (400, 360, 5, 0.81), (900, 800, 9, 0.96)]
    return [TracePoint(i, m, a, c, m - a - c, e) for i, (m, a, c, e) in enumerate(rows)]


def test_first_crossings_use_active_time():
    m = run_metrics(_trace(), n_tours=7)
    assert m.t_exp80_min == pytest.approx(6.0)
    assert m.t_exp95_min == pytest.approx(800 / 60)
    assert m.t_comp95_s == pytest.approx(9)
    assert m.n_tours == 7
    assert m.final_explored_pct == pytest.approx(96.0)


def test_cutoff_hides_late_crossings():
    m = run_metrics(_trace(), n_tours=3, cutoff_s=500)
    assert m.t_exp95_min is None and m.t_comp95_s is None
    assert m.t_exp80_min == pytest.approx(6.0)
    assert m.exp_at_30_pct == pytest.approx(81.0)


def test_clocks_sum():
    c = Clocks(active_s=10, charge_s=5, comp_s=1.5)
    assert c.mission_s == pytest.approx(16.5)
    p = TracePoint.at(2, c, 0.4, extra_active_s=3)
    assert p.mission_s == pytest.approx(19.5) and p.active_s == pytest.approx(13)


def test_mean_sd_skips_missing():
    assert mean_sd([1.0, None, 3.0]) == (2.0, pytest.approx(np.sqrt(2)), 2)
    assert mean_sd([None]) == (None, None, 0)
    assert mean_sd([4.0]) == (4.0, 0.0, 1)


def test_grid_carries_last_value(tmp_path):
    tr = _trace()
    g = trace_on_grid(tr, np.array([0, 50, 100, 1000]))
    assert g.tolist() == [0.2, 0.2, 0.5, 0.96]
    write_trace_csv(tr, tmp_path / "t.csv")
    back = read_trace_csv(tmp_path / "t.csv")
    assert [p.explored for p in back] == pytest.approx([p.explored for p in tr])
