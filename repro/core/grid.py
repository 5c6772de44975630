"""Grid worlds of section 2.2 and their 3D extension (section 4; the journal version and the
authors' release): maps, points, the network encoding, and ``Grid``, a map with its moves.

A map is a ``uint8`` array, 1 = obstacle: ``(rows, cols)`` in 2D, ``(z, rows, cols)`` in 3D with
z = 0 the floor. Points are zero-indexed tuples in the same order (checked by
``repro.core.checks``). The moves, their costs and the corner rule are written once for both
dimensions (``repro.core.moves``); ``Grid`` applies them to one map, and A*, the flood, the
walk and validation are written against it once.
numpy only: an embedded planner imports it without TensorFlow.
"""

from __future__ import annotations

import math

import numpy as np

from repro.core.checks import LAYOUTS, Point, check_grid, check_point, check_points, dims_of
from repro.core.moves import MOVES, ORDERS_EITHER, SIDES_BOTH, SIDES_EITHER, STEP_LENGTHS, Movement, rules

# the map and point checks live in repro.core.checks (input, not rules); named here too
__all__ = [
    "LAYOUTS",
    "MOVES",
    "STEP_LENGTHS",
    "Grid",
    "Movement",
    "Point",
    "check_grid",
    "check_point",
    "check_points",
    "dims_of",
]


def path_length(path) -> float:
    """Sum of Euclidean step lengths along ``path`` (section 2.5's L), in 2D or 3D."""
    return sum(math.dist(path[i], path[i + 1]) for i in range(len(path) - 1))


def octile(a, b) -> float:
    """The shortest path's length between two cells of an open grid: a lower bound on every map.
    In 2D max + (sqrt 2 - 1) min; in 3D cube diagonals, then edge ones, then face steps."""
    d = sorted((abs(p - q) for p, q in zip(a, b)), reverse=True)
    total = float(d[0])
    for k in range(1, len(d)):
        total += (STEP_LENGTHS[k + 1] - STEP_LENGTHS[k]) * d[k]
    return total


class Grid:
    """One map with its legal moves, built once: the neighbour rule of A*, the flood, the walk
    and validation (python-pathfinding's ``Grid.neighbors``, for both dimensions).

    The searches work on cell indices into the map padded by one obstacle cell on every side,
    in row-major order: a move is one integer offset, the border needs no test, and the order
    of indices is the order of (row, col) or (z, row, col) tuples, so a tie broken "to the
    smaller cell" is broken the same way. ``index`` and ``cell`` translate.
    """

    def __init__(self, grid, movement: Movement | str = Movement.PAPER):
        self.array = check_grid(grid)
        self.shape, self.dims = self.array.shape, self.array.ndim
        self.movement = Movement.parse(movement)
        padded = np.ones(tuple(s + 2 for s in self.shape), np.uint8)  # np.pad costs more
        padded[(slice(1, -1),) * self.dims] = self.array
        strides = [1]
        for side in padded.shape[:0:-1]:
            strides.insert(0, strides[0] * side)
        self.strides = tuple(strides)
        self.blocked = padded.tobytes()  # bytes: indexing gives an int, faster than numpy
        self.rules = rules(self.dims, self.movement, self.strides)
        self._rule_of = {offset: (mode, a, b) for offset, _, mode, a, b in self.rules}

    def index(self, cell) -> int:
        return sum((int(v) + 1) * s for v, s in zip(cell, self.strides))

    def coords(self, i: int) -> tuple[int, ...]:
        """An index's coordinates in the padded frame (each one more than the cell's)."""
        if self.dims == 2:
            return divmod(i, self.strides[0])
        z, rest = divmod(i, self.strides[0])
        return (z, *divmod(rest, self.strides[1]))

    def cell(self, i: int) -> Point:
        return tuple(v - 1 for v in self.coords(i))

    def steps(self, i: int) -> list[tuple[int, int]]:
        """The free cells one legal step from index ``i``, each with its kind (how many axes the
        step changes: 1 straight, 2 and 3 diagonal), in the fixed order of ``MOVES``: every tie
        between equally good moves is broken the same way on every run.

        The corner rule (``repro.core.moves.rules``) is written out for an edge diagonal's two
        side cells, the common case, for speed: A* is pure Python on purpose."""
        blocked, out = self.blocked, []
        for offset, kind, mode, a, b in self.rules:
            j = i + offset
            if blocked[j]:
                continue
            if mode == SIDES_EITHER:
                if blocked[i + a] and blocked[i + b]:
                    continue
            elif mode == SIDES_BOTH:
                if blocked[i + a] or blocked[i + b]:
                    continue
            elif mode and not self._orders_pass(i, mode, a):
                continue
            out.append((j, kind))
        return out

    def _orders_pass(self, i: int, mode: int, routes) -> bool:
        """A cube diagonal's rule from index ``i``: some order (the paper's) or every order free."""
        free = [not any(self.blocked[i + o] for o in route) for route in routes]
        return any(free) if mode == ORDERS_EITHER else all(free)

    def neighbours(self, cell) -> list[tuple[Point, int]]:
        """``steps`` in cells: the free cells one legal step from ``cell``, each with its kind."""
        return [(self.cell(j), kind) for j, kind in self.steps(self.index(cell))]

    def inside(self, cell) -> bool:
        return len(cell) == self.dims and all(0 <= v < s for v, s in zip(cell, self.shape))

    def stepped(self, i: int, j: int) -> bool:
        """Whether index ``j`` is one legal step from ``i`` (both free cells)."""
        rule = self._rule_of.get(j - i)
        if rule is None or self.blocked[j]:
            return False
        mode, a, b = rule
        if mode == SIDES_EITHER:
            return not (self.blocked[i + a] and self.blocked[i + b])
        if mode == SIDES_BOTH:
            return not (self.blocked[i + a] or self.blocked[i + b])
        return not mode or self._orders_pass(i, mode, a)

    def allowed(self, a, b) -> bool:
        """Whether one step from free cell ``a`` to free cell ``b`` is legal."""
        return self.stepped(self.index(a), self.index(b))

    def valid(self, path, start, goal) -> bool:
        """Right ends, cells on the map and free, each step one legal move (the corner rule)."""
        if not path or tuple(path[0]) != tuple(start) or tuple(path[-1]) != tuple(goal):
            return False
        if not all(self.inside(cell) and not self.array[tuple(cell)] for cell in path):
            return False
        indices = [self.index(cell) for cell in path]
        return all(self.stepped(i, j) for i, j in zip(indices, indices[1:]))


