"""The A* oracle in three dimensions (section 4's extension, the release's 3D scripts): 26 moves
costing 1, sqrt 2 and sqrt 3, the Euclidean heuristic, the two tie-breaks of ``repro.core.astar``.

Pure Python with ``heapq``, as in 2D: it makes every 3D training target and is the baseline the
3D table times. A cost is counted as the triple (face, edge, cube steps): 1, sqrt 2 and sqrt 3
are independent over the rationals, so two routes cost the same exactly when their triples are
equal, and the float ordering the heap is computed from the triple alone.

- ``"ours"``: open list ordered by ``(f, h, insertion count)``, as in 2D;
- ``"authors"``: cells in order of path cost alone, ties to the smaller (z, row, col), the
  release's order extended by its first axis.

Neighbours are pushed in the fixed order of ``repro.core.grid3d.MOVES3``; a parent is fixed when
a cell is first reached and changes only for a strictly cheaper route.
"""

from __future__ import annotations

import heapq
import math

from repro.config import OURS
from repro.core.astar import SearchResult, check_tie_break
from repro.core.budget import check
from repro.core.grid3d import STEP_LENGTHS, Point3, check_grid3, check_point3, neighbours3

EPSILON = OURS.length_tolerance
_UNIT = ((0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1))  # a step's triple by the axes it changes


def _cost(steps) -> float:
    return steps[0] * STEP_LENGTHS[1] + steps[1] * STEP_LENGTHS[2] + steps[2] * STEP_LENGTHS[3]


def _added(steps, kind: int):
    unit = _UNIT[kind]
    return (steps[0] + unit[0], steps[1] + unit[1], steps[2] + unit[2])


def _path(parent, start, goal) -> list[Point3]:
    path = [goal]
    while path[-1] != start:
        path.append(parent[path[-1]])
    path.reverse()
    return path


def astar3d_search(grid, start, goal, *, tie_break: str = "authors") -> SearchResult:
    """A* from ``start`` to ``goal`` on a 3D map, with the statistics the run-time table needs."""
    import time

    grid = check_grid3(grid)
    start = check_point3(grid, start, "start")
    goal = check_point3(grid, goal, "goal")
    authors = check_tie_break(tie_break) == "authors"
    blocked = grid.tolist()
    clock = time.perf_counter()
    steps = {start: (0, 0, 0)}
    parent: dict[Point3, Point3] = {}
    closed: set[Point3] = set()
    counter = 0
    h0 = math.dist(start, goal)
    heap = [(0.0, start)] if authors else [(h0, h0, 0, start)]
    found = False
    while heap:
        node = heapq.heappop(heap)[-1]
        if node in closed:
            continue
        if node == goal:
            found = True
            break
        closed.add(node)
        if not len(closed) % 4096:
            check()  # the plan's time budget, where A* is a plan's fallback (repro.core.budget)
        here = steps[node]
        for neighbour, kind in neighbours3(blocked, node):
            if neighbour in closed:
                continue
            reached = _added(here, kind)
            cost = _cost(reached)
            known = steps.get(neighbour)
            if known is None or cost < _cost(known) - EPSILON:
                steps[neighbour] = reached
                parent[neighbour] = node
                if authors:  # equal costs: the smaller (z, row, col) first
                    heapq.heappush(heap, (cost, neighbour))
                else:
                    h = math.dist(neighbour, goal)
                    counter += 1
                    heapq.heappush(heap, (cost + h, h, counter, neighbour))
    seconds = time.perf_counter() - clock
    if not found:
        return SearchResult(None, math.inf, len(closed), seconds)
    return SearchResult(_path(parent, start, goal), _cost(steps[goal]), len(closed), seconds)


def astar3d(grid, start, goal, *, tie_break: str = "authors") -> list[Point3] | None:
    """The shortest 3D path from ``start`` to ``goal`` inclusive, or None when unreachable."""
    return astar3d_search(grid, start, goal, tie_break=tie_break).path


def reachable3(grid, source) -> set[Point3]:
    """Every cell a path from ``source`` reaches (moves are symmetric: also every cell that
    reaches it)."""
    grid = check_grid3(grid)
    source = check_point3(grid, source, "goal")
    blocked = grid.tolist()
    seen, frontier = {source}, [source]
    while frontier:
        following = []
        for cell in frontier:
            for neighbour, _ in neighbours3(blocked, cell):
                if neighbour not in seen:
                    seen.add(neighbour)
                    following.append(neighbour)
        frontier = following
    return seen
