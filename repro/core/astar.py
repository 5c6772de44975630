"""The A* oracle of sections 2.2 and 2.5: 8 moves, costs 1 and sqrt(2), Euclidean heuristic.

Pure Python with ``heapq`` on purpose: it is the baseline the paper times against the network,
and the ground truth of every training sample. It never imports TensorFlow.

Tie-breaking (deterministic): the open list is ordered by ``(f, h, insertion count)``. Among
nodes of equal f we expand the one nearer the goal (smaller h), which reaches the goal sooner;
remaining ties go first-in, first-out. Neighbours are pushed in the fixed order of
``repro.core.grid.MOVES`` (N, NE, E, SE, S, SW, W, NW), and a node's parent changes only when a
strictly cheaper route is found.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

from repro.config import OURS
from repro.core.grid import MOVES, Movement, Point, check_grid, check_point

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


def astar_search(grid, start, goal, *, movement: Movement | str = Movement.PAPER) -> SearchResult:
    """A* from ``start`` to ``goal`` with the statistics the run-time study needs."""
    grid = check_grid(grid)
    start = check_point(grid, start, "start")
    goal = check_point(grid, goal, "goal")
    allows = Movement.parse(movement).allows  # bound once: the loop below is the hot path
    rows, cols = grid.shape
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
        r, c = node
        base = g[node]
        for dr, dc in MOVES:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < rows and 0 <= nc < cols) or blocked[nr][nc]:
                continue
            if dr and dc:
                if not allows(blocked[r][nc], blocked[nr][c]):
                    continue
                step = SQRT2
            else:
                step = 1.0
            neighbour = (nr, nc)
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


def astar(grid, start, goal, *, movement: Movement | str = Movement.PAPER) -> list[Point] | None:
    """The shortest path from ``start`` to ``goal`` inclusive, or None when unreachable."""
    return astar_search(grid, start, goal, movement=movement).path


def reachable(grid, source, *, movement: Movement | str = Movement.PAPER) -> set[Point]:
    """Every cell a path from ``source`` can reach under ``movement`` (a breadth-first flood).

    Moves are symmetric under every rule, so the set reached from the goal is the set of starts
    that can reach it: one flood answers "can this start reach the goal at all" for every start.
    """
    grid = check_grid(grid)
    source = check_point(grid, source, "goal")
    allows = Movement.parse(movement).allows
    rows, cols = grid.shape
    blocked = grid.tolist()
    seen, frontier = {source}, [source]
    while frontier:
        following = []
        for r, c in frontier:
            for dr, dc in MOVES:
                nr, nc = r + dr, c + dc
                if not (0 <= nr < rows and 0 <= nc < cols) or blocked[nr][nc] or (nr, nc) in seen:
                    continue
                if dr and dc and not allows(blocked[r][nc], blocked[nr][c]):
                    continue
                seen.add((nr, nc))
                following.append((nr, nc))
        frontier = following
    return seen
