"""The street part of ``make bench-scale`` (issue 64): our city blocks and the far tasks."""

from __future__ import annotations

import numpy as np

from repro.bench.street import far_tasks, row
from repro.core.windows import WindowsConfig
from repro.data.city import city_blocks
from tests.oracle import Oracle, dijkstra_costs


def test_city_blocks_have_streets_of_several_widths_and_the_same_seed_draws_the_same_city():
    grid = city_blocks(128, np.random.default_rng(7))
    assert np.array_equal(grid, city_blocks(128, np.random.default_rng(7)))
    assert not np.array_equal(grid, city_blocks(128, np.random.default_rng(8)))
    # a street across the whole map is a run of free rows; several widths among them
    free_rows = np.flatnonzero((grid == 0).all(axis=1) | ((grid == 0).mean(axis=1) > 0.6))
    runs = np.split(free_rows, np.flatnonzero(np.diff(free_rows) > 1) + 1)
    assert len({len(r) for r in runs if len(r)}) >= 2
    assert 0.3 < grid.mean() < 0.8  # blocks and streets both


def test_far_tasks_lie_half_the_map_apart_in_one_region_with_dijkstras_lengths():
    grid = city_blocks(64, np.random.default_rng(3))
    for start, goal, optimum in far_tasks(grid, 5, np.random.default_rng(4)):
        assert max(abs(start[0] - goal[0]), abs(start[1] - goal[1])) >= 32
        assert np.isclose(optimum, dijkstra_costs(grid, start)[goal])


def test_a_street_row_counts_the_graph_once_a_map_and_scores_against_the_optimum():
    grid = city_blocks(64, np.random.default_rng(3))
    tasks = far_tasks(grid, 3, np.random.default_rng(4))
    scored = row(Oracle(), WindowsConfig(), [(grid, tasks)], "test")
    assert scored["tasks"] == 3 and scored["found"] == 100.0 and scored["by_network"] == 100.0
    assert 1.0 <= scored["mean"] <= scored["worst"] < 1.1
    assert scored["build_ms"] is not None and scored["plan_ms"] > 0 and scored["astar_ms"] > 0
