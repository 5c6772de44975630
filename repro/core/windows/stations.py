"""Step 2 of the windows (``repro.core.windows``): window goals fixed in advance along the coarse
route, their windows one batch. numpy only."""

from __future__ import annotations

import numpy as np

from repro.core.grid import Point
from repro.core.windows.config import Level
from repro.core.windows.finishing import finish
from repro.core.windows.passes import WindowRun, box, candidates, window_paths


def ahead(route: list, progress: int, here: Point, reach: float) -> tuple[int, tuple[float, float]]:
    """Where ``here`` projects onto the route (its segment, from segment ``progress`` on), and the
    furthest point along the route from there within ``reach`` cells of ``here`` in both axes."""
    spot = np.asarray(here, float)
    best = None
    for i in range(progress, len(route) - 1):
        a, b = np.asarray(route[i], float), np.asarray(route[i + 1], float)
        t = float(np.clip(np.dot(spot - a, b - a) / max(np.dot(b - a, b - a), 1e-12), 0.0, 1.0))
        gap = float(np.linalg.norm(a + (b - a) * t - spot))
        if best is None or gap < best[0] - 1e-9:
            best = (gap, i, t)
    if best is None:
        return progress, tuple(np.asarray(route[-1], float))
    _, segment, t = best
    point = None
    for i in range(segment, len(route) - 1):
        a, b = np.asarray(route[i], float), np.asarray(route[i + 1], float)
        length = float(np.linalg.norm(b - a))
        for u in np.linspace(t if i == segment else 0.0, 1.0, max(2, int(2 * length) + 1)):
            step = a + (b - a) * u
            if np.abs(step - spot).max() > reach:
                return segment, tuple(spot if point is None else point)
            point = step
    return segment, tuple(point)


def stations(grid, route: list, start: Point, goal: Point, window: int, reach: int, movement):
    """Window goals fixed in advance: from ``start``, the free cell nearest the furthest point of
    ``route`` within ``reach``, and so on to ``goal``; None where they stop moving on."""
    chain, progress = [start], 0
    while max(abs(goal[0] - chain[-1][0]), abs(goal[1] - chain[-1][1])) > reach:
        here = chain[-1]
        progress, point = ahead(route, progress, here, reach)
        corner = box(grid.shape, here, point, window)
        cells = candidates(grid, corner, window, here, point, 1, movement)
        if not cells or cells[0] in chain or len(chain) > grid.size:
            return None
        chain.append(cells[0])
    return [*chain, goal] if chain[-1] != goal else chain


def batched_stations(run: WindowRun, grid, start: Point, goal: Point, route: list, level: Level, receding):
    """The windows between stations fixed along ``route`` (``stations``), walked as one batch and
    joined; from the first leg no view walks, ``receding`` (step 3) takes over from there."""
    chain = stations(grid, route, start, goal, run.window, run.config.spacing(run.window), run.movement)
    if chain is None:
        return receding(run, grid, start, goal, route, level)
    legs = [(box(grid.shape, a, b, run.window), a, b) for a, b in zip(chain, chain[1:])]
    path = [start]
    for leg in window_paths(run, grid, legs, level):
        if leg is None:
            return receding(run, grid, start, goal, route, level, path)
        path += leg[1:]
    return finish(run, grid, path, start, goal, level)
