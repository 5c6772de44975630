"""A* (sections 2.2, 2.5): hand-made maps with known lengths, and an independent solver."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracle import dijkstra_costs

from repro.core.astar import astar, astar_search, path_length, shortest_path_cells
from repro.core.grid import Grid
from repro.data.grids import random_map
from tests.oracle import is_legal_path

SQRT2 = math.sqrt(2)


def grid_of(text: str) -> np.ndarray:
    return np.array([[1 if ch == "#" else 0 for ch in line] for line in text.split()], dtype=np.uint8)


def assert_valid(grid, path, start, goal, rule="paper"):
    assert is_legal_path(grid, path, start, goal, corner_cutting=rule)  # the tests' own checker


def test_open_grid_takes_the_diagonal():
    path = astar(np.zeros((5, 5), np.uint8), (0, 0), (4, 4))
    assert path == [(i, i) for i in range(5)]
    assert path_length(path) == pytest.approx(4 * SQRT2)


def test_detour_around_a_wall():
    grid = grid_of(
        """
        .....
        .###.
        .#...
        .#...
        .....
        """
    )
    # Hand count, right way round: (2,2)-(2,3) 1, (2,3)-(1,4) sqrt2, (1,4)-(0,3) sqrt2, then 3
    # steps left to (0,0). The way round the bottom-left, (3,2) (4,1) (3,0) then up, costs the same.
    path = astar(grid, (2, 2), (0, 0))
    assert_valid(grid, path, (2, 2), (0, 0))
    assert path_length(path) == pytest.approx(4 + 2 * SQRT2)


def test_squeeze_between_two_diagonal_obstacles_is_refused():
    grid = grid_of(
        """
        .#
        #.
        """
    )
    assert astar(grid, (0, 0), (1, 1)) is None
    assert astar(grid, (0, 0), (1, 1), movement="none") is None


def test_single_corner_is_cut_under_paper_rule_only():
    grid = grid_of(
        """
        .#.
        ...
        """
    )
    paper = astar(grid, (0, 0), (1, 1))
    assert paper == [(0, 0), (1, 1)]
    strict = astar(grid, (0, 0), (1, 1), movement="none")
    assert path_length(strict) == pytest.approx(2.0)


def test_unreachable_goal_returns_none():
    grid = grid_of(
        """
        ..#..
        ..#..
        ..#..
        """
    )
    result = astar_search(grid, (0, 0), (2, 4))
    assert result.path is None and result.cost == math.inf
    assert result.expanded == 6  # the whole left component


def test_expansions_grow_with_distance():
    grid = np.zeros((12, 12), np.uint8)
    near = astar_search(grid, (0, 0), (0, 2)).expanded
    far = astar_search(grid, (0, 0), (11, 11)).expanded
    assert near < far


@pytest.mark.parametrize(
    "grid, start, goal, message",
    [
        (np.zeros((3, 3)), (3, 0), (0, 0), "outside"),
        (np.zeros((3, 3)), (0, 0), (-1, 0), "outside"),
        (np.array([[1, 0], [0, 0]]), (0, 0), (1, 1), "on an obstacle"),
        (np.array([[0, 0], [0, 1]]), (0, 0), (1, 1), "on an obstacle"),
        (np.zeros(4), (0, 0), (1, 1), "2-D"),
        (np.full((3, 3), 2), (0, 0), (1, 1), "only 0"),
        (np.zeros((3, 3)), "a", (1, 1), "pair"),
    ],
)
def test_bad_input_raises_value_error_naming_the_problem(grid, start, goal, message):
    with pytest.raises(ValueError, match=message):
        astar(grid, start, goal)


def test_unknown_movement_rule_is_refused_everywhere():
    with pytest.raises(ValueError, match="movement rule"):
        astar(np.zeros((3, 3)), (0, 0), (2, 2), movement="sometimes")
    squeeze = np.array([[0, 1], [1, 0]], np.uint8)
    with pytest.raises(ValueError, match="movement rule"):
        Grid(squeeze, "Paper")  # once silently the strict rule
    assert not Grid(squeeze, "paper").allowed((0, 0), (1, 1)) and Grid(squeeze, "any").allowed((0, 0), (1, 1))


def test_ties_between_optimal_paths_follow_the_documented_order():
    # Ten optimal paths lead from (0, 0) to (5, 2); A* expands the lowest f first. South first:
    # f = 1 + sqrt(20) = 5.47 beats south-east's sqrt(2) + sqrt(17) = 5.54; each later tie
    # between a straight and a diagonal step is decided the same way, by f, then by h.
    path = astar(np.zeros((6, 6), np.uint8), (0, 0), (5, 2))
    assert path == [(0, 0), (1, 0), (2, 1), (3, 1), (4, 2), (5, 2)]
    assert path_length(path) == pytest.approx(3 + 2 * SQRT2)


@pytest.mark.parametrize("size", [10, 15, 20])
@pytest.mark.parametrize("rule", ["paper", "none"])
@pytest.mark.parametrize("tie_break", ["ours", "authors"])
def test_cost_equals_scipy_dijkstra_on_random_maps(size, rule, tie_break):
    rng = np.random.default_rng(size)
    checked = 0
    for _ in range(500):
        grid = random_map(size, rng, p_obstacle=float(rng.uniform(0.2, 0.6)))
        free = np.argwhere(grid == 0)
        start, goal = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2, replace=False))
        expected = dijkstra_costs(grid, start, rule)[goal]
        search = astar_search(grid, start, goal, movement=rule, tie_break=tie_break)
        if math.isinf(expected):
            assert search.path is None and math.isinf(search.cost)
            continue
        assert_valid(grid, search.path, start, goal, rule)
        assert path_length(search.path) == pytest.approx(expected, abs=1e-9)
        assert search.cost == pytest.approx(expected, abs=1e-9)
        checked += 1
    assert checked > 250


def test_movingai_arena_optimal_lengths_under_no_corner_cutting(movingai_dir):
    from repro.data.mapio import read_map, read_scenarios

    grid = read_map(movingai_dir / "arena.map")
    scenarios = read_scenarios(movingai_dir / "arena.map.scen").tasks
    assert grid.shape == (49, 49) and len(scenarios) == 130
    for scenario in scenarios:
        path = astar(grid, scenario.start, scenario.goal, movement="none")
        assert_valid(grid, path, scenario.start, scenario.goal, "none")
        assert path_length(path) == pytest.approx(scenario.optimal_length, abs=1e-6)


def test_the_authors_tie_break_expands_by_path_cost_then_row_and_column():
    # Hand count on open ground, (0, 0) to (5, 2): 3 straight and 2 diagonal steps. Each cell's
    # parent is its cheapest-to-reach optimal neighbour, since cells are expanded in order of
    # cost: (5, 2) is entered from (4, 1) (cost 3 + sqrt2) rather than (4, 2) (2 + 2 sqrt2), and
    # (4, 1) from (3, 0) (cost 3) rather than (3, 1) (2 + sqrt2): the straight steps come first.
    path = astar(np.zeros((6, 6), np.uint8), (0, 0), (5, 2), tie_break="authors")
    assert path == [(0, 0), (1, 0), (2, 0), (3, 0), (4, 1), (5, 2)]
    # Between two neighbours of equal cost the smaller (row, col) is expanded first: from (0, 1)
    # to (2, 1) both (1, 0) and (1, 2) lead on with cost sqrt2 + sqrt2, and (1, 0) wins.
    grid = grid_of(
        """
        ...
        .#.
        ...
        """
    )
    assert astar(grid, (0, 1), (2, 1), tie_break="authors") == [(0, 1), (1, 0), (2, 1)]


def test_an_unknown_tie_break_is_refused():
    with pytest.raises(ValueError, match="tie-break must be one of ours, authors"):
        astar(np.zeros((3, 3), np.uint8), (0, 0), (2, 2), tie_break="random")


@pytest.mark.parametrize("rule", ["paper", "none"])
def test_the_cells_on_some_shortest_path_are_those_the_dijkstra_costs_add_up_to(rule):
    rng = np.random.default_rng(7)
    for _ in range(60):
        grid = random_map(12, rng, p_obstacle=float(rng.uniform(0.1, 0.4)))
        free = np.argwhere(grid == 0)
        start, goal = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2, replace=False))
        from_start, to_goal = dijkstra_costs(grid, start, rule), dijkstra_costs(grid, goal, rule)
        expected = np.isfinite(from_start) & np.isclose(from_start + to_goal, from_start[goal], atol=1e-9)
        cells = shortest_path_cells(grid, start, goal, movement=rule)
        assert np.array_equal(cells, expected)
        if np.isfinite(from_start[goal]):
            for tie_break in ("ours", "authors"):  # every shortest path lies on those cells
                assert all(cells[c] for c in astar(grid, start, goal, movement=rule, tie_break=tie_break))
