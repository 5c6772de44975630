"""``plan_windows``: the steps of ``repro.core.windows`` in their order, on each level of the map.

The algorithm is told once, in the package's docstring; this module is its list of steps. numpy
only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from repro.config import MODES
from repro.core.grid import Movement, Point
from repro.core.reconstruct import Cleanup, remove_loops, remove_zigzags, rounded_corners
from repro.core.windows.abstract import GraphCache, cluster_side
from repro.core.windows.config import Level, WindowsConfig
from repro.core.windows.finishing import finish
from repro.core.windows.passes import WindowRun
from repro.core.windows.receding import receding_window
from repro.core.windows.route import coarse_route, graph_routes
from repro.core.windows.search import searched_path
from repro.core.windows.shared import shared_pass
from repro.core.windows.stations import batched_stations
from repro.files import OptionError

if TYPE_CHECKING:  # the predictor module reads the windows' default window
    from repro.core.predictor import Predictor


@dataclass
class WindowPlan:
    """What ``plan_windows`` returns: a path per start (None where not found) and its cost."""

    paths: list
    passes: int = 0  # network forward passes, coarse ones included
    calls: int = 0  # predictor calls: a batch of windows is one
    output: np.ndarray | None = None  # the largest output each cell received in any fine window
    searched: list = field(default_factory=list)  # per start: its stations came from the exit search
    # per start, where its route came from: "graph" (the map's true distances), "pooled" (the
    # network's plan on the pooled map), "search" (the exit search's stations), "window" (the
    # map within one window: no route); None where no path was found
    routes: list = field(default_factory=list)
    unreachable: list = field(default_factory=list)  # per start: the graph says no path joins it to the goal
    graph_seconds: float = 0.0  # the graph's build time where this call built it


def choose_mode(mode: str, shape, window: int, everywhere: bool = False) -> str:
    """``auto``: section 2.4's single pass on maps within the window, windows past it; windows
    at every size where ``everywhere`` (a model whose sidecar says so: the general model)."""
    if mode not in MODES:
        raise OptionError("mode", f"must be one of {', '.join(MODES)}, got {mode!r}")
    if mode == "auto":
        return "windows" if everywhere or max(shape) > window else "single"
    return mode


def plan_level(run: WindowRun, grid, starts, goal: Point, level: Level) -> list:
    """Paths on one level's map, by the steps of ``repro.core.windows`` in order."""
    if max(grid.shape) <= run.window:
        paths = shared_pass(run, grid, starts, goal, level)  # 0. one shared pass
        if level is Level.TOP:
            run.routes.update(dict.fromkeys(starts, "window"))
    else:
        # 1. the route: by the map's true distances where the caller's map has its graph
        by_graph = graph_routes(run, grid, starts, goal) if level is Level.TOP and run.graph else []
        pooled = [s for s, r in zip(starts, by_graph or [None] * len(starts)) if r is None]
        found = dict(zip(pooled, coarse_route(run, grid, pooled, goal, plan_level))) if pooled else {}
        routes = [r if r is not None else found[s] for s, r in zip(starts, by_graph or [None] * len(starts))]
        if level is Level.TOP:
            run.routes.update({s: "pooled" if s in found else "graph" for s in starts})

        def reroute(here, blocked):
            return coarse_route(run, grid, [here], goal, plan_level, blocked)[0]

        def receding(run, grid, start, goal, route, level, prefix=None):  # 3. the receding window
            return receding_window(run, grid, start, goal, route, level, reroute, prefix)

        paths = []
        for start, route in zip(starts, routes):
            by_graph = route is not None and start not in found
            route = route or [start, goal]  # no coarse route: the straight line, the windows go round
            if run.config.batched:  # 2. stations along the route, one batch
                paths.append(batched_stations(run, grid, start, goal, route, level, receding, by_graph))
            else:
                paths.append(receding(run, grid, start, goal, route, level))
    return _searched(run, grid, starts, goal, paths, level)


