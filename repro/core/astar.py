"""The A* oracle of sections 2.2 and 2.5, in 2D and in 3D (section 4's extension): the moves
of ``repro.core.moves`` (costs 1, sqrt 2 and sqrt 3), the Euclidean heuristic.

Pure Python with ``heapq`` on purpose: it is the baseline the paper times against the network,
and the ground truth of every training sample. It never imports TensorFlow. One search serves
both dimensions, written against ``repro.core.grid.Grid``.

Tie-breaking: most maps have several shortest paths, and the one A* returns is the training
target, so the rule is a named choice (``TIE_BREAKS``), optimal under both, and one default for
both dimensions (``Choices.astar_tie_break``):

- ``"ours"``: the open list is ordered by ``(f, h, insertion count)``. Among nodes of equal f we
  expand the one nearer the goal (smaller h), which reaches the goal sooner; remaining ties go
  first-in, first-out. Its paths tend to follow the start-goal line.
- ``"authors"`` (not in the paper: the authors' release, read back from their outputs, see
  ``../shared/paper/NOTES.md``): cells are expanded in order of path cost alone, ties to the
  smaller (row, col), in 3D the smaller (z, row, col). Their A* never moved a parent to a
  cheaper one, which made a few of its paths non-optimal; we keep the order and drop that bug.
  Costs are counted per kind of step (straight, edge and cube diagonal: 1, sqrt 2 and sqrt 3 are
  independent over the rationals), so equal costs are equal exactly and the order never hangs
  on rounding.

Under both, neighbours are pushed in the fixed order of ``MOVES``, and a node's parent is fixed
when it is first reached and changes only when a strictly cheaper route is found.
"""

from __future__ import annotations

import heapq
import math
import operator
import time
from dataclasses import dataclass

import numpy as np

from repro.config import OURS, TIE_BREAKS
from repro.core.budget import check
from repro.core.grid import STEP_LENGTHS, Grid, Movement, Point, as_grid, check_point, path_length

__all__ = ["EPSILON", "SearchResult", "astar", "astar_search", "path_length", "reachable"]

# Costs are sums of step lengths; a route must be cheaper by more than rounding to win: the
# project's one tolerance on lengths (also what "optimal" means in every table).
EPSILON = OURS.length_tolerance


@dataclass(frozen=True)
class SearchResult:
    """One A* search. ``path`` is None when the goal is unreachable."""

    path: list[Point] | None
    cost: float  # path length, math.inf when unreachable
    expanded: int  # nodes taken off the open list and expanded
    search_seconds: float  # the search alone, path reconstruction excluded (section 2.5)


def check_tie_break(tie_break: str) -> str:
    if tie_break not in TIE_BREAKS:
        raise ValueError(f"tie-break must be one of {', '.join(TIE_BREAKS)}, got {tie_break!r}")
    return tie_break


def _ends(world: Grid, start, goal) -> tuple[int, int]:
    return world.index(check_point(world.array, start, "start")), world.index(
        check_point(world.array, goal, "goal")
    )


def _path(world: Grid, parent: dict, source: int, target: int) -> list[Point]:
    path = [target]
    while path[-1] != source:
        path.append(parent[path[-1]])
    return [world.cell(i) for i in reversed(path)]


def astar_search(
    grid, start, goal, *, movement: Movement | str = Movement.PAPER, tie_break: str = OURS.astar_tie_break
) -> SearchResult:
    """A* from ``start`` to ``goal`` (2D or 3D) with the statistics the run-time study needs."""
    world = as_grid(grid, movement)
    source, target = _ends(world, start, goal)
    if check_tie_break(tie_break) == "authors":
        clock = time.perf_counter()
        counts, parent, expanded = _uniform_cost(world, source, stop=target)
        seconds = time.perf_counter() - clock
        if target not in counts:
            return SearchResult(None, math.inf, expanded, seconds)
        return SearchResult(_path(world, parent, source, target), _cost(counts[target]), expanded, seconds)
    steps, coords, dist = world.steps, world.coords, math.dist
    clock = time.perf_counter()
    aim = coords(target)
    g = {source: 0.0}
    parent: dict[int, int] = {}
    closed: set[int] = set()
    counter = 0
    h0 = dist(coords(source), aim)
    heap = [(h0, h0, counter, source)]
    found = False
    while heap:
        node = heapq.heappop(heap)[3]
        if node in closed:
            continue
        if node == target:
            found = True
            break
        closed.add(node)
        if not len(closed) % 4096:
            check()  # the plan's time budget, where A* is a plan's fallback (repro.core.budget)
        base = g[node]
        for neighbour, kind in steps(node):
            if neighbour in closed:
                continue
            cost = base + STEP_LENGTHS[kind]
            if cost < g.get(neighbour, math.inf) - EPSILON:
                g[neighbour] = cost
                parent[neighbour] = node
                h = dist(coords(neighbour), aim)
                counter += 1
                heapq.heappush(heap, (cost + h, h, counter, neighbour))
    seconds = time.perf_counter() - clock
    if not found:
        return SearchResult(None, math.inf, len(closed), seconds)
    return SearchResult(_path(world, parent, source, target), g[target], len(closed), seconds)


