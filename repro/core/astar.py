"""The A* oracle of sections 2.2 and 2.5: 8 moves, costs 1 and sqrt(2), Euclidean heuristic.

Pure Python with ``heapq`` on purpose: it is the baseline the paper times against the network,
and the ground truth of every training sample. It never imports TensorFlow.

Tie-breaking: most maps have several shortest paths, and the one A* returns is the training
target, so the rule is a named choice (``TIE_BREAKS``), optimal under both:

- ``"ours"`` (the default): the open list is ordered by ``(f, h, insertion count)``. Among nodes
  of equal f we expand the one nearer the goal (smaller h), which reaches the goal sooner;
  remaining ties go first-in, first-out. Its paths tend to follow the start-goal line.
- ``"authors"`` (not in the paper: the authors' release, read back from their outputs, see
  ``../shared/paper/NOTES.md``): cells are expanded in order of path cost alone, ties to the
  smaller (row, col). Their A* never moved a parent to a cheaper one, which made a few of its
  paths non-optimal; we keep the order and drop that bug. Costs are counted as (straight,
  diagonal) steps, so equal costs are equal exactly and the order never hangs on rounding.

Under both, neighbours are pushed in the fixed order of ``repro.core.grid.MOVES`` (N, NE, E, SE,
S, SW, W, NW), and a node's parent is fixed when it is first reached and changes only when a
strictly cheaper route is found.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np

from repro.config import OURS, TIE_BREAKS
from repro.core.budget import check
from repro.core.grid import Movement, Point, check_grid, check_point, neighbours

SQRT2 = math.sqrt(2.0)
# Costs are sums of 1 and sqrt(2); a route must be cheaper by more than rounding to win: the
# project's one tolerance on lengths (also what "optimal" means in every table).
EPSILON = OURS.length_tolerance


def euclidean(a: Point, b: Point) -> float:
    """The heuristic: admissible and consistent for 8-connected moves with sqrt(2) diagonals."""
    return math.hypot(a[0] - b[0], a[1] - b[1])


def path_length(path) -> float:
    """Sum of Euclidean step lengths along ``path`` (section 2.5, L)."""
    return sum(math.dist(path[i], path[i + 1]) for i in range(len(path) - 1))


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


def astar_search(
    grid, start, goal, *, movement: Movement | str = Movement.PAPER, tie_break: str = "ours"
) -> SearchResult:
    """A* from ``start`` to ``goal`` with the statistics the run-time study needs."""
    grid = check_grid(grid)
    start = check_point(grid, start, "start")
    goal = check_point(grid, goal, "goal")
    if check_tie_break(tie_break) == "authors":
        return _authors_search(grid, start, goal, Movement.parse(movement))
    rule = Movement.parse(movement)
    blocked = grid.tolist()  # list indexing is several times faster than numpy scalars
    clock = time.perf_counter()

    g = {start: 0.0}
    parent: dict[Point, Point] = {}
    closed: set[Point] = set()
    counter = 0
    h0 = euclidean(start, goal)
    heap = [(h0, h0, counter, start)]
    expanded = 0
    found = False
    while heap:
        _, _, _, node = heapq.heappop(heap)
        if node in closed:
            continue
        if node == goal:
            found = True
            break
        closed.add(node)
        expanded += 1
        if not expanded % 4096:
            check()  # the plan's time budget, where A* is a plan's fallback (repro.core.budget)
        base = g[node]
        for neighbour, diagonal in neighbours(blocked, node, rule):
            step = SQRT2 if diagonal else 1.0
            if neighbour in closed:
                continue
            cost = base + step
            if cost < g.get(neighbour, math.inf) - EPSILON:
                g[neighbour] = cost
                parent[neighbour] = node
                h = euclidean(neighbour, goal)
                counter += 1
                heapq.heappush(heap, (cost + h, h, counter, neighbour))
    seconds = time.perf_counter() - clock
    if not found:
        return SearchResult(None, math.inf, expanded, seconds)
    path = [goal]
    while path[-1] != start:
        path.append(parent[path[-1]])
    path.reverse()
    return SearchResult(path, g[goal], expanded, seconds)


def _authors_search(grid, start, goal, rule: Movement) -> SearchResult:
    """The ``"authors"`` tie-break: cells in order of path cost, ties to the smaller (row, col)."""
    clock = time.perf_counter()
    steps, parent, expanded = _uniform_cost(grid, start, rule, stop=goal)
    seconds = time.perf_counter() - clock
    if goal not in steps:
        return SearchResult(None, math.inf, expanded, seconds)
    path = [goal]
    while path[-1] != start:
        path.append(parent[path[-1]])
    path.reverse()
    return SearchResult(path, _cost(steps[goal]), expanded, seconds)


def _cost(steps: tuple[int, int]) -> float:
    return steps[0] + steps[1] * SQRT2


def _uniform_cost(grid, source, rule: Movement, stop=None):
    """Cells in order of path cost from ``source``, ties to the smaller (row, col), until ``stop``.

    A cost is the pair (straight steps, diagonal steps): sqrt(2) is irrational, so two routes
    cost the same exactly when their pairs are equal, and the float that orders the heap is
    computed from the pair alone (the same pair always gives the same float). Returns each
    reached cell's pair, each cell's parent (fixed when first reached, moved only to a strictly
    cheaper route) and the count of expanded cells.
    """
    blocked = grid.tolist()
    steps = {source: (0, 0)}
    parent: dict[Point, Point] = {}
    closed: set[Point] = set()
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
        straight, diagonal = steps[node]
        for neighbour, is_diagonal in neighbours(blocked, node, rule):
            reached = (straight, diagonal + 1) if is_diagonal else (straight + 1, diagonal)
            if neighbour in closed:
                continue
            cost = _cost(reached)
            known = steps.get(neighbour)
            if known is None or cost < _cost(known) - EPSILON:
                steps[neighbour] = reached
                parent[neighbour] = node
                heapq.heappush(heap, (cost, neighbour))  # equal costs: the smaller (row, col) first
    return steps, parent, len(closed)


def shortest_path_cells(grid, start, goal, *, movement: Movement | str = Movement.PAPER) -> np.ndarray:
    """The cells that lie on some shortest path from ``start`` to ``goal`` (bool map).

    A cell is on one exactly when its cost from the start and its cost to the goal add up to
    the optimum, counted in exact (straight, diagonal) pairs. A map has several shortest paths
    exactly when these cells outnumber the cells of one of them.
    """
    grid = check_grid(grid)
    start = check_point(grid, start, "start")
    goal = check_point(grid, goal, "goal")
    rule = Movement.parse(movement)
    from_start = _uniform_cost(grid, start, rule)[0]
    to_goal = _uniform_cost(grid, goal, rule)[0]
    cells = np.zeros(grid.shape, bool)
    best = from_start.get(goal)
    if best is None:
        return cells
    for cell, (straight, diagonal) in from_start.items():
        other = to_goal.get(cell)
        if other is not None and (straight + other[0], diagonal + other[1]) == best:
            cells[cell] = True
    return cells


def astar(
    grid, start, goal, *, movement: Movement | str = Movement.PAPER, tie_break: str = "ours"
) -> list[Point] | None:
    """The shortest path from ``start`` to ``goal`` inclusive, or None when unreachable."""
    return astar_search(grid, start, goal, movement=movement, tie_break=tie_break).path


def reachable(grid, source, *, movement: Movement | str = Movement.PAPER) -> set[Point]:
    """Every cell a path from ``source`` can reach under ``movement`` (a breadth-first flood).

    Moves are symmetric under every rule, so the set reached from the goal is the set of starts
    that can reach it: one flood answers "can this start reach the goal at all" for every start.
    """
    grid = check_grid(grid)
    source = check_point(grid, source, "goal")
    rule = Movement.parse(movement)
    blocked = grid.tolist()
    seen, frontier = {source}, [source]
    while frontier:
        following = []
        for cell in frontier:
            for neighbour, _ in neighbours(blocked, cell, rule):
                if neighbour not in seen:
                    seen.add(neighbour)
                    following.append(neighbour)
        frontier = following
    return seen
