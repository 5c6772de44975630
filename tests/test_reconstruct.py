"""Path reconstruction (section 2.4) on hand-made prediction maps."""

from __future__ import annotations

import numpy as np
import pytest
from oracle import is_legal_path

from repro.core.astar import astar
from repro.core.grid import path_map, random_map, sample_pair
from repro.core.reconstruct import (
    reconstruct_path,
    reconstruct_paths,
    remove_loops,
    remove_zigzags,
    validate_path,
)


def test_perfect_path_map_returns_that_path():
    rng = np.random.default_rng(0)
    checked = 0
    while checked < 100:
        grid = random_map(12, rng)
        pair = sample_pair(grid, rng, 5)
        path = pair and astar(grid, *pair)
        if not path:
            continue
        prediction = path_map(grid.shape, path).astype(float)
        assert reconstruct_path(prediction, grid, *pair) == path
        checked += 1


def test_empty_prediction_returns_none():
    grid = np.zeros((8, 8), np.uint8)
    assert reconstruct_path(np.zeros((8, 8)), grid, (0, 0), (7, 7)) is None


def test_walks_meet_in_the_middle():
    grid = np.zeros((1, 9), np.uint8)
    prediction = np.ones((1, 9))
    path = reconstruct_path(prediction, grid, (0, 0), (0, 8))
    assert path == [(0, c) for c in range(9)]


def test_broken_prediction_joins_where_the_backward_walk_reaches():
    grid = np.zeros((3, 7), np.uint8)
    prediction = np.zeros((3, 7))
    prediction[0, 1] = 0.9  # the forward walk dies after one step
    prediction[1, 2:6] = 0.8  # the backward walk carries the rest
    path = reconstruct_path(prediction, grid, (0, 0), (1, 6))
    assert path == [(0, 0), (0, 1), (1, 2), (1, 3), (1, 4), (1, 5), (1, 6)]


def test_high_value_on_an_obstacle_is_never_stepped_on():
    grid = np.zeros((3, 5), np.uint8)
    grid[1, 1:4] = 1
    prediction = np.full((3, 5), 0.1)
    prediction[1, 1:4] = 1.0  # the network "wants" to go through the wall
    prediction[0, 1:4] = 0.5  # the way over the top; its corners (0,0), (0,4) score lower
    path = reconstruct_path(prediction, grid, (1, 0), (1, 4))
    assert path is not None and all(grid[c] == 0 for c in path)
    assert path == [(1, 0), (0, 1), (0, 2), (0, 3), (1, 4)]


def test_squeeze_between_diagonal_obstacles_is_never_taken():
    grid = np.array([[0, 1], [1, 0]], np.uint8)
    assert reconstruct_path(np.ones((2, 2)), grid, (0, 0), (1, 1)) is None


def test_random_noise_never_yields_an_invalid_path():
    rng = np.random.default_rng(1)
    found = 0
    for _ in range(300):
        grid = random_map(10, rng, p_obstacle=0.4)
        pair = sample_pair(grid, rng, 3)
        if pair is None:
            continue
        for cleanup in (False, True):
            path = reconstruct_path(rng.normal(0.3, 0.4, grid.shape), grid, *pair, cleanup=cleanup)
            if path is not None:
                assert is_legal_path(grid, path, *pair)
                found += 1
    assert found > 0


def test_validation_rejects_each_kind_of_bad_path():
    grid = np.array([[0, 0, 0], [0, 1, 0], [1, 0, 0]], np.uint8)
    assert validate_path(grid, [(0, 0), (0, 1), (0, 2)], (0, 0), (0, 2))
    assert not validate_path(grid, [(0, 0), (0, 1)], (0, 0), (0, 2))  # wrong end
    assert not validate_path(grid, [(0, 0), (0, 2)], (0, 0), (0, 2))  # a jump
    assert not validate_path(grid, [(0, 0), (1, 1), (2, 2)], (0, 0), (2, 2))  # through an obstacle
    squeeze = np.array([[0, 1], [1, 0]], np.uint8)
    assert not validate_path(squeeze, [(0, 0), (1, 1)], (0, 0), (1, 1))


