"""The shared cut-loop engine: its safe bound and its stall rule, on hand-computed values."""

from __future__ import annotations

import math

import pytest

from eace_opt.solvers.cutengine import StallRule, integer_valued, safe_bound, time_limit_from


def test_safe_bound_raises_then_floors_integer_objectives() -> None:
    assert safe_bound(10.0, integer=False) == pytest.approx(10.0 + 1e-6 + 1e-9, abs=0, rel=1e-15)
    assert safe_bound(0.5, integer=False, rel=1e-6, pad=0.0) == pytest.approx(0.5 + 1e-6)
    assert safe_bound(41.9999999, integer=True) == 42.0
    assert safe_bound(42.7, integer=True) == 42.0
    assert safe_bound(42.0, integer=True, rel=1e-6, pad=0.0) == 42.0


def test_integer_valued() -> None:
    assert integer_valued([1.0, 3.0, 0.0])
    assert not integer_valued([1.0, 2.5])


def test_stall_rule_counts_consecutive_small_improvements() -> None:
    rule = StallRule(3)
    assert not rule.stalled(100.0)  # first round: improvement from +inf
    assert not rule.stalled(99.99999)  # small, count 1
    assert not rule.stalled(99.99998)  # small, count 2
    assert not rule.stalled(90.0)  # large: count back to 0
    assert not rule.stalled(90.0)
    assert not rule.stalled(90.0)
    assert rule.stalled(90.0)  # third small one in a row


def test_time_limit_from() -> None:
    assert time_limit_from(math.inf) is None
    assert time_limit_from(-1.0) == 1e-3
    assert time_limit_from(2.5) == 2.5
