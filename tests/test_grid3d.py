"""3D grids, A* and the walk (issue 56): hand-checked moves, scipy's Dijkstra as the oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from repro.core.astar import astar, astar_search, reachable
from repro.core.grid import (
    MOVES,
    Grid,
    check_grid,
    check_point,
    encode,
    encode_batch,
    octile,
    path_length,
)
from repro.core.reconstruct import reconstruct_path, validate_path, walk
from repro.data.maps3d import column_map
from repro.files import InputError
from tests.oracle import authors_path3, dijkstra_costs3, free_ends, is_legal_path, walk_oracle


def test_a_cell_has_26_moves_of_three_lengths_on_an_empty_map():
    steps = Grid(np.zeros((3, 3, 3), np.uint8)).neighbours((1, 1, 1))
    assert len(MOVES[3]) == len(steps) == 26
    assert sorted(kind for _, kind in steps).count(1) == 6
    assert sorted(kind for _, kind in steps).count(2) == 12
    assert sorted(kind for _, kind in steps).count(3) == 8


def test_an_edge_diagonal_is_refused_only_between_two_obstacles_as_in_2d():
    grid = np.zeros((1, 2, 2), np.uint8)
    assert Grid(grid).allowed((0, 0, 0), (0, 1, 1))
    grid[0, 0, 1] = 1
    assert Grid(grid).allowed((0, 0, 0), (0, 1, 1))  # one side free: section 2.2 allows it
    grid[0, 1, 0] = 1
    assert not Grid(grid).allowed((0, 0, 0), (0, 1, 1))


def test_the_3d_rule_in_one_plane_is_the_paper_rule():
    rng = np.random.default_rng(3)
    for _ in range(20):
        plane = (rng.random((6, 6)) < 0.4).astype(np.uint8)
        if plane[2, 2]:
            continue
        # section 2.2's rule as the independent checker states it, step by step
        flat = {
            (r, c)
            for r in range(1, 4)
            for c in range(1, 4)
            if (r, c) != (2, 2) and is_legal_path(plane, [(2, 2), (r, c)], (2, 2), (r, c))
        }
        in_plane = {cell[1:] for cell, _ in Grid(plane[None]).neighbours((0, 2, 2))}
        assert in_plane == flat


def test_a_cube_diagonal_needs_one_free_axis_by_axis_route():
    grid = np.zeros((2, 2, 2), np.uint8)
    grid[1, 0, 0] = grid[0, 1, 0] = grid[0, 0, 1] = 1  # every first step blocked
    assert not Grid(grid).allowed((0, 0, 0), (1, 1, 1))
    grid[0, 0, 1] = 0  # col first, then row or z: (0,0,1) then (0,1,1) or (1,0,1), both free
    assert Grid(grid).allowed((0, 0, 0), (1, 1, 1))
    grid[0, 1, 1] = grid[1, 0, 1] = 1  # the col-first routes closed again at their second cell
    assert not Grid(grid).allowed((0, 0, 0), (1, 1, 1))


@pytest.mark.parametrize("tie_break", ["ours", "authors"])
def test_3d_astar_lengths_match_scipy_dijkstra_on_random_column_maps(tie_break):
    rng = np.random.default_rng(11)
    for _ in range(6):
        grid = column_map(6, rng)
        free = [tuple(int(v) for v in c) for c in np.argwhere(grid == 0)]
        start = free[0]
        costs = dijkstra_costs3(grid, start)  # its own neighbour rule, not the package's
        for goal in free[-5:]:
            result = astar_search(grid, start, goal, tie_break=tie_break)
            if math.isinf(costs[goal]):
                assert result.path is None
            else:
                assert result.cost == pytest.approx(costs[goal], abs=1e-9)
                assert validate_path(grid, result.path, start, goal)
                assert path_length(result.path) == pytest.approx(costs[goal], abs=1e-9)


def test_3d_astar_on_an_empty_cube_runs_the_main_diagonal():
    grid = np.zeros((4, 4, 4), np.uint8)
    path = astar(grid, (0, 0, 0), (3, 3, 3), tie_break="authors")
    assert path == [(0, 0, 0), (1, 1, 1), (2, 2, 2), (3, 3, 3)]
    assert octile((0, 0, 0), (3, 2, 0)) == pytest.approx(2 * math.sqrt(2) + 1)


def test_the_authors_tie_break_takes_the_smaller_z_row_col_first():
    grid = np.zeros((3, 3, 3), np.uint8)
    # (0,0,0) to (0,0,2) straight; to (2,0,0) through a wall on z=1 except two holes
    grid[1] = 1
    grid[1, 0, 2] = grid[1, 2, 0] = 0
    path = astar(grid, (0, 0, 0), (2, 0, 0), tie_break="authors")
    assert path is not None and validate_path(grid, path, (0, 0, 0), (2, 0, 0))
    # both holes give the same length; the smaller (row, col) hole (0, 2) comes first in row order
    assert (1, 0, 2) in path


def test_the_authors_3d_tie_break_draws_the_path_its_rule_states_where_ours_does_not():
    rng = np.random.default_rng(5)
    differ = 0
    for _ in range(8):
        grid = column_map(5, rng)
        start, goal = free_ends(grid)
        expected = authors_path3(grid, start, goal)
        assert astar(grid, start, goal, tie_break="authors") == expected
        differ += astar(grid, start, goal, tie_break="ours") != expected
    assert differ > 0  # the rule is pinned: with ours forced in, the first assertion fails


def test_reachable3_stops_at_a_sealed_floor():
    grid = np.zeros((3, 3, 3), np.uint8)
    grid[1] = 1
    assert len(reachable(grid, (0, 0, 0))) == 9
    assert astar(grid, (0, 0, 0), (2, 2, 2), tie_break="authors") is None


def test_column_maps_stand_on_the_floor():
    grid = column_map(10, np.random.default_rng(0))
    assert grid.shape == (10, 10, 10)
    heights = grid.sum(axis=0)
    for z in range(10):  # a column is solid from the floor to its height
        assert (grid[z] == (heights > z)).all()
    assert 0.3 < (heights > 0).mean() < 0.7


def test_bad_3d_input_is_refused_in_one_line():
    with pytest.raises(InputError, match="shape"):
        check_grid(np.zeros((3, 3), np.uint8), dims=3)
    grid = np.zeros((3, 3, 3), np.uint8)
    grid[0, 0, 0] = 1
    with pytest.raises(InputError, match="on an obstacle"):
        check_point(grid, (0, 0, 0), "start")
    with pytest.raises(InputError, match="outside"):
        check_point(grid, (3, 0, 0), "goal")
    with pytest.raises(InputError, match="triple"):
        check_point(grid, (1, 1), "goal")


def test_encode_and_decode_agree_in_3d():
    grid = column_map(5, np.random.default_rng(2))
    free = [tuple(int(v) for v in c) for c in np.argwhere(grid == 0)]
    x = encode(grid, [free[0]], free[-1])
    assert x.shape == (5, 5, 5, 3)
    assert tuple(np.argwhere(x[..., 1])[0]) == free[0] and tuple(np.argwhere(x[..., 2])[0]) == free[-1]
    batch = encode_batch(grid[None], np.array([[free[0]]]), np.array([free[-1]]))
    assert np.array_equal(batch[0], x)


def test_the_walk_follows_a_perfect_3d_prediction_to_the_optimum():
    rng = np.random.default_rng(5)
    for _ in range(10):
        grid = column_map(8, rng)
        start, goal = free_ends(grid)
        best = astar(grid, start, goal, tie_break="authors")
        if best is None:
            continue
        prediction = np.zeros(grid.shape)
        for cell in best:
            prediction[cell] = 1.0
        path = reconstruct_path(prediction, grid, start, goal)
        assert path is not None and path_length(path) == pytest.approx(path_length(best))


def test_the_3d_walk_reports_a_blank_prediction_as_not_found():
    grid = np.zeros((4, 4, 4), np.uint8)
    path, forward, backward = walk(np.zeros(grid.shape), grid, (0, 0, 0), (3, 3, 3))
    assert path is None and forward == [(0, 0, 0)] and backward == [(3, 3, 3)]
    assert reconstruct_path(np.zeros(grid.shape), grid, (0, 0, 0), (3, 3, 3)) is None


@pytest.mark.parametrize("cleanup", [False, True])
def test_the_3d_walk_is_the_walk_the_tests_write_from_section_2_4(cleanup):
    """The package's walk against the tests' own (tests.oracle.walk_oracle) on random outputs:
    every step, tie, join and clean-up the same."""
    rng = np.random.default_rng(9)
    found = 0
    for _ in range(40):
        grid = column_map(6, rng)
        start, goal = free_ends(grid)
        output = np.round(rng.random(grid.shape), 1)  # rounded: ties between neighbours happen
        expected = walk_oracle(output, grid, start, goal, cleanup=cleanup)
        assert reconstruct_path(output, grid, start, goal, cleanup=cleanup) == expected
        found += expected is not None
    assert found >= 10
