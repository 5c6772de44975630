"""Step 1 of the windows (``repro.core.windows``): the route that says which way round the large
obstacles to go, by the map's true distances (``graph_routes``) or the network's own plan on
the pooled map (``coarse_route``). numpy only."""

from __future__ import annotations

from repro.core.windows.coarse import coarse_factor, coarse_grid
from repro.core.windows.config import Level
from repro.core.windows.geometry import line, pulled
from repro.core.windows.passes import WindowRun
from repro.core.windows.tiles import component_labels


def coarse_route(run: WindowRun, grid, starts, goal, plan, blocked=()) -> list:
    """Each start's coarse route as fine points: start, coarse cell centres, goal (or None).

    The map pooled by the run's factor (a coarse cell blocked where ``coarse_blocked_share`` of
    its cells is) is planned by ``plan`` (``repro.core.windows.plan.plan_level`` at the coarse
    level: one pass where it fits the window, else coarse again). ``blocked``: coarse cells a
    failed window closed."""
    config = run.config
    factor = coarse_factor(grid.shape, run.window, config.coarse_factor_max)
    coarse_starts = [(s[0] // factor, s[1] // factor) for s in starts]
    coarse_goal = (goal[0] // factor, goal[1] // factor)

    def pooled(corridors: bool):
        coarse = coarse_grid(grid, factor, config.coarse_blocked_share, corridors=corridors)
        for cell in blocked:
            coarse[cell] = 1
        for cell in (*coarse_starts, coarse_goal):
            coarse[cell] = 0  # the ends lie in these cells, however crowded they are
        return coarse

    coarse = pooled(False)
    # Where pooling by share cuts a start off the goal (a maze's corridors are narrower than a
    # block), the passages are kept (``coarse_grid``); elsewhere they would open walls that a
    # free strip runs along. A flood, not a plan: the route is still the network's.
    if config.coarse_keeps_corridors:
        labels = component_labels(coarse, max(coarse.shape), run.movement)
        if any(labels[s] != labels[coarse_goal] for s in coarse_starts):
            coarse = pooled(True)
    moving = [s for s in coarse_starts if s != coarse_goal]
    found = dict(zip(moving, plan(run, coarse, moving, coarse_goal, Level.COARSE))) if moving else {}
    # The route only says which way round the obstacles to go: its detours would become the path's.
    found = {s: p and pulled(p, coarse) for s, p in found.items()}
    routes = []
    for start, coarse_start in zip(starts, coarse_starts):
        cells = [coarse_goal] if coarse_start == coarse_goal else found.get(coarse_start)
        if cells is None:
            routes.append(None)
            continue
        rows, cols = grid.shape
        centres = [
            (min(r * factor + factor // 2, rows - 1), min(c * factor + factor // 2, cols - 1))
            for r, c in cells
        ]
        routes.append([start, *centres[1:-1], goal])
    return routes


def graph_routes(run: WindowRun, grid, starts, goal) -> list:
    """Each start's route by the map's true distances (``run.graph``, HPA*'s abstract graph of
    ``repro.core.windows.abstract``): the refined route cut to its turning points (string
    pulling) and drawn again as straight lines between them, cell by cell from start to goal
    (``route_stations`` walks it); None where the graph joins no route."""
    routes = []
    for start in starts:
        found = run.graph.route(start, goal)
        if found is None:
            routes.append(None)
            continue
        corners = pulled(run.graph.refined(found[0]), grid)
        cells = [corners[0]]
        for a, b in zip(corners, corners[1:]):
            cells += line(a, b)[1:]
        routes.append(cells)
    return routes
