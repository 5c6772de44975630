"""The finishing of the windows (``repro.core.windows``, its last step): a second sweep of
windows along the joined path, its loops cut, straight lines where legal and shorter, and the
validation every path gets. numpy only.
"""

from __future__ import annotations

from repro.core.astar import EPSILON, path_length
from repro.core.grid import Point, octile
from repro.core.reconstruct import remove_loops, validate_path
from repro.core.windows.config import Level
from repro.core.windows.geometry import straighten
from repro.core.windows.passes import WindowRun, box, window_path, window_paths


def tighten(run: WindowRun, grid, path: list, reach: int, level: Level) -> list:
    """A second sweep of windows along the joined path: each stretch that fits one window is
    predicted again between its two ends, and the new walk replaces it where it is shorter.
    Windows overlap by half, so each join of the first sweep lies inside one of them; a stretch
    already as short as the octile distance of its ends is left as it is. Batched
    (``plan_windows``), the sweep is two batches of stretches end to end, the second shifted by
    half a stretch."""
    if run.config.batched:
        for first in (0, None):
            stretches = _stretches(path, reach, first)
            legs = [(box(grid.shape, path[i], path[j], run.window), path[i], path[j]) for i, j in stretches]
            # From the end backwards, so that the indices of the stretches before stay right.
            for (i, j), fresh in reversed(list(zip(stretches, window_paths(run, grid, legs, level)))):
                path = _shorter(path, i, j, fresh)
        return path
    i = 0
    while i < len(path) - 2:
        j = _reach(path, i, reach)
        if j - i >= 2 and not _straight(path, i, j):
            corner = box(grid.shape, path[i], path[j], run.window)
            path = _shorter(path, i, j, window_path(run, grid, corner, path[i], path[j], level))
        if j + 1 >= len(path):
            break
        i += max(1, (j - i) // 2)
    return path


def _reach(path: list, i: int, reach: int) -> int:
    """The last index j after i with path[i + 1 .. j] all within ``reach`` of path[i] in both axes."""
    j = i + 1
    while (
        j + 1 < len(path) and max(abs(path[j + 1][0] - path[i][0]), abs(path[j + 1][1] - path[i][1])) <= reach
    ):
        j += 1
    return j


def _stretches(path: list, reach: int, first: int | None) -> list:
    """Stretches (i, j) of at least two steps, end to end from index ``first`` (None: half the
    first stretch from 0, so that the joins of the stretches from 0 lie inside these)."""
    if first is None:
        first = max(1, _reach(path, 0, reach) // 2)
    stretches, i = [], first
    while i < len(path) - 2:
        j = _reach(path, i, reach)
        if j - i >= 2 and not _straight(path, i, j):
            stretches.append((i, j))
        i = j
    return stretches


def _straight(path: list, i: int, j: int) -> bool:
    """Whether stretch i..j is as short as an open map allows (the octile distance of its ends):
    no window can draw it shorter, so the sweep spends no pass on it."""
    return path_length(path[i : j + 1]) <= octile(path[i], path[j]) + EPSILON


def _shorter(path: list, i: int, j: int, fresh) -> list:
    """``path`` with its stretch i..j replaced by ``fresh`` where that is shorter."""
    if fresh is not None and path_length(fresh) < path_length(path[i : j + 1]) - EPSILON:
        return path[:i] + fresh + path[j + 1 :]
    return path


def finish(
    run: WindowRun,
    grid,
    path: list,
    start: Point,
    goal: Point,
    level: Level,
    sweep: bool = True,
    movement=None,
):
    """The joined path with its loops cut, swept again (``sweep``, where the run tightens),
    straightened, and validated (or None), under ``movement`` (the run's where None)."""
    movement = movement or run.movement
    path = remove_loops(path)
    if sweep and run.config.tighten:
        path = remove_loops(tighten(run, grid, path, run.config.reach(run.window), level))
    if run.config.straighten:
        path = straighten(path, grid, movement)
    return path if validate_path(grid, path, start, goal, movement) else None
