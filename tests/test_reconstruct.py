"""Path reconstruction (section 2.4) on hand-made prediction maps."""

from __future__ import annotations

import numpy as np
import pytest
from oracle import is_legal_path

from repro.core.astar import astar
from repro.core.grid import path_map
from repro.core.reconstruct import (
    reconstruct_path,
    remove_loops,
    remove_zigzags,
    validate_path,
)
from repro.data.grids import random_map, sample_pair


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


def random_cases(seed: int, count: int = 300):
    """(rng, grid, (start, goal)) on random 10x10 maps with a reachable pair at least 3 apart."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        grid = random_map(10, rng, p_obstacle=0.4)
        pair = sample_pair(grid, rng, 3)
        if pair is not None:
            yield rng, grid, pair


def test_random_noise_never_yields_an_invalid_path():
    found = 0
    for rng, grid, pair in random_cases(1):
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


def test_several_starts_walk_the_same_prediction_each_afresh():
    grid = np.zeros((5, 5), np.uint8)
    prediction = np.zeros((5, 5))
    prediction[0, :] = prediction[:, 0] = 1.0  # an L from (0,4) over (0,0) down to (4,0)
    paths = [reconstruct_path(prediction, grid, s, (0, 0)) for s in [(0, 4), (4, 0), (4, 4)]]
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


def test_join_cleanup_shortens_only_near_the_join():
    from repro.core.reconstruct import cleanup_at_join

    grid = np.zeros((3, 8), np.uint8)
    # zig-zags at (1, 0), far from the join, and at (1, 5), right after it (join at index 6)
    path = [(0, 0), (1, 0), (0, 1), (0, 2), (0, 3), (0, 4), (0, 5), (1, 5), (0, 6)]
    local = cleanup_at_join(path, 6, grid, window=3)
    from repro.core.astar import path_length

    assert local[:4] == path[:4] and len(local) == len(path) - 1  # the far zig-zag (1, 0) stays
    assert path_length(local) < path_length(path)
    assert remove_zigzags(remove_loops(path), grid)[:2] == [(0, 0), (0, 1)]  # the far one goes too


def test_join_position_is_the_last_cell_of_the_forward_walk():
    from repro.core.reconstruct import join_position

    assert join_position([(0, 0), (0, 1), (0, 2), (0, 3)], [(0, 0), (0, 1), (1, 1)]) == 1
    assert join_position([(0, 0), (0, 1)], [(0, 0), (0, 1)]) == 1


def test_join_cleanup_keeps_every_path_valid_and_between_the_walk_and_the_whole_cleanup():
    from repro.core.astar import path_length

    shortened = 0
    for rng, grid, pair in random_cases(4):
        prediction = rng.normal(0.3, 0.4, grid.shape)
        walked = reconstruct_path(prediction, grid, *pair)
        joined = reconstruct_path(prediction, grid, *pair, cleanup="join")
        whole = reconstruct_path(prediction, grid, *pair, cleanup=True)
        assert (walked is None) == (joined is None) == (whole is None)
        if walked is not None:
            assert is_legal_path(grid, joined, *pair)
            assert is_legal_path(grid, whole, *pair) and path_length(joined) <= path_length(walked) + 1e-9
            shortened += path_length(joined) < path_length(walked) - 1e-9
    assert shortened > 0


def test_join_cleanup_refuses_repredict_and_unknown_modes():
    grid = np.zeros((5, 5), np.uint8)
    with pytest.raises(ValueError, match="not with --repredict"):
        reconstruct_path(
            np.ones((5, 5)), grid, (0, 0), (4, 4), cleanup="join", repredict=1, predictor=lambda x: x
        )
    with pytest.raises(ValueError, match="clean-up must be one of none, path, join"):
        reconstruct_path(np.ones((5, 5)), grid, (0, 0), (4, 4), cleanup="zigzag")


def test_join_study_counts_where_each_non_optimal_path_loses_length():
    from repro.data.dataset import Dataset
    from repro.paper.joins import study

    grid = np.zeros((3, 7), np.uint8)
    # The forward walk steps down to (1, 2) and back up to (0, 2) two cells before it meets the
    # backward walk at (1, 3), then the two walks' route dips to row 2: 4 + 4 sqrt 2 against 6.
    prediction = np.array([[3, 2, 2, 1, 1, 0, 0], [0, 0, 3, 2, 3, 2, 2], [3, 2, 2, 2, 2, 3, 1]]) / 3
    starts, goals = np.array([[[0, 0]]]), np.array([[0, 6]])
    data = Dataset(grid[None], starts, goals, np.zeros((1, 1, 3, 7), np.uint8), np.array([[6.0]]), {})
    result = study(data, prediction[None])
    assert result["found"] == 1 and result["non_optimal"] == 1
    assert (result["at_the_join"], result["elsewhere"], result["another_route"]) == (1, 0, 1)
    record = result["maps"][0]
    assert record["excess"] == pytest.approx(4 * 2**0.5 - 2)
    assert record["at_the_join"] == pytest.approx(2**0.5)  # (0,1) (1,2) (0,2) becomes (0,1) (0,2)
    assert result["op"] == {"none": 0.0, "join": 0.0, "whole": 0.0}
