"""The chosen reading of symmetric views (issue 54; not in the paper): each view's output is
walked on its own, the averaged output's walk is one more candidate, and the shortest legal
path is kept.

Why averaging loses: where the targets break ties between shortest paths by a rule that depends
on the map's orientation (the authors' A*: ties to the smaller row and column), a turned view
draws the turned map's own tie-break path, another of the map's shortest paths; the average
spreads its mass over several of them and the walk wanders between them. Each view alone holds
one path whole, and a legal path can be checked and measured for free.

In windows mode (maps past the network's reach) the candidates are whole plans: the one-view
plan of each view of the map (``chosen_plans``), turned back, then the plan on the averaged
outputs. Choosing leg by leg (each window's leg walked on each view's output) was measured
against it and gave no better path than one view (REPRODUCTION.md, ``make bench-views``): the
windows' finishing straightens each leg anyway, where whole plans in other views take other
routes.

Candidates are tried in a fixed order, view 0 (the map as it is) to the last, then the average;
a candidate wins only by being shorter, so ties go to the lowest view and a plan is reproducible.
A candidate as long as the octile distance cannot be beaten: the rest are not walked, and in
one pass the planner predicts view 0 alone first, the other views only where some task's walk
on it is longer (``unbeatable``; ``make bench-views`` measures what it saves). Every
candidate goes through ``reconstruct_path`` (its clean-up and validation), so an illegal one
never wins; where none is found the planner's fallback applies as with one view. A 3D map's
views (issue 56) are chosen the same way, walked in 26-neighbourhoods and bounded by the open
3D grid's distance (``repro.core.grid3d.octile3``). numpy only.
"""

from __future__ import annotations

import math

from repro.config import OURS, VIEW_READINGS
from repro.core.astar import path_length
from repro.core.grid3d import octile3, path_length3
from repro.core.reconstruct import reconstruct_path
from repro.core.views import cell_maps, turn
from repro.core.walk3d import reconstruct_path3
from repro.files import OptionError

MEAN = "mean"  # the label of the averaged output's candidate


# How several symmetric views are read where nothing says otherwise: "best", each view's walk
# and the average's, the shortest legal path kept (issue 54). Read here by the planner, the
# CLI, the ROS node and make paper's scoring (issue 65: once).
DEFAULT_READING = "best"


def check_reading(reading: str) -> str:
    if reading not in VIEW_READINGS:
        raise OptionError("views", f"must be one of {', '.join(VIEW_READINGS)}, got {reading!r}")
    return reading


def octile(a, b) -> float:
    """The shortest path's length on an open 8-connected grid: a lower bound on every map."""
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dr, dc) + (math.sqrt(2.0) - 1.0) * min(dr, dc)


def _geometry(start):
    """(the walk, the path length, the open grid's distance) of 2D or 3D (z, row, col) points."""
    if len(start) == 3:
        return reconstruct_path3, path_length3, octile3
    return reconstruct_path, path_length, octile


def unbeatable(path, start, goal) -> bool:
    """Whether ``path`` is as short as any path from ``start`` to ``goal`` can be (the octile
    distance, in 3D its 26-neighbour kin): no other candidate can win against it."""
    _, length, distance = _geometry(start)
    return path is not None and length(path) <= distance(start, goal) + OURS.length_tolerance


def chosen_path(outputs, mean, grid, start, goal, **walk_options):
    """The shortest legal path walked on each of ``outputs`` (the views, in the map's frame) and
    on ``mean``: (path or None, the winner: its view's index or ``MEAN``, or None). A 3D map's
    walk takes ``cleanup`` alone."""
    walk, measure, distance = _geometry(start)
    best, best_length, winner = None, math.inf, None
    bound = distance(start, goal) + OURS.length_tolerance
    for label, output in [*enumerate(outputs), (MEAN, mean)]:
        path = walk(output, grid, start, goal, **walk_options)
        if path is None:
            continue
        length = measure(path)
        if length < best_length - OURS.length_tolerance:
            best, best_length, winner = path, length, label
            if length <= bound:
                break
    return best, winner


def chosen_plans(plan, grid, ends, target, count: int, mean_plan):
    """Windows mode's chosen reading: ``plan(grid, ends, target)`` (one view; it returns a
    ``WindowPlan``) on each of ``count`` views of the map, its paths turned back, then
    ``mean_plan`` (the averaged views); each end keeps its shortest legal path. Returns the
    first view's plan (the map as it is) with the chosen paths, and each end's winner (view
    index, ``MEAN`` or None)."""
    best = [None] * len(ends)
    lengths, winners, searched = [math.inf] * len(ends), [None] * len(ends), [False] * len(ends)
    routes = [None] * len(ends)
    bounds = [octile(end, target) + OURS.length_tolerance for end in ends]

    def keep(label, planned, back):
        for i, path in enumerate(planned.paths):
            length = math.inf if path is None else path_length(path)
            if length < lengths[i] - OURS.length_tolerance:
                best[i] = [back(cell) for cell in path]
                lengths[i], winners[i], searched[i] = length, label, planned.searched[i]
                routes[i] = planned.routes[i] if planned.routes else None
        return planned

    as_it_is = None
    for symmetry in [*range(count), MEAN]:
        if all(length <= bound for length, bound in zip(lengths, bounds, strict=True)):
            break  # every end at its octile distance: no candidate can beat it
        if symmetry == MEAN:
            keep(MEAN, mean_plan(grid, ends, target), tuple)
            continue
        forward, back = cell_maps(grid.shape, symmetry)
        planned = keep(
            symmetry, plan(turn(grid, symmetry), [forward(e) for e in ends], forward(target)), back
        )
        as_it_is = as_it_is or planned
    as_it_is.paths, as_it_is.searched, as_it_is.routes = best, searched, routes
    return as_it_is, winners
