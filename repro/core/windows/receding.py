"""Step 3 of the windows (``repro.core.windows``): the receding window, one pass at a time along
the coarse route, re-planned round what blocks it. numpy only."""

from __future__ import annotations

import math

from repro.core.astar import path_length
from repro.core.grid import Point, octile
from repro.core.windows.coarse import coarse_factor
from repro.core.windows.config import Level
from repro.core.windows.finishing import finish
from repro.core.windows.passes import WindowRun, box, candidates, window_path
from repro.core.windows.stations import ahead


def receding_window(
    run: WindowRun, grid, start: Point, goal: Point, route: list, level: Level, reroute, prefix=None
):
    """The receding window along ``route``, on from the path ``prefix`` (a legal walk from
    ``start``) where given: the joined path, or None. ``reroute(here, blocked)`` plans the coarse
    route again from ``here`` with the coarse cells ``blocked`` closed."""
    config = run.config
    lookahead = config.reach(run.window)
    factor = coarse_factor(grid.shape, run.window, config.coarse_factor_max)
    arc = sum(math.dist(a, b) for a, b in zip(route, route[1:]))
    # A bound, not a target: a clear route takes about arc / commit passes.
    budget = run.passes + config.tries * (math.ceil(arc / config.commit) + 1) * (config.replans + 1)
    path = list(prefix or [start])
    here, progress, blocked, seen = path[-1], 0, [], set(path)
    while run.passes < budget:
        segment, point, tried = None, None, []
        for distance in (lookahead, lookahead / 2):
            at, point = ahead(route, progress, here, distance)
            corner = box(grid.shape, here, point, run.window)
            for target in candidates(grid, corner, run.window, here, point, config.tries, run.movement):
                found = window_path(run, grid, corner, here, target, level)
                if found is not None:
                    tried.append((path_length(found) / octile(here, target), found, at))
                    break
            # On open ground the network's reach is shorter (it learnt on cluttered maps, where
            # long free runs are rare): a walk far longer than the straight line tries nearer.
            if tried and tried[-1][0] <= 1 + config.slack:
                break
        if tried:
            _, segment, progress = min(tried, key=lambda option: option[0])
        if segment is None or segment[min(len(segment) - 1, config.commit)] in seen:
            # Every window failed here, or the path came back where it was: go round that cell.
            if len(blocked) >= config.replans:
                return None
            blocked.append((int(point[0]) // factor, int(point[1]) // factor))
            route = reroute(here, blocked)
            if route is None:
                return None
            progress = 0
            continue
        if segment[-1] == goal:
            return finish(run, grid, path + segment[1:], start, goal, level)
        kept = segment[1 : config.commit + 1]
        path += kept
        seen.update(kept)
        here = path[-1]
    return None
