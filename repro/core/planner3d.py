"""The planner's 3D branch (the journal version's 3D mazes; section 4 says the method extends):
one forward pass for every start, section 2.4's walk in 26-neighbourhoods, validation, A* to
compare with or fall back to. ``repro.core.planner.Planner.plan`` hands it every (z, row, col)
map, so ``repro.api.plan`` and ``repro plan`` take 3D maps as they take 2D ones. numpy only.

Symmetric views (not in the paper, as in 2D) turn each map in its (row, col) plane
(``repro.core.views``), read as in 2D: averaged, or chosen (each view walked, the shortest legal
path kept; view 0 alone first, the others only where some start's walk on it is longer than the
open grid's distance). What 3D does not have (refused in one line): windows (a 3D model plans a
map in one pass, a resizable file at any size), re-prediction, the join clean-up, several
goals, and movement rules other than ``repro.core.grid3d``'s.
"""

from __future__ import annotations

import math
import time

import numpy as np

from repro.core.astar3d import astar3d, reachable3
from repro.core.budget import CANCELLED, Budget, Budgeted, OverBudget, running
from repro.core.choose import chosen_path, unbeatable
from repro.core.grid import Movement
from repro.core.grid3d import check_grid3, check_point3, encode3, path_length3
from repro.core.predictor import Counted
from repro.core.reconstruct import Cleanup
from repro.core.result import PathResult, PlanResult
from repro.core.views import Views
from repro.core.walk3d import reconstruct_path3
from repro.files import InputError

TRIVIAL = "trivial"


def check_options_3d(options) -> None:
    """Refuse, in one line, what a 3D plan cannot do."""
    refused = [
        (options.mode == "windows", "--mode windows (a 3D map is planned in one pass)"),
        (options.windows.window is not None, "--window (a 3D map is planned in one pass)"),
        (options.repredict, "--repredict"),
        (options.cleanup is Cleanup.JOIN, "--join-cleanup"),
        (options.movement is not Movement.PAPER, "--movement none (3D has one rule: repro.core.grid3d)"),
    ]
    for given, what in refused:
        if given:
            raise InputError(f"a 3D map takes no {what}")


def plan_3d(predictor, options, grid, starts, goal, cancel=None) -> PlanResult:
    """Paths from each start to ``goal`` on a (z, rows, cols) ``grid`` (1 = obstacle), within
    ``options.budget`` seconds and until ``cancel`` (a ``threading.Event``) is set, checked before
    every network pass as in 2D (``repro.core.budget``): past it the fallback's path or none,
    with the reason."""
    check_options_3d(options)
    grid = check_grid3(grid)
    if isinstance(starts, np.ndarray):
        starts = starts.tolist()
    if not isinstance(starts, list | tuple) or not starts:
        raise InputError("give at least one start as a list of (z, row, col) triples")
    if np.ndim(goal) != 1:
        raise InputError("a 3D plan takes one goal, a (z, row, col) triple")
    starts = [check_point3(grid, s, "start") for s in starts]
    goal = check_point3(grid, goal, "goal")
    walked = list(dict.fromkeys(s for s in starts if s != goal))
    reading = options.views if options.symmetries > 1 else None
    counted = Counted(Views(Budgeted(predictor), options.symmetries))
    clock, budget = time.perf_counter(), Budget(options.budget, cancel)  # the whole call's
    prediction, found, winners, stopped = np.zeros(grid.shape, np.float32), {}, {}, None
    if walked:
        try:
            with running(budget):
                prediction, found, winners = _walk(counted, grid, walked, goal, options, reading)
        except OverBudget as error:  # every path of the plan is the fallback's, or none
            stopped, found = str(error), dict.fromkeys(walked)
    cut_off = set()
    if any(p is None for p in found.values()) and not options.compare and stopped is None:
        cut_off = set(walked) - reachable3(grid, goal)
    results = []
    for start in starts:
        if start == goal:
            results.append(PathResult(start, [start], TRIVIAL, 0.0 if options.compare else None, goal))
            continue
        path = found[start]
        result = PathResult(start, path, "fcn" if path else None, goal=goal)
        result.unreachable = start in cut_off
        result.view = winners.get(start) if path else None
        result.reason = stopped
        if stopped != CANCELLED and (options.compare or (options.fallback and path is None)):
            try:
                with running(budget):  # A* checks the call's clock too
                    optimum = astar3d(grid, start, goal)
            except OverBudget as error:
                result.reason = str(error)
                results.append(result)
                continue
            result.astar_length = path_length3(optimum) if optimum else math.inf
            result.unreachable = optimum is None
            if path is None and optimum is not None and options.fallback:
                result.path, result.source = optimum, "astar"
        results.append(result)
    total = time.perf_counter() - clock  # the call's wall time, A* included
    return PlanResult(
        grid=grid,
        goal=goal,
        paths=results,
        prediction=prediction,
        model=predictor.name,
        model_sha256=predictor.sha256,
        seconds={
            "predict": counted.seconds,
            "reconstruct": total - counted.seconds,
            "graph": 0.0,
            "total": total,
        },
        mode="single",
        passes=counted.maps,
        symmetries=options.symmetries,
        views=reading,
        goals=[goal],
        runtime=predictor.backend,
        precision=predictor.precision,
    )


def _walk(counted, grid, walked, goal, options, reading):
    """The output, each start's walked path (or None) and, read chosen, each start's winning view."""
    x = encode3(grid, walked, goal)[None]
    cleanup = bool(options.cleanup)
    if reading != "best":  # one view, or the views averaged (``Views``)
        prediction = counted(x)[0]
        return (
            prediction,
            {s: reconstruct_path3(prediction, grid, s, goal, cleanup=cleanup) for s in walked},
            {},
        )
    first = counted.each_view(x, [0])[:, 0]
    found = {s: reconstruct_path3(first[0], grid, s, goal, cleanup=cleanup) for s in walked}
    if all(unbeatable(path, s, goal) for s, path in found.items()):
        return first[0], found, dict.fromkeys(walked, 0)
    outputs = np.concatenate([first, counted.each_view(x, range(1, options.symmetries))[:, 0]])
    prediction = np.mean(outputs, axis=0, dtype=np.float64).astype(np.float32)
    chosen = {s: chosen_path(outputs, prediction, grid, s, goal, cleanup=cleanup) for s in walked}
    return prediction, {s: c[0] for s, c in chosen.items()}, {s: c[1] for s, c in chosen.items()}
