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
views (issue 56) are chosen the same way, by the same code: the walk and the open grid's
distance (``repro.core.grid.octile``) are written once for both dimensions. numpy only.
"""

from __future__ import annotations

import math

from repro.config import OURS, VIEW_READINGS
from repro.core.grid import octile, path_length
from repro.core.reconstruct import reconstruct_path
from repro.core.views import cell_maps, turn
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


def unbeatable(path, start, goal) -> bool:
    """Whether ``path`` is as short as any path from ``start`` to ``goal`` can be (the open grid's
    distance, 2D or 3D): no other candidate can win against it."""
    return path is not None and path_length(path) <= octile(start, goal) + OURS.length_tolerance


def chosen_path(outputs, mean, grid, start, goal, **walk_options):
    """The shortest legal path walked on each of ``outputs`` (the views, in the map's frame) and
    on ``mean``: (path or None, the winner: its view's index or ``MEAN``, or None); 2D or 3D."""
    best, best_length, winner = None, math.inf, None
    bound = octile(start, goal) + OURS.length_tolerance
    for label, output in [*enumerate(outputs), (MEAN, mean)]:
        path = reconstruct_path(output, grid, start, goal, **walk_options)
        if path is None:
            continue
        length = path_length(path)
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
