"""Loops, second corridors and the matched generator (repro.data.corridors, issue 47)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracle import dijkstra_costs

from repro.config import OURS
from repro.data import corridors, dataset, released
from repro.data.authors import figure_set
from repro.data.grids import random_map
from repro.files import InputError


def _map(text: str) -> np.ndarray:
    return np.array([[c == "#" for c in row] for row in text.split()], np.uint8)


@pytest.mark.parametrize(
    ("text", "loops"),
    [
        ("... ... ...", 4),  # a free 3x3: four unit squares
        ("... .#. ...", 1),  # a ring round one obstacle
        ("..... .....", 4),
        ("..#.. ..#..", 2),  # two free 2x2 squares apart: two loops, two components
        (".#. ### .#.", 0),  # four single free cells
    ],
)
def test_cycle_rank_counts_the_independent_loops_of_the_free_cells(text, loops):
    assert corridors.cycle_rank(_map(text)) == loops


def test_a_full_free_map_has_one_loop_per_unit_square():
    assert corridors.cycle_rank(np.zeros((10, 7), np.uint8)) == 9 * 6


def test_the_second_corridor_goes_round_the_only_shortest_path():
    grid = _map("..... .###. .###. .....")
    # the top row (4 steps) is the only shortest path; the other way round: 6 steps and 2 diagonals
    assert corridors.second_corridor(grid, (0, 0), (0, 4)) == pytest.approx((6 + 2 * math.sqrt(2)) / 4)
    assert not corridors.near_tie(grid, (0, 0), (0, 4))


def test_two_equally_short_corridors_are_one_tie_not_a_near_tie():
    grid = _map("..... .###. .....")
    assert corridors.second_corridor(grid, (1, 0), (1, 4)) == math.inf


def test_an_unreachable_goal_has_no_corridor_to_measure():
    with pytest.raises(InputError, match="cannot be reached"):
        corridors.second_corridor(_map("..#.. ..#.."), (0, 0), (0, 4))


def test_the_second_corridor_matches_an_independent_dijkstra_on_random_maps():
    rng = np.random.default_rng(47)
    checked = 0
    for _ in range(80):
        grid = random_map(9, rng, p_obstacle=float(rng.uniform(0.1, 0.35)))
        free = np.argwhere(grid == 0)
        start, goal = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2, replace=False))
        from_start, to_goal = dijkstra_costs(grid, start), dijkstra_costs(grid, goal)
        if not np.isfinite(from_start[goal]):
            continue
        on_best = np.isfinite(from_start) & np.isclose(from_start + to_goal, from_start[goal], atol=1e-9)
        blocked = grid | on_best
        blocked[start] = blocked[goal] = 0
        expected = dijkstra_costs(blocked, start)[goal] / from_start[goal]
        assert corridors.second_corridor(grid, start, goal) == pytest.approx(expected)
        checked += 1
    assert checked > 40


def test_the_fitted_weights_turn_the_drawn_shares_into_the_target_shares():
    rng = np.random.default_rng(3)
    classes = len(corridors.RANK_EDGES) + 1
    drawn = np.column_stack([rng.integers(0, classes, 5000), rng.random(5000) < 0.3])
    target = np.column_stack([rng.integers(1, classes, 800), rng.random(800) < 0.1])
    table = corridors.fit(target, drawn)
    kept = corridors.shares(drawn) * np.array(table["weights"])
    assert np.allclose(kept / kept.sum(), corridors.shares(target), atol=1e-5)
    assert max(map(max, table["weights"])) == 1.0 and table["acceptance"] == pytest.approx(kept.sum())


def test_the_shipped_weights_are_fitted_on_the_authors_10x10_maps():
    figures, _ = figure_set()
    table = released.fitted("corridors")
    target = corridors.features(figures.maps, figures.starts[:, 0], figures.goals)
    assert np.allclose(table["target_shares"], corridors.shares(target), atol=1e-6)
    assert table["near_tie_ratio"] == OURS.near_tie_ratio and table["rank_edges"] == list(
        corridors.RANK_EDGES
    )


def _with_weights(monkeypatch, weights):
    table = dict(released.fitted("corridors"), weights=weights)
    monkeypatch.setitem(released._TABLES, "corridors", table)


def test_the_matched_generator_keeps_only_what_its_weights_keep(monkeypatch):
    classes = len(corridors.RANK_EDGES) + 1
    _with_weights(monkeypatch, [[1.0, 0.0]] * classes)  # every near tie refused
    data = dataset.build(10, 40, seed=5, generator="matched", workers=1)
    assert not any(corridors.near_tie(g, s, t) for g, s, t in zip(data.maps, data.starts[:, 0], data.goals))


def test_the_matched_generator_keeping_everything_draws_the_released_samples(monkeypatch):
    _with_weights(monkeypatch, [[1.0, 1.0]] * (len(corridors.RANK_EDGES) + 1))
    matched = dataset.build(10, 12, seed=5, generator="matched", workers=1)
    ours = dataset.build(10, 12, seed=5, generator="released", workers=1)
    assert np.array_equal(matched.maps, ours.maps) and np.array_equal(matched.goals, ours.goals)


def test_matched_sets_share_the_released_seeds():
    assert dataset.default_seed(10, generator="matched") == dataset.default_seed(10, generator="released")
