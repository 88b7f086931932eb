"""The seeded instance generator: determinism, the OPLib score generations, budgets, files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from eace_opt.errors import InvalidInstanceError
from eace_opt.generate import generate, generate_roadmap, tour_length
from eace_opt.io import read_instance, write_instance
from eace_opt.validation import validate


def test_same_seed_same_instance() -> None:
    for layout in ("uniform", "clustered"):
        a = generate(15, layout=layout, scores="random", seed=4)
        b = generate(15, layout=layout, scores="random", seed=4)
        c = generate(15, layout=layout, scores="random", seed=5)
        assert np.array_equal(a.dist, b.dist) and np.array_equal(a.rewards, b.rewards)
        assert not np.array_equal(a.dist, c.dist)


def test_score_generations() -> None:
    n = 12
    assert generate(n, scores="gen1").rewards.tolist() == [1.0] * n
    gen2 = generate(n, scores="gen2").rewards
    assert gen2.tolist() == [1 + (7141 * (i - 1) + 73) % 100 for i in range(1, n + 1)]
    inst = generate(n, scores="gen3", distance="EUC_2D")
    d0 = inst.dist[0]
    expected = 1 + np.floor(99 * d0 / d0.max())
    expected[0] = 0
    assert np.array_equal(inst.rewards, expected)
    rnd = generate(200, scores="random").rewards
    assert rnd.min() >= 1 and rnd.max() <= 100 and np.all(rnd == np.round(rnd))


def test_open_instances_have_zero_score_ends() -> None:
    inst = generate(10, closed=False, scores="gen2")
    assert (inst.start, inst.end) == (0, 1) and inst.rewards[0] == inst.rewards[1] == 0


def test_budget_is_a_fraction_of_a_tour() -> None:
    inst = generate(20, budget_fraction=0.4)
    assert inst.budget == round(0.4 * inst.metadata["tour_length"], 2)
    tsp = generate(20, budget_fraction=0.5, distance="EUC_2D")
    assert tsp.budget == np.ceil(0.5 * tsp.metadata["tour_length"])
    assert np.array_equal(tsp.dist, np.round(tsp.dist))


def test_tour_length_on_collinear_points() -> None:
    x = np.array([0.0, 5.0, 1.0, 9.0, 3.0])
    d = np.abs(x[:, None] - x[None, :])
    assert tour_length(d, 0, 0) == 18.0  # out to 9 and back
    assert tour_length(d, 0, 3) == 9.0  # a monotone path


def test_clustered_points_stay_in_the_square() -> None:
    inst = generate(60, layout="clustered", side=50.0, seed=2)
    assert inst.coords.min() >= 0 and inst.coords.max() <= 50


@pytest.mark.parametrize(
    ("kwargs", "path_suffix", "fmt"),
    [
        ({"distance": "EUC_2D"}, ".oplib", "oplib"),
        ({"closed": False}, ".txt", "classic"),
        ({"layout": "clustered", "scores": "gen3"}, ".json", "json"),
    ],
)
def test_generated_instances_write_and_read_back(
    tmp_path: Path, kwargs: dict, path_suffix: str, fmt: str
) -> None:
    inst = generate(18, seed=7, **kwargs)
    p = write_instance(inst, tmp_path / f"g{path_suffix}")
    back = read_instance(p)
    assert back.metadata["format"] in (fmt, "json")
    assert np.allclose(back.dist, inst.dist, rtol=0, atol=1e-12)
    assert np.array_equal(back.rewards, inst.rewards)
    assert (back.start, back.end, back.budget) == (inst.start, inst.end, inst.budget)


def test_roadmap_generator(tmp_path: Path) -> None:
    inst = generate_roadmap(25, seed=3)
    again = generate_roadmap(25, seed=3)
    assert inst.node_ids == again.node_ids and np.array_equal(inst.dist, again.dist)
    assert inst.roadmap is not None and not inst.is_tour
    assert inst.fits(float(inst.dist[inst.start, inst.end]))
    assert validate(inst, [inst.start, inst.end]).ok
    back = read_instance(write_instance(inst, tmp_path / "r.json"))
    assert np.allclose(back.dist, inst.dist) and back.node_ids == inst.node_ids
    assert generate_roadmap(10, closed=True, seed=1).is_tour


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"n": 1}, "n"),
        ({"layout": "ring"}, "layout"),
        ({"scores": "gen4"}, "scores"),
        ({"distance": "GEO"}, "distance"),
        ({"budget_fraction": 0}, "budget_fraction"),
    ],
)
def test_bad_parameters_name_the_field(kwargs: dict, field: str) -> None:
    args = {"n": 10, **kwargs}
    with pytest.raises(InvalidInstanceError) as err:
        generate(args.pop("n"), **args)
    assert err.value.field == field