def _searched(run: WindowRun, grid, starts, goal: Point, paths: list, level: Level) -> list:
    """4. The exit search: on the caller's map, each path not found taken from the search's
    stations (``repro.core.windows.search``) where ``config.search``; coarse levels keep theirs."""
    if level is not Level.TOP or not run.config.search:
        return paths
    out = []
    for start, path in zip(starts, paths, strict=True):
        if path is None and start != goal:
            joined = searched_path(run, grid, start, goal)
            path = joined and finish(run, grid, joined, start, goal, level)  # 5. the finishing
            if path is not None:
                run.searched.add(start)
                run.routes[start] = "search"
        out.append(path)
    return out


def plan_windows(
    grid: np.ndarray,
    starts,
    goal: Point,
    predictor: Predictor,
    *,
    window: int,
    config: WindowsConfig | None = None,
    cleanup: Cleanup = Cleanup.NONE,
    movement: Movement = Movement.PAPER,
    graphs: GraphCache | None = None,
) -> WindowPlan:
    """Paths from each start to ``goal`` on a map of any size, every pass within ``window``.

    ``config``: the settings of every step (``WindowsConfig``). ``cleanup``: ``Cleanup.PATH``
    adds the authors' loop and zig-zag removal on top; ``Cleanup.JOIN`` is the single pass's (a
    windowed path has one join per pass): the planner refuses it (``Planner.mode_for``).
    ``cleanup`` and ``movement`` come parsed (``repro.core.planner.PlanOptions``).
    ``graphs``: where the map's route graph is kept between calls (``config.route == "graph"``,
    maps past the window); None: built for this call alone. A start the graph finds cut off
    from the goal is answered at once, no pass spent on it (``WindowPlan.unreachable``)."""
    config = config or WindowsConfig()
    grid = np.asarray(grid, dtype=np.uint8)
    # With no corner cutting the windows plan by the paper's rule, the one the network learnt,
    # and each joined path's corner-cutting diagonals are rounded after (``rounded_corners``):
    # walked by a rule it never learnt, a sharp output sticks at each corner it cuts, and the
    # windows then go round the other side of a block.
    learnt = Movement.PAPER if movement is Movement.NONE and config.learnt_rule else movement
    run = WindowRun(predictor, int(window), learnt, config)
    starts = [tuple(int(v) for v in s) for s in starts]
    goal = tuple(int(v) for v in goal)
    built, cut_off = 0.0, set()
    if config.route == "graph" and max(grid.shape) > run.window:
        cluster = config.cluster or cluster_side(run.window)
        run.graph, fresh = (graphs if graphs is not None else GraphCache(1)).get(grid, cluster, movement)
        built = run.graph.seconds if fresh else 0.0
        cut_off = {s for s in starts if s != goal and not run.graph.joined(s, goal)}
    planned = [s for s in starts if s not in cut_off]
    paths = dict(zip(planned, plan_level(run, grid, planned, goal, Level.TOP) if planned else []))
    paths = [paths.get(s) for s in starts]
    if learnt is not movement:
        # The paper's rule keeps one side of each corner it cuts free: the rounded path is legal.
        paths = [
            p
            and finish(
                run, grid, rounded_corners(p, grid), s, goal, Level.TOP, sweep=False, movement=movement
            )
            for p, s in zip(paths, starts)
        ]
    if cleanup:
        paths = [None if p is None else remove_zigzags(remove_loops(p), grid, movement) for p in paths]
    output = np.zeros(grid.shape, np.float32)
    for (r0, c0), prediction in run.outputs:
        view = output[r0 : r0 + prediction.shape[0], c0 : c0 + prediction.shape[1]]
        np.maximum(view, prediction, out=view)
    return WindowPlan(
        paths,
        run.passes,
        run.calls,
        output,
        [s in run.searched for s in starts],
        [run.routes.get(s) if p is not None else None for s, p in zip(starts, paths)],
        [s in cut_off for s in starts] if run.graph is not None else [],
        built,
    )