FIELD = 40  # bits a kind's count takes in a packed count (no map has 2**40 steps)


def _cost(packed: int) -> float:
    """A route's length from its packed count of steps of each kind (straight first)."""
    counts = []
    while packed:
        counts.append(packed & ((1 << FIELD) - 1))
        packed >>= FIELD
    return sum(map(operator.mul, counts, STEP_LENGTHS[1:]))


def _uniform_cost(world: Grid, source: int, stop: int | None = None):
    """Cells in order of path cost from index ``source``, ties to the smaller cell, until ``stop``.

    A cost is the count of steps of each kind, packed in one integer (``FIELD`` bits a kind): two
    routes cost the same exactly when their counts are equal, and the float that orders the heap
    is computed from the counts alone (the same counts always give the same float). Returns each
    reached index's packed count, each index's parent (fixed when first reached, moved only to a
    strictly cheaper route) and the count of expanded cells.
    """
    unit = [1 << (FIELD * k) for k in range(world.dims)]  # one step of each kind, packed
    counts = {source: 0}
    costs: dict[int, float] = {}  # each reached index's length (the source is closed first)
    lengths: dict[int, float] = {}  # a packed count's length, computed once
    parent: dict[int, int] = {}
    closed: set[int] = set()
    heap = [(0.0, source)]
    while heap:
        _, node = heapq.heappop(heap)
        if node in closed:
            continue
        if node == stop:
            break
        closed.add(node)
        if not len(closed) % 4096:
            check()
        here = counts[node]
        for neighbour, kind in world.steps(node):
            if neighbour in closed:
                continue
            reached = here + unit[kind - 1]
            cost = lengths.get(reached)
            if cost is None:
                cost = lengths[reached] = _cost(reached)
            if cost < costs.get(neighbour, math.inf) - EPSILON:
                counts[neighbour], costs[neighbour] = reached, cost
                parent[neighbour] = node
                heapq.heappush(heap, (cost, neighbour))  # equal costs: the smaller cell first
    return counts, parent, len(closed)


def shortest_path_cells(grid, start, goal, *, movement: Movement | str = Movement.PAPER) -> np.ndarray:
    """The cells that lie on some shortest path from ``start`` to ``goal`` (bool map).

    A cell is on one exactly when its cost from the start and its cost to the goal add up to
    the optimum, counted in exact step counts. A map has several shortest paths exactly when
    these cells outnumber the cells of one of them.
    """
    world = as_grid(grid, movement)
    source, target = _ends(world, start, goal)
    from_start = _uniform_cost(world, source)[0]
    to_goal = _uniform_cost(world, target)[0]
    cells = np.zeros(world.shape, bool)
    best = from_start.get(target)
    if best is None:
        return cells
    for index, counts in from_start.items():
        other = to_goal.get(index)
        if other is not None and counts + other == best:
            cells[world.cell(index)] = True
    return cells


def astar(
    grid, start, goal, *, movement: Movement | str = Movement.PAPER, tie_break: str = OURS.astar_tie_break
) -> list[Point] | None:
    """The shortest path from ``start`` to ``goal`` inclusive, or None when unreachable."""
    return astar_search(grid, start, goal, movement=movement, tie_break=tie_break).path


def reachable(grid, source, *, movement: Movement | str = Movement.PAPER) -> set[Point]:
    """Every cell a path from ``source`` can reach under ``movement`` (a breadth-first flood).

    Moves are symmetric under every rule, so the set reached from the goal is the set of starts
    that can reach it: one flood answers "can this start reach the goal at all" for every start.
    """
    world = as_grid(grid, movement)
    first = world.index(check_point(world.array, source, "goal"))
    seen, frontier = {first}, [first]
    while frontier:
        following = []
        for index in frontier:
            for neighbour, _ in world.steps(index):
                if neighbour not in seen:
                    seen.add(neighbour)
                    following.append(neighbour)
        frontier = following
    return {world.cell(i) for i in seen}
