"""The general-purpose model's data (issue 29): the mixture of repro.data.general."""

from __future__ import annotations

import numpy as np
import pytest

from repro.config import OURS
from repro.data import general
from tests.oracle import dijkstra_costs


def test_the_mixture_in_config_names_every_family_and_placement_and_sums_to_one():
    assert {name for _, name in OURS.general_maps} == set(general.MAPS)
    assert {name for _, name in OURS.general_pairs} == set(general.PAIRS)
    for mixture in (OURS.general_maps, OURS.general_pairs):
        assert sum(share for share, _ in mixture) == pytest.approx(1.0)


def test_far_pairs_sit_at_opposite_corners_or_sides_of_an_empty_map():
    grid = np.zeros((20, 20), np.uint8)
    ends = {((0, 0), (19, 19)), ((0, 19), (19, 0)), ((0, 9), (19, 9)), ((9, 0), (9, 19))}
    seen = {general.PAIRS["far"](grid, np.random.default_rng(i)) for i in range(40)}
    assert seen == ends


def test_window_goals_lie_within_the_margin_of_an_edge():
    grid = np.zeros((20, 20), np.uint8)
    margin = OURS.general_window_margin
    for i in range(30):
        start, goal = general.PAIRS["window"](grid, np.random.default_rng(i))
        assert min(goal[0], goal[1], 19 - goal[0], 19 - goal[1]) < margin and start != goal


def test_a_general_set_has_every_family_and_optimal_targets():
    from repro.data.dataset import build

    data = build(20, 24, OURS.general_seed, generator="general", workers=1)
    assert data.maps.shape == (24, 20, 20) and len({m.mean().round(2) for m in data.maps}) > 10
    for i in range(0, 24, 4):  # the targets are A*'s optima, by an independent Dijkstra
        costs = dijkstra_costs(data.maps[i], tuple(data.starts[i, 0]))
        assert data.lengths[i, 0] == pytest.approx(costs[tuple(data.goals[i])])
