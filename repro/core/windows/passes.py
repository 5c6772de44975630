"""One pass of the windows (``repro.core.windows``): section 2.3's network on a window of the
map, the window's goal, and section 2.4's walk read from it. numpy only.

``WindowRun`` holds one call's passes (the predictor, the window, the settings, the counts and
outputs); ``walk_in_views`` is the one "each view in turn, then the rounded walk" of every
step; ``window_paths`` runs a batch of windows through it, one predictor call per view.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from repro.core.astar import reachable
from repro.core.grid import Movement, Point, encode
from repro.core.reconstruct import reconstruct_path, rounded_corners, validate_path
from repro.core.views import turn
from repro.core.windows.config import Level, WindowsConfig

if TYPE_CHECKING:  # the predictor module reads the windows' default window
    from repro.core.predictor import Predictor


@dataclass
class WindowRun:
    """State shared by one call's passes (``repro.core.windows.plan_windows``)."""

    predictor: Predictor
    window: int
    movement: Movement
    config: WindowsConfig = field(default_factory=WindowsConfig)
    passes: int = 0
    calls: int = 0  # predictor calls: a batch of windows is one
    outputs: list = field(default_factory=list)
    searched: set = field(default_factory=set)  # the starts whose path the exit search found
    graph: object = None  # the map's RouteGraph (repro.core.windows.abstract) for the graph route
    routes: dict = field(default_factory=dict)  # start -> where its route came from (WindowPlan.routes)

    def predict(self, grid: np.ndarray, starts, goal, symmetry: int = 0) -> np.ndarray:
        """One pass on a map of at most window x window (``predict_many`` of one)."""
        return self.predict_many([(grid, starts, goal)], symmetry)[0]

    def predict_many(self, tasks, symmetry: int = 0) -> list:
        """One predictor call for ``tasks`` (map, starts, goal), each map at most window x window,
        padded to it with obstacles, seen turned by ``symmetry`` (``turn``), its output turned back."""
        batch = []
        for grid, starts, goal in tasks:
            padded = np.ones((self.window, self.window), np.uint8)
            padded[: grid.shape[0], : grid.shape[1]] = grid
            batch.append(turn(encode(padded, starts, goal), symmetry))
        self.passes += len(batch)
        self.calls += 1
        outputs = self.predictor(np.stack(batch))
        return [
            turn(y, symmetry, inverse=True)[: grid.shape[0], : grid.shape[1]]
            for y, (grid, _, _) in zip(outputs, tasks, strict=True)
        ]


def box(grid_shape, here: Point, target, window: int) -> tuple[int, int]:
    """Top-left corner of the window holding ``here`` and ``target``, centred on both."""
    corner = []
    for axis in range(2):
        size = min(window, grid_shape[axis])
        middle = (here[axis] + target[axis]) / 2
        low = int(round(middle - (size - 1) / 2))
        corner.append(min(max(low, 0), grid_shape[axis] - size))
    return corner[0], corner[1]


def candidates(grid, corner, window: int, here: Point, target, count: int, movement) -> list:
    """The ``count`` cells of the window nearest ``target`` (map coordinates) that a path inside
    the window joins to ``here``, not ``here``. A flood, not a plan: a pass goal cut off within
    its window (a maze's next corridor) is one that no network could walk to."""
    r0, c0 = corner
    view = grid[r0 : r0 + window, c0 : c0 + window]
    joined = reachable(view, (here[0] - r0, here[1] - c0), movement=movement)
    free = np.array(sorted(joined), dtype=int).reshape(-1, 2) + (r0, c0)
    order = np.argsort(np.hypot(free[:, 0] - target[0], free[:, 1] - target[1]), kind="stable")
    cells = [tuple(int(v) for v in free[i]) for i in order[: count + 1]]
    return [c for c in cells if c != tuple(here)][:count]


def window_walk(prediction, view, start: Point, goal: Point, movement: Movement, rounded=False, config=None):
    """Section 2.4's walk on one window's prediction. ``rounded`` (with no corner cutting,
    ``Movement.NONE``): the walk by the paper's rule, the one the network learnt, its corners
    rounded (``rounded_corners``), for a window whose every view sticks: a sharp output has no
    second way past a corner it cuts (``WindowsConfig.round_corners``)."""
    if not rounded:
        return reconstruct_path(prediction, view, start, goal, movement=movement)
    if movement is not Movement.NONE or not (config or WindowsConfig()).round_corners:
        return None
    path = reconstruct_path(prediction, view, start, goal, movement=Movement.PAPER)
    path = path and rounded_corners(path, view)
    return path if path and validate_path(view, path, start, goal, movement) else None


def walk_in_views(run: WindowRun, count: int, predict, walk) -> list:
    """``count`` walks in the views of ``config.symmetries`` in turn: ``predict(missing,
    symmetry)`` gives a prediction for each task not yet walked (one predictor call), and
    ``walk(i, prediction, rounded)`` a path or None; then, for the tasks every view left stuck,
    the rounded walk (``window_walk``) of each of their predictions in turn. The one fallback
    order of every step."""
    found = [None] * count
    seen = [[] for _ in range(count)]  # each task's predictions, for the rounded walk
    for symmetry in run.config.symmetries:
        missing = [i for i, path in enumerate(found) if path is None]
        if not missing:
            break
        for i, prediction in zip(missing, predict(missing, symmetry), strict=True):
            seen[i].append(prediction)
            found[i] = walk(i, prediction, False)
    for i in [i for i, path in enumerate(found) if path is None]:
        for prediction in seen[i]:
            found[i] = walk(i, prediction, True)
            if found[i] is not None:
                break
    return found


def window_path(run: WindowRun, grid, corner, here: Point, target: Point, level: Level):
    """The network's path from ``here`` to ``target`` inside the window at ``corner``, or None."""
    return window_paths(run, grid, [(corner, here, target)], level)[0]


def window_paths(run: WindowRun, grid, legs, level: Level) -> list:
    """``window_path`` of each (corner, here, target) leg, the legs' windows as one batch per
    view (``walk_in_views``)."""
    local = []
    for (r0, c0), here, target in legs:
        view = grid[r0 : r0 + run.window, c0 : c0 + run.window]
        local.append((view, (here[0] - r0, here[1] - c0), (target[0] - r0, target[1] - c0)))

    def predict(missing, symmetry):  # the legs' windows as one batch
        return run.predict_many([(local[i][0], [local[i][1]], local[i][2]) for i in missing], symmetry)

    def walk(i, prediction, rounded):
        return _walked(run, legs[i][0], local[i], prediction, level, rounded)

    return walk_in_views(run, len(legs), predict, walk)


def _walked(run: WindowRun, corner, local, prediction, level: Level, rounded=False):
    """One leg's walk (``window_walk``) in map coordinates, its output kept; or None."""
    view, local_start, local_goal = local
    path = window_walk(prediction, view, local_start, local_goal, run.movement, rounded, run.config)
    if path is None:
        return None
    r0, c0 = corner
    if level is Level.TOP:  # coarse levels' windows are in their own coordinates
        run.outputs.append(((r0, c0), prediction))
    return [(r + r0, c + c0) for r, c in path]
