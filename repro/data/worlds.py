"""Large test maps for ``make bench-scale`` (not in the paper: issue 18's map families).

Section 2.2's maps are at most 20 x 20. These families reach 256 x 256 and look like the grids a
robot meets: empty and open ground, i.i.d. obstacles at a chosen density, rooms joined by doors,
and mazes with corridors 2 and 1 cells wide (issue 29's user-map suite). Each maker
takes the map's own ``numpy.random.Generator``; each task is (map, start, goal), the goal
reachable (checked with A*, which the benchmark runs anyway).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from repro.config import PAPER
from repro.core.astar import astar
from repro.data.grids import random_map, repair_forbidden, sample_pair


def random_density(n: int, rng: np.random.Generator, low: float = 0.2, high: float = 0.3) -> np.ndarray:
    """i.i.d. obstacles at a density drawn from [low, high], repaired like section 2.2's maps."""
    return repair_forbidden((rng.random((n, n)) < rng.uniform(low, high)).astype(np.uint8), rng)


def rooms(
    n: int, rng: np.random.Generator, room: int = 8, door: int = 2, clutter: float = 0.05
) -> np.ndarray:
    """Square rooms of about ``room`` cells behind walls one cell thick, each wall to a
    neighbouring room with one door ``door`` cells wide at a random place, a little clutter."""
    grid = (rng.random((n, n)) < clutter).astype(np.uint8)
    lines = list(range(room, n - 1, room + 1))
    for wall in lines:
        grid[wall, :] = 1
        grid[:, wall] = 1
    edges = [0, *(w + 1 for w in lines), n + 1]  # first free index of each band of rooms
    bands = [(a, b - 1) for a, b in zip(edges, edges[1:])]  # [low, wall or past the map)
    for wall in lines:
        for low, high in bands:
            high = min(high, n)
            if high - low < door:
                continue
            at = int(rng.integers(low, high - door + 1))
            grid[wall, at : at + door] = 0  # a door through the horizontal wall
            at = int(rng.integers(low, high - door + 1))
            grid[at : at + door, wall] = 0  # and one through the vertical wall
    return repair_forbidden(grid, rng)


def maze(n: int, rng: np.random.Generator, corridor: int = 2) -> np.ndarray:
    """A perfect maze (depth-first carving) with corridors ``corridor`` cells wide, walls one cell."""
    period = corridor + 1
    cells = max(1, (n - 1) // period)
    grid = np.ones((n, n), np.uint8)

    def carve(r: int, c: int) -> None:
        top, left = 1 + r * period, 1 + c * period
        grid[top : top + corridor, left : left + corridor] = 0

    seen = np.zeros((cells, cells), bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    carve(0, 0)
    while stack:
        r, c = stack[-1]
        steps = [(dr, dc) for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))]
        steps = [
            (dr, dc)
            for dr, dc in steps
            if 0 <= r + dr < cells and 0 <= c + dc < cells and not seen[r + dr, c + dc]
        ]
        if not steps:
            stack.pop()
            continue
        dr, dc = steps[int(rng.integers(len(steps)))]
        nr, nc = r + dr, c + dc
        seen[nr, nc] = True
        carve(nr, nc)
        # open the wall between the two cells
        top, left = 1 + min(r, nr) * period, 1 + min(c, nc) * period
        if dr:
            grid[top + corridor, left : left + corridor] = 0
        else:
            grid[top : top + corridor, left + corridor] = 0
        stack.append((nr, nc))
    return grid


def long_wall(n: int, rng: np.random.Generator) -> np.ndarray:
    """One wall across the middle row, its gap the last two cells (issue 55: the map that made
    the exit search flood 20,000 boxes); the same map for every draw."""
    grid = np.zeros((n, n), np.uint8)
    grid[n // 2, : n - 2] = 1
    return grid


def _wall_ends(grid: np.ndarray, rng: np.random.Generator):
    """The two corners on the side the gap is not: the path runs the wall's whole length twice."""
    return (0, 0), (len(grid) - 1, 0)


def _corners(grid: np.ndarray, rng: np.random.Generator):
    """Opposite corners, one diagonal or the other, both freed."""
    n = len(grid) - 1
    pair = [((0, 0), (n, n)), ((0, n), (n, 0))][int(rng.integers(2))]
    for r, c in pair:
        grid[r, c] = 0
    return pair


def _far_pair(grid: np.ndarray, rng: np.random.Generator):
    """A uniform free pair at least half the map apart (long routes are the point here)."""
    return sample_pair(grid, rng, len(grid) / 2)


def _paper_pair(grid: np.ndarray, rng: np.random.Generator):
    return sample_pair(grid, rng, PAPER.min_start_goal_distance)


# name -> (map maker, start/goal placement); the placement may free the cells it picks.
FAMILIES: dict[str, tuple[Callable, Callable]] = {
    "empty, opposite corners": (lambda n, rng: np.zeros((n, n), np.uint8), _corners),
    "open ground 5%, opposite corners": (lambda n, rng: random_density(n, rng, 0.05, 0.05), _corners),
    "text generator, pairs >= 5 apart": (lambda n, rng: random_map(n, rng), _paper_pair),
    "density 0.2-0.3, opposite corners": (random_density, _corners),
    "rooms, pairs >= n/2 apart": (rooms, _far_pair),
    "mazes 2 wide, pairs >= n/2 apart": (maze, _far_pair),
    "mazes 1 wide, pairs >= n/2 apart": (lambda n, rng: maze(n, rng, corridor=1), _far_pair),
}


# A robot's map at full size (``make bench-scale``'s last rows, issue 55): drawn at one size each.
ROBOT_FAMILIES: dict[str, tuple[Callable, Callable]] = {
    "one long wall, its gap at one end": (long_wall, _wall_ends),
}


def tasks(family: str, n: int, count: int, seed: int, movement="paper") -> list:
    """``count`` tasks (map, start, goal, A* path, A* seconds) of one family; draw i uses the
    seed (seed, n, i). The seconds are the whole pure-Python ``astar`` call."""
    make_map, place = {**FAMILIES, **ROBOT_FAMILIES}[family]
    out = []
    index = 0
    while len(out) < count:
        rng = np.random.default_rng((seed, n, index))
        index += 1
        grid = make_map(n, rng)
        pair = place(grid, rng)
        if pair is None:
            continue
        clock = time.perf_counter()
        optimum = astar(grid, pair[0], pair[1], movement=movement)
        seconds = time.perf_counter() - clock
        if optimum is not None:
            out.append((grid, pair[0], pair[1], optimum, seconds))
    return out
