"""Random grid worlds of section 2.2: i.i.d. obstacle maps, the forbidden-pattern repair, start/goal draws.

Generation is the data layer's (``repro.core.grid`` holds what a device needs: maps, points, the
movement rule, the encoding). Randomness comes from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import math

import numpy as np

from repro.config import PAPER


def forbidden_windows(grid: np.ndarray) -> np.ndarray:
    """Boolean ``(n-1, m-1)`` mask of 2x2 windows showing either forbidden diagonal pattern."""
    a, b = grid[:-1, :-1], grid[:-1, 1:]
    c, d = grid[1:, :-1], grid[1:, 1:]
    return (a == d) & (b == c) & (a != b)


def repair_forbidden(grid: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Free one obstacle of each forbidden 2x2 window until none remains (section 2.2).

    Windows are repaired in row-major order; freeing a cell can create a new forbidden window
    next to it, so we rescan after every repair. Each repair frees one of the window's two
    obstacle cells, chosen by ``rng``.
    """
    grid = grid.copy()
    while True:
        bad = np.argwhere(forbidden_windows(grid))
        if len(bad) == 0:
            return grid
        r, c = bad[0]
        if grid[r, c]:  # obstacles on the main diagonal
            cells = ((r, c), (r + 1, c + 1))
        else:  # obstacles on the anti-diagonal
            cells = ((r, c + 1), (r + 1, c))
        grid[cells[int(rng.integers(2))]] = 0


def random_map(n: int, rng: np.random.Generator, p_obstacle: float = PAPER.obstacle_probability):
    """An n x n map: each cell an obstacle with probability ``p_obstacle``, then repaired."""
    raw = (rng.random((n, n)) < p_obstacle).astype(np.uint8)
    return repair_forbidden(raw, rng)


def sample_pair(grid: np.ndarray, rng: np.random.Generator, min_distance: float):
    """Draw distinct free start and goal at Euclidean distance >= ``min_distance``, or None."""
    free = np.argwhere(grid == 0)
    if len(free) < 2:
        return None
    i, j = rng.choice(len(free), size=2, replace=False)
    start, goal = tuple(int(v) for v in free[i]), tuple(int(v) for v in free[j])
    if math.dist(start, goal) < min_distance:
        return None
    return start, goal