def as_grid(grid, movement: Movement | str = Movement.PAPER) -> Grid:
    """``grid`` as a ``Grid`` (one built already is used as it is, with its own movement rule)."""
    return grid if isinstance(grid, Grid) else Grid(grid, movement)


def validate_path(grid, path, start, goal, movement: Movement | str = Movement.PAPER) -> bool:
    """Whether ``path`` is a legal path from ``start`` to ``goal`` on ``grid`` (``Grid.valid``)."""
    return as_grid(grid, movement).valid(path, start, goal)


def encode(grid: np.ndarray, starts, goal) -> np.ndarray:
    """The network input: float32 ``grid.shape + (3,)``, channels (obstacles, start(s), goal(s)).

    ``goal`` is one point or, for the journal's one-to-many direction, several."""
    x = np.zeros(grid.shape + (3,), dtype=np.float32)
    x[..., 0] = grid
    for cell in starts:
        x[(*cell, 1)] = 1.0
    for cell in np.asarray(goal, dtype=np.int64).reshape(-1, grid.ndim):
        x[(*cell, 2)] = 1.0
    return x


def encode_batch(maps: np.ndarray, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Vectorised ``encode`` for a dataset: maps (M, ...), starts (M, k, dims), goals (M, dims) or
    (M, j, dims). A point of -1s is padding (a map with fewer starts or goals) and is left out."""
    dims = maps.ndim - 1
    x = np.zeros(maps.shape + (3,), dtype=np.float32)
    x[..., 0] = maps
    index = np.arange(len(maps))
    for channel, points in ((1, starts), (2, goals.reshape(len(maps), -1, dims))):
        for k in range(points.shape[1]):
            used = points[:, k, 0] >= 0
            x[(index[used], *points[used, k].T, channel)] = 1.0
    return x


def path_map(shape, path) -> np.ndarray:
    """A uint8 map with 1 on every cell of ``path``, start and goal included (2-D or 3-D)."""
    out = np.zeros(shape, dtype=np.uint8)
    for cell in path:
        out[tuple(cell)] = 1
    return out
