"""Step 2 of the windows (``repro.core.windows``): window goals fixed in advance along the coarse
route, their windows one batch. numpy only."""

from __future__ import annotations

import numpy as np

from repro.core.astar import path_length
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


def route_stations(grid, cells: list, start: Point, goal: Point, window: int, reach: int, movement):
    """``stations`` along a route given cell by cell (``graph_routes``), with each leg's window:
    from ``start``, the route's cells on while they fit one box of ``reach`` + 1 cells a side
    with the station they start from; the leg's window holds that box, and its goal is the
    joined free cell nearest the last of them; and so on to ``goal``. The route is followed by
    its order and its window holds the stretch, so a hairpin (a wall's far end) is walked round,
    not jumped. Returns (stations, the corner of each leg's window), or None where the stations
    stop moving on."""
    chain, corners, at = [start], [], 0
    while True:
        here, ahead_at = chain[-1], at
        low, high = list(here), list(here)
        while ahead_at + 1 < len(cells):
            cell = cells[ahead_at + 1]
            lo, hi = [min(a, b) for a, b in zip(low, cell)], [max(a, b) for a, b in zip(high, cell)]
            if max(h - lo_ for lo_, h in zip(lo, hi)) > reach:
                break
            low, high, ahead_at = lo, hi, ahead_at + 1
        corner = _holding(grid.shape, low, high, window)
        if ahead_at == len(cells) - 1:  # the goal's leg
            corners.append(corner)
            return [*chain, goal], corners
        if ahead_at == at:
            return None
        target = cells[ahead_at]
        found = candidates(grid, corner, window, here, target, 1, movement)
        if not found or found[0] in chain:
            return None
        chain.append(found[0])
        corners.append(corner)
        at = ahead_at


def _holding(shape, low, high, window: int) -> tuple[int, int]:
    """The corner of the window centred on the box ``low``..``high`` (which it holds), in the map."""
    corner = []
    for axis in range(2):
        size = min(window, shape[axis])
        centred = int(round((low[axis] + high[axis]) / 2 - (size - 1) / 2))
        corner.append(min(max(centred, high[axis] - size + 1, 0), low[axis], shape[axis] - size))
    return corner[0], corner[1]


def batched_stations(
    run: WindowRun, grid, start: Point, goal: Point, route: list, level: Level, receding, by_graph=False
):
    """The windows between stations fixed along ``route`` (``stations``), walked as one batch and
    joined; from the first leg no view walks, ``receding`` (step 3) takes over from there.
    ``by_graph``: ``route`` is by the map's true distances, cell by cell (``graph_routes``); the
    joined walks are swept again only where they are longer than it (``graph_tighten``)."""
    spacing = run.config.spacing(run.window, by_graph)
    if by_graph:
        chain, corners = route_stations(grid, route, start, goal, run.window, spacing, run.movement) or (
            None,
            None,
        )
    else:
        chain = stations(grid, route, start, goal, run.window, spacing, run.movement)
        corners = chain and [box(grid.shape, a, b, run.window) for a, b in zip(chain, chain[1:])]
    if chain is None:
        return receding(run, grid, start, goal, route, level)
    legs = [(corner, a, b) for corner, a, b in zip(corners, chain, chain[1:])]
    path = [start]
    for leg in window_paths(run, grid, legs, level):
        if leg is None:
            return receding(run, grid, start, goal, route, level, path)
        path += leg[1:]
    share = run.config.graph_tighten
    sweep = not by_graph or share <= 0 or path_length(path) > (1 + share) * path_length(route)
    return finish(run, grid, path, start, goal, level, sweep=sweep)
