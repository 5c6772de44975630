"""Section 2.4's greedy bidirectional walk in 26-neighbourhoods: reading a 3D path off the
network's output (the release's ``predict_path_conv_3d.py`` does the same walk in 3D).

The rules are those of ``repro.core.reconstruct.walk``: obstacles masked, a visited cell set to
0, each walk bounded by the map's cell count, a walk arrives once it is one legal step from the
other walk, a walk is stuck when no neighbour scores above its own zeroed cell. The authors'
loop and zig-zag removal (``cleanup=True``) is the same as in 2D. Every returned path passes
``validate_path3``; one that fails counts as not found. numpy only.
"""

from __future__ import annotations

import numpy as np

from repro.core.grid3d import Point3, move_allowed3, neighbours3, validate_path3
from repro.core.reconstruct import remove_loops, remove_zigzags


def _adjacent(grid, a: Point3, b: Point3) -> bool:
    if a == b:
        return True
    return max(abs(p - q) for p, q in zip(a, b)) == 1 and move_allowed3(grid, a, b)


def _meeting(grid, head: Point3, other: list[Point3]) -> int | None:
    for index, cell in enumerate(other):
        if _adjacent(grid, head, cell):
            return index
    return None


def _step(values, blocked, here: Point3) -> Point3 | None:
    best, best_value = None, 0.0
    for (z, r, c), _ in neighbours3(blocked, here):
        value = values[z][r][c]
        if value > best_value:
            best, best_value = (z, r, c), value
    return best


def walk3d(prediction: np.ndarray, grid: np.ndarray, start: Point3, goal: Point3):
    """The two greedy walks on one 3D prediction: (joined path or None, forward, backward)."""
    masked = np.where(
        grid.astype(bool), -np.inf, np.asarray(prediction, dtype=np.float64).reshape(grid.shape)
    )
    values, blocked = masked.tolist(), grid.tolist()
    forward, backward = [tuple(start)], [tuple(goal)]
    for z, r, c in (forward[0], backward[0]):
        values[z][r][c] = 0.0
    meet = _meeting(grid, forward[0], backward)
    if meet is not None:
        return forward + backward[meet::-1], forward, backward
    stuck = [False, False]
    for _ in range(grid.size):
        for side, (path, other) in enumerate(((forward, backward), (backward, forward))):
            if stuck[side]:
                continue
            nxt = _step(values, blocked, path[-1])
            if nxt is None:
                stuck[side] = True
                continue
            values[nxt[0]][nxt[1]][nxt[2]] = 0.0
            path.append(nxt)
            meet = _meeting(grid, nxt, other)
            if meet is not None:
                if side == 0:
                    return forward + backward[meet::-1], forward, backward
                return forward[: meet + 1] + backward[::-1], forward, backward
        if all(stuck):
            break
    return None, forward, backward


def reconstruct_path3(prediction, grid, start, goal, *, cleanup: bool = False) -> list[Point3] | None:
    """A valid 3D path from ``start`` to ``goal`` read off ``prediction``, or None (not found)."""
    grid = np.asarray(grid, dtype=np.uint8)
    start, goal = tuple(int(v) for v in start), tuple(int(v) for v in goal)
    path = walk3d(prediction, grid, start, goal)[0]
    if path is not None and cleanup:
        path = remove_zigzags(remove_loops(path), grid, allowed=move_allowed3)
    if path is None:
        return None
    return path if validate_path3(grid, path, start, goal) else None
