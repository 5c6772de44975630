"""Grid geometry for the windows (``repro.core.windows``): straight lines and string pulling.

Pure functions on cells and paths; numpy only. ``repro.core.windows`` uses them to read a coarse
route, and to finish a joined path (the square's symmetries are in ``repro.core.views``).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from repro.core.astar import EPSILON
from repro.core.grid import Grid, Movement, Point, as_grid, octile
from repro.core.reconstruct import remove_loops
from repro.core.windows.config import DEFAULT_WINDOW


def in_sight(grid: np.ndarray, a: Point, b: Point) -> bool:
    """Whether the straight segment between two cell centres crosses free cells only."""
    count = max(2, int(math.ceil(10 * math.dist(a, b))) + 1)
    rows = np.rint(np.linspace(a[0], b[0], count)).astype(int)
    cols = np.rint(np.linspace(a[1], b[1], count)).astype(int)
    return not grid[rows, cols].any()


def pulled(path: list, grid: np.ndarray) -> list:
    """The path's turning points once every run of cells in sight of each other is cut to its ends
    (string pulling), the first and last cells kept."""
    out, anchor = [path[0]], 0
    while anchor < len(path) - 1:
        far = anchor + 1
        while far + 1 < len(path) and in_sight(grid, path[anchor], path[far + 1]):
            far += 1
        out.append(path[far])
        anchor = far
    return out


def line(a: Point, b: Point) -> list:
    """Bresenham's 8-connected line between two cells: max(|dr|, |dc|) steps, the diagonal ones
    spread evenly, so as short as any 8-connected path between them on open ground."""
    r0, c0 = a
    return [(r0 + dr, c0 + dc) for dr, dc in _offsets(b[0] - a[0], b[1] - a[1])]


@functools.lru_cache(maxsize=4096)
def _offsets(rows: int, cols: int) -> tuple:
    """``line``'s cells from (0, 0) to (rows, cols): the same for every pair so far apart (the
    finishing draws thousands of lines a plan, most of a few lengths)."""
    steps = max(abs(rows), abs(cols))
    return tuple((round(rows * k / steps), round(cols * k / steps)) for k in range(steps + 1))


def lines(a: Point, b: Point) -> list:
    """The shortest 8-connected paths between two cells on open ground that a finishing tries:
    Bresenham's ``line`` and its two elbows (the diagonal steps all first, or all last)."""
    rows, cols = b[0] - a[0], b[1] - a[1]
    diagonal = min(abs(rows), abs(cols))
    sign_r, sign_c = (rows > 0) - (rows < 0), (cols > 0) - (cols < 0)
    corner = (a[0] + sign_r * diagonal, a[1] + sign_c * diagonal)  # the diagonal steps taken first
    other = (b[0] - sign_r * diagonal, b[1] - sign_c * diagonal)  # ... or last
    out = [line(a, b)]
    for elbow in ((a, corner, b), (a, other, b)):
        path = line(elbow[0], elbow[1]) + line(elbow[1], elbow[2])[1:] if elbow[1] not in (a, b) else None
        if path and path not in out:
            out.append(path)
    return out


def straighten(path: list, grid: np.ndarray, movement=Movement.PAPER, span: int = DEFAULT_WINDOW) -> list:
    """Each stretch of up to ``span`` cells replaced by a shortest line between its ends
    (``lines``: Bresenham's, or an elbow) where one is legal and shorter (the largest saving
    first, from the start on), until no stretch is: a line drawn late in one sweep can open a
    shortcut from a cell the sweep has passed.

    Not in the paper (our choice, a clean-up like the authors'): on open ground many paths are
    equally short, and a walk that mixes straight steps along both axes is longer than one
    that takes the diagonal; the network, which learnt on cluttered maps, often mixes them."""
    world = as_grid(grid, movement)  # the map's moves, built once for every shortcut tried
    path, shorter = list(path), True
    while shorter:  # each sweep that changes the path shortens it by more than the tolerance
        path, shorter = _straightened(path, world, span)
    return path


def _straightened(path: list, world: Grid, span: int) -> tuple[list, bool]:
    """One sweep of ``straighten``: the path, and whether any stretch was replaced."""
    i, changed = 0, False
    along = _along(path)  # the length from the start to each cell: a stretch's is a difference
    while i < len(path) - 2:
        best, best_saving = None, EPSILON
        for j in range(i + 2, min(len(path), i + span + 1)):
            saving = along[j] - along[i] - octile(path[i], path[j])
            if saving <= best_saving:
                continue
            for shortcut in lines(path[i], path[j]):
                if world.valid(shortcut, path[i], path[j]):
                    best, best_saving = (j, shortcut), saving
                    break
        if best is not None:
            j, shortcut = best
            path, changed = remove_loops(path[:i] + shortcut + path[j + 1 :]), True
            along = _along(path)
        i += 1
    return path, changed


def _along(path: list) -> list:
    """The length of ``path`` from its first cell to each of its cells."""
    out, total = [0.0], 0.0
    for a, b in zip(path, path[1:]):
        total += math.dist(a, b)
        out.append(total)
    return out
