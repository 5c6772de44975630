"""Symmetric views (``repro.core.views``, ``--symmetries``): exact round trips, batching, invariance."""

from __future__ import annotations

import numpy as np
import pytest

from repro.core.astar import astar, path_length
from repro.core.grid import encode
from repro.core.predictor import FunctionPredictor
from repro.core.reconstruct import reconstruct_path
from repro.core.views import Views, turn
from repro.data.grids import random_map
from tests.conftest import ROOT
from tests.oracle import Oracle


def turn_point(point, shape, symmetry: int) -> tuple[int, int]:
    """Where cell ``point`` of a map of ``shape`` lands in view ``symmetry`` (as ``turn`` moves it)."""
    marker = np.zeros(shape, np.uint8)
    marker[tuple(point)] = 1
    row, col = np.argwhere(turn(marker, symmetry))[0]
    return int(row), int(col)


def lopsided(x: np.ndarray) -> np.ndarray:
    """A network that depends on where it looks: each view of a map gives another output."""
    rows, cols = x.shape[1:3]
    ramp = np.arange(rows)[:, None] * 0.01 + np.arange(cols)[None, :] * 0.001
    return (np.cumsum(x[..., 0] + 2 * x[..., 2], axis=2) * 0.1 + ramp).astype(np.float32)


@pytest.mark.parametrize("symmetry", range(8))
def test_a_view_of_a_non_square_map_moves_start_goal_and_output_together_and_turns_back(symmetry):
    grid = (np.random.default_rng(symmetry).random((5, 7)) < 0.3).astype(np.uint8)
    start, goal = (0, 1), (4, 6)
    grid[start] = grid[goal] = 0
    x = encode(grid, [start], goal)
    view = turn(x, symmetry)
    assert view.shape[:2] == ((5, 7) if symmetry in (0, 2, 5, 7) else (7, 5))
    assert tuple(np.argwhere(view[..., 1])[0]) == turn_point(start, grid.shape, symmetry)
    assert tuple(np.argwhere(view[..., 2])[0]) == turn_point(goal, grid.shape, symmetry)
    assert np.array_equal(view[..., 0], turn(grid, symmetry))
    output = np.random.default_rng(1).random((5, 7))
    assert np.array_equal(turn(turn(output, symmetry), symmetry, inverse=True), output)
    batch = np.stack([x, x[::-1]])
    assert np.array_equal(
        turn(turn(batch, symmetry, axes=(1, 2)), symmetry, inverse=True, axes=(1, 2)), batch
    )


@pytest.mark.parametrize("movement", ["paper", "none"])
def test_a_perfect_network_gives_the_same_path_length_in_every_view(movement):
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(12):
        grid = random_map(10, rng, 0.3)
        free = np.argwhere(grid == 0)
        start, goal = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2, replace=False))
        optimum = astar(grid, start, goal, movement=movement)
        if optimum is None:
            continue
        checked += 1
        for s in range(8):
            seen_start, seen_goal = turn_point(start, grid.shape, s), turn_point(goal, grid.shape, s)
            view = turn(grid, s)
            seen = astar(view, seen_start, seen_goal, movement=movement)
            assert path_length(seen) == pytest.approx(path_length(optimum))
            output = turn(Oracle(movement)(turn(encode(grid, [start], goal), s)[None])[0], s, inverse=True)
            walked = reconstruct_path(output, grid, start, goal, movement=movement)
            assert walked is not None and path_length(walked) == pytest.approx(path_length(optimum))
    assert checked >= 6


@pytest.mark.parametrize("count", [4, 8])
def test_the_batch_of_views_equals_the_views_one_by_one(count):
    calls = []

    def spy(x):
        calls.append(x.shape)
        return lopsided(x)

    x = np.random.default_rng(0).random((3, 5, 7, 3)).astype(np.float32)
    together = Views(FunctionPredictor(spy), count)(x)
    by_hand = np.mean(
        [turn(lopsided(turn(x, s, axes=(1, 2))), s, inverse=True, axes=(1, 2)) for s in range(count)], axis=0
    )
    assert np.abs(together - by_hand).max() < 1e-6
    assert not np.allclose(together, lopsided(x))  # the views did change the output
    assert sorted(calls) == sorted({(3 * count // 2, 5, 7, 3), (3 * count // 2, 7, 5, 3)})  # one call a shape


def test_one_view_is_the_network_itself_and_a_bad_count_is_refused():
    x = np.random.default_rng(0).random((2, 6, 6, 3)).astype(np.float32)
    assert np.array_equal(Views(FunctionPredictor(lopsided), 1)(x), lopsided(x))
    with pytest.raises(ValueError, match="^symmetries must be one of 1, 4, 8"):
        Views(FunctionPredictor(lopsided), 2)


def test_the_shipped_files_average_views_alike_batched_or_one_at_a_time():
    from repro.core.runtime import LiteRTPredictor

    resizable = LiteRTPredictor(ROOT / "export" / "fcn_10_float32_resizable.tflite")
    fixed = LiteRTPredictor(ROOT / "export" / "fcn_10_float32.tflite")
    assert resizable.batches and not fixed.batches
    rng = np.random.default_rng(2)
    x = np.stack([encode(random_map(10, rng), [(0, 0)], (9, 9)) for _ in range(3)])
    x[:, 0, 0, 0] = x[:, 9, 9, 0] = 0
    batched, one_by_one = Views(resizable, 8)(x), Views(fixed, 8)(x)
    assert np.abs(batched - one_by_one).max() < 1e-4
    assert np.abs(batched - resizable(x)).max() > 1e-3  # eight views are not the one view


def test_batches_of_several_views_hold_as_many_maps_as_one_view_would():
    from repro.core.predictor import FunctionPredictor
    from repro.paper.evaluate import predict_in_batches

    seen = []

    def network(x):
        seen.append(len(x))
        return x[..., 0]

    x = np.zeros((100, 6, 6, 3), np.float32)
    out = predict_in_batches(Views(FunctionPredictor(network), 8), x, batch=40)
    assert out.shape == (100, 6, 6) and max(seen) <= 40 and sum(seen) == 8 * 100  # 5 maps x 8 views a call


@pytest.mark.parametrize("symmetry", range(8))
def test_a_cell_carried_into_a_turned_view_and_back_is_the_same_cell(symmetry):
    from repro.core.views import cell_maps

    grid = np.arange(12).reshape(3, 4)
    forward, back = cell_maps(grid.shape, symmetry)
    turned = turn(grid, symmetry)
    for cell in np.ndindex(grid.shape):
        assert turned[forward(cell)] == grid[cell] and back(forward(cell)) == cell
