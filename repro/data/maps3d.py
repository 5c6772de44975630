"""3D samples as the authors' release draws them (``train_path_planning_conv_3d.py``; the
paper's section 4 only says the method extends to 3D).

On each (row, col) a column of obstacle cells stands on the floor with probability 0.5, its
height uniform in 1..n (the release's ``x[k, 0:h, i, j] = 1``). Start and goal are free cells at
least n/2 apart (Euclidean), the goal reachable from the start; the target is the 3D A* path
(``repro.core.astar``). Sample i depends on ``default_rng([seed, i])`` alone, as in 2D.
"""

from __future__ import annotations

import numpy as np

from repro.config import OURS, PAPER
from repro.core.astar import astar
from repro.data.grids import sample_pair


def column_map(n: int, rng: np.random.Generator, p_column: float = PAPER.column_probability_3d) -> np.ndarray:
    """An (n, n, n) map of columns standing on the floor z = 0."""
    standing = rng.random((n, n)) < p_column
    heights = rng.integers(1, n + 1, size=(n, n)) * standing
    z = np.arange(n)[:, None, None]
    return (z < heights[None]).astype(np.uint8)


def make_sample3(size: int, rng: np.random.Generator, tie_break: str = PAPER.tie_break):
    """One 3D single-path sample: map, [start], goal, [A* path]."""
    while True:
        grid = column_map(size, rng)
        for _ in range(OURS.pair_attempts):
            pair = sample_pair(grid, rng, size * PAPER.min_start_goal_fraction_3d)  # any dims
            if pair is None:
                continue
            path = astar(grid, *pair, tie_break=tie_break)
            if path is not None:
                return grid, [pair[0]], pair[1], [path]
