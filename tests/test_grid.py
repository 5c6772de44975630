"""Map generation and encoding (section 2.2)."""

from __future__ import annotations

import math

import numpy as np

from repro.core.grid import encode, encode_batch
from repro.data.grids import forbidden_windows, random_map, repair_forbidden, sample_pair


def test_both_forbidden_patterns_are_detected():
    assert forbidden_windows(np.array([[0, 1], [1, 0]], np.uint8)).all()
    assert forbidden_windows(np.array([[1, 0], [0, 1]], np.uint8)).all()
    for allowed in ([[1, 1], [1, 0]], [[0, 0], [0, 0]], [[1, 1], [0, 0]], [[1, 0], [1, 0]]):
        assert not forbidden_windows(np.array(allowed, np.uint8)).any()


def test_repair_frees_exactly_one_obstacle_of_an_isolated_pattern():
    grid = np.array([[1, 0], [0, 1]], np.uint8)
    fixed = repair_forbidden(grid, np.random.default_rng(0))
    assert fixed.sum() == 1 and (fixed <= grid).all()


def test_repair_only_frees_cells_and_leaves_no_pattern():
    rng = np.random.default_rng(1)
    for _ in range(200):
        raw = (rng.random((12, 12)) < 0.6).astype(np.uint8)
        fixed = repair_forbidden(raw, rng)
        assert not forbidden_windows(fixed).any()
        assert (fixed <= raw).all()


def rescan_repair(grid, rng):
    """Section 2.2's repair as first written: rescan the whole map after every repair."""
    grid = grid.copy()
    while len(bad := np.argwhere(forbidden_windows(grid))):
        r, c = bad[0]
        cells = ((r, c), (r + 1, c + 1)) if grid[r, c] else ((r, c + 1), (r + 1, c))
        grid[cells[int(rng.integers(2))]] = 0
    return grid


def test_repair_makes_the_same_repairs_as_a_rescan_after_each_one():
    """The datasets' bytes depend on it: the same cells freed, the same draws taken."""
    rng = np.random.default_rng(3)
    for _ in range(300):
        shape = tuple(int(v) for v in rng.integers(1, 25, size=2))
        raw = (rng.random(shape) < rng.uniform(0.1, 0.7)).astype(np.uint8)
        seed = int(rng.integers(1 << 30))
        ours, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
        assert np.array_equal(repair_forbidden(raw, ours), rescan_repair(raw, theirs))
        assert ours.integers(1 << 30) == theirs.integers(1 << 30)


def test_random_maps_have_no_forbidden_pattern_and_lower_density():
    rng = np.random.default_rng(2)
    maps = [random_map(15, rng) for _ in range(300)]
    assert not any(forbidden_windows(m).any() for m in maps)
    density = np.mean(maps)
    # i.i.d. 0.6 minus the repairs: measured about 0.51; a bug in either step moves it far.
    assert 0.45 < density < 0.56


def test_same_generator_state_gives_same_map():
    a = random_map(10, np.random.default_rng([7, 3]))
    b = random_map(10, np.random.default_rng([7, 3]))
    assert (a == b).all()


def test_sample_pair_respects_minimum_distance():
    rng = np.random.default_rng(3)
    grid = np.zeros((10, 10), np.uint8)
    pairs = [p for p in (sample_pair(grid, rng, 5.0) for _ in range(500)) if p]
    assert pairs and all(math.dist(s, g) >= 5 and s != g for s, g in pairs)


def test_encoding_channels_are_obstacles_starts_goal():
    grid = np.zeros((4, 5), np.uint8)
    grid[1, 1] = 1
    x = encode(grid, [(0, 0), (3, 4)], (2, 2))
    assert x.dtype == np.float32 and x.shape == (4, 5, 3)
    assert x[1, 1, 0] == 1 and x[..., 0].sum() == 1
    assert x[0, 0, 1] == x[3, 4, 1] == 1 and x[..., 1].sum() == 2
    assert x[2, 2, 2] == 1 and x[..., 2].sum() == 1
    batch = encode_batch(grid[None], np.array([[(0, 0), (3, 4)]]), np.array([(2, 2)]))
    assert (batch[0] == x).all()
