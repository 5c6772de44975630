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

    Windows are repaired in row-major order, the first forbidden one each time; freeing a cell
    can create a new forbidden window next to it, so after every repair the first is found
    again. Each repair frees one of the window's two obstacle cells, chosen by ``rng``. Only
    the four windows round the freed cell can change, so they alone are looked at again, and
    the search for the first goes on from the last one (an earlier window turns forbidden only
    round the freed cell): the same repairs as a rescan of the whole map each time, at the
    cost of one scan.
    """
    grid = grid.copy()
    if min(grid.shape) < 2:
        return grid
    mask = forbidden_windows(grid)
    width = mask.shape[1]
    flat = mask.reshape(-1)
    at = 0
    while True:
        at += int(flat[at:].argmax()) if at < flat.size else 0
        if at >= flat.size or not flat[at]:
            return grid
        r, c = divmod(at, width)
        if grid[r, c]:  # obstacles on the main diagonal
            cells = ((r, c), (r + 1, c + 1))
        else:  # obstacles on the anti-diagonal
            cells = ((r, c + 1), (r + 1, c))
        freed = cells[int(rng.integers(2))]
        grid[freed] = 0
        r0, c0 = max(0, freed[0] - 1), max(0, freed[1] - 1)
        r1, c1 = min(mask.shape[0], freed[0] + 1), min(width, freed[1] + 1)
        mask[r0:r1, c0:c1] = forbidden_windows(grid[r0 : r1 + 1, c0 : c1 + 1])
        earlier = np.flatnonzero(mask[r0:r1, c0:c1])
        for k in earlier.tolist():  # a window round the freed cell before the one repaired
            i, j = divmod(k, c1 - c0)
            at = min(at, (r0 + i) * width + c0 + j)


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