def test_several_starts_get_one_path_each():
    grid = np.zeros((5, 5), np.uint8)
    prediction = np.zeros((5, 5))
    prediction[0, :] = prediction[:, 0] = 1.0  # an L from (0,4) over (0,0) down to (4,0)
    paths = reconstruct_paths(prediction, grid, [(0, 4), (4, 0), (4, 4)], (0, 0))
    assert paths[0] == [(0, 4), (0, 3), (0, 2), (0, 1), (0, 0)]
    assert paths[1] == [(4, 0), (3, 0), (2, 0), (1, 0), (0, 0)]
    assert paths[2] is None


def test_cleanup_removes_loops_and_zigzags():
    assert remove_loops([(0, 0), (0, 1), (1, 1), (0, 1), (0, 2)]) == [(0, 0), (0, 1), (0, 2)]
    grid = np.zeros((3, 3), np.uint8)
    assert remove_zigzags([(0, 0), (0, 1), (1, 1), (2, 2)], grid) == [(0, 0), (1, 1), (2, 2)]


@pytest.mark.parametrize("shape", [(6, 6), (6, 6, 1)])
def test_prediction_may_carry_a_channel_axis(shape):
    grid = np.zeros((6, 6), np.uint8)
    prediction = np.zeros(shape)
    for i in range(6):
        prediction[i, i] = 1
    assert reconstruct_path(prediction, grid, (0, 0), (5, 5)) == [(i, i) for i in range(6)]


def test_repredict_bridges_a_gap_with_a_new_prediction_between_the_stuck_ends():
    grid = np.zeros((3, 12), np.uint8)
    broken = np.zeros((3, 12))
    broken[1, :4] = broken[1, 8:] = 1.0  # the middle of the corridor is missing
    calls = []

    def predictor(x):  # the batch convention: (1, n, m, 3) in, (1, n, m) out
        calls.append((tuple(np.argwhere(x[0, ..., 1])[0]), tuple(np.argwhere(x[0, ..., 2])[0])))
        full = np.zeros((1, 3, 12))
        full[0, 1, :] = 1.0
        return full

    assert reconstruct_path(broken, grid, (1, 0), (1, 11)) is None
    path = reconstruct_path(broken, grid, (1, 0), (1, 11), repredict=1, predictor=predictor)
    assert path == [(1, c) for c in range(12)]
    assert calls == [((1, 3), (1, 8))]  # the new start and goal are the two stuck ends
    with pytest.raises(ValueError, match="predictor"):
        reconstruct_path(broken, grid, (1, 0), (1, 11), repredict=1)


def test_repredict_gives_up_after_its_rounds():
    grid = np.zeros((1, 10), np.uint8)
    broken = np.zeros((1, 10))
    path = reconstruct_path(
        broken, grid, (0, 0), (0, 9), repredict=3, predictor=lambda x: np.zeros((1, 1, 10))
    )
    assert path is None


def test_repredict_splice_cuts_the_dead_end_it_backs_out_of():
    grid = np.zeros((3, 12), np.uint8)
    broken = np.zeros((3, 12))
    broken[1, :4] = broken[1, 8:] = 1.0
    broken[0, 4] = 0.9  # the forward walk sticks in (0, 4) after (1, 3)

    def predictor(x):
        bridge = np.zeros((1, 3, 12))
        bridge[0, 1, 3:9] = 1.0
        bridge[0, 1, 3] = 2.0  # the new walk leaves (0, 4) back through (1, 3)
        return bridge

    path = reconstruct_path(broken, grid, (1, 0), (1, 11), repredict=1, predictor=predictor)
    assert path == [(1, c) for c in range(12)]  # not ... (1, 3), (0, 4), (1, 3) ...
