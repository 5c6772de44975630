"""Three-dimensional grid worlds: the paper's "straightforward" extension (section 4) as the
journal version and the authors' release plan it (``train_path_planning_conv_3d.py``).

A map is an ``(n, n, n)`` ``uint8`` array indexed ``(z, row, col)``, z = 0 the floor, 1 = obstacle.
A cell has 26 neighbours: 6 face steps of length 1, 12 edge diagonals of sqrt 2 and 8 cube
diagonals of sqrt 3. A diagonal step is legal where some axis-by-axis ordering of it passes free
cells only (not in the paper: our choice, the rule that keeps a body out of every solid corner).
In one plane that is exactly section 2.2's rule: a diagonal is refused only between two diagonal
obstacles. numpy only, as ``repro.core.grid``: a device imports it without TensorFlow.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from repro.files import InputError

Point3 = tuple[int, int, int]


def _orderings(move: Point3) -> tuple[tuple[Point3, ...], ...]:
    """For each order in which a diagonal ``move``'s axes can be stepped one at a time, the
    intermediate offsets it passes (one for an edge diagonal, two for a cube diagonal)."""
    axes = [i for i in range(3) if move[i]]
    routes = set()
    for order in itertools.permutations(axes):
        offset, passed = [0, 0, 0], []
        for axis in order[:-1]:
            offset[axis] = move[axis]
            passed.append(tuple(offset))
        routes.add(tuple(passed))
    return tuple(sorted(routes))


# The 26-neighbourhood in a fixed order (z, then row, then col, each -1, 0, 1): A* and the walk
# both iterate in it, so every tie between equally good moves is broken the same way.
MOVES3: tuple[Point3, ...] = tuple(m for m in itertools.product((-1, 0, 1), repeat=3) if any(m))
# per move: (its kind: 1 face, 2 edge, 3 cube diagonal; the orderings' intermediate offsets)
_RULES = tuple((sum(map(abs, m)), _orderings(m)) for m in MOVES3)
STEP_LENGTHS = (0.0, 1.0, math.sqrt(2.0), math.sqrt(3.0))  # by the count of axes a step changes


def is_grid3d(grid) -> bool:
    """Whether ``grid`` is a (z, row, col) map: the planner's and the API's 3D branch. A ragged
    list is no 3D map (its own checks name it)."""
    try:
        return np.ndim(grid) == 3
    except ValueError:  # numpy's "inhomogeneous shape"
        return False


def check_grid3(grid) -> np.ndarray:
    """Return ``grid`` as an (n, m, k) uint8 0/1 array, or raise InputError naming the problem."""
    try:
        array = np.asarray(grid)
    except ValueError:
        raise InputError("a 3-D grid's layers and rows must all have the same length") from None
    if array.dtype == object or array.ndim != 3:
        raise InputError(f"a 3-D grid must be an array of shape (z, rows, cols), got shape {array.shape}")
    if array.size == 0:
        raise InputError("grid is empty")
    if not ((array == 0) | (array == 1)).all():
        raise InputError("grid must contain only 0 (free) and 1 (obstacle)")
    return array.astype(np.uint8, copy=False)


def check_point3(grid: np.ndarray, point, name: str) -> Point3:
    """``point`` as ``(z, row, col)`` ints, or an InputError if malformed, off the map or blocked."""
    try:
        values = tuple(point)
    except TypeError:
        values = ()
    if len(values) != 3 or not all(
        isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_) for v in values
    ):
        raise InputError(f"{name} must be a (z, row, col) triple of integers, got {point!r}")
    cell = tuple(int(v) for v in values)
    if not all(0 <= v < s for v, s in zip(cell, grid.shape)):
        shape = "x".join(str(s) for s in grid.shape)
        raise InputError(f"{name} {cell} is outside the {shape} grid")
    if grid[cell]:
        raise InputError(f"{name} {cell} is on an obstacle")
    return cell


def neighbours3(blocked, cell: Point3) -> list[tuple[Point3, int]]:
    """The free cells one legal step from ``cell``, each with the count of axes the step changes
    (1, 2 or 3), in the fixed order of ``MOVES3``: the one legal-move rule of A*, the flood and
    the walk in 3D. ``blocked``: the map as nested lists of 0/1 (``grid.tolist()``, fastest)."""
    depth, rows, cols = len(blocked), len(blocked[0]), len(blocked[0][0])
    z, r, c = cell
    out = []
    for (dz, dr, dc), (kind, routes) in zip(MOVES3, _RULES):
        nz, nr, nc = z + dz, r + dr, c + dc
        if not (0 <= nz < depth and 0 <= nr < rows and 0 <= nc < cols) or blocked[nz][nr][nc]:
            continue
        if kind == 1 or any(
            not any(blocked[z + oz][r + orow][c + oc] for oz, orow, oc in route) for route in routes
        ):
            out.append(((nz, nr, nc), kind))
    return out


def move_allowed3(grid: np.ndarray, a: Point3, b: Point3) -> bool:
    """Whether one step from free cell ``a`` to free neighbour ``b`` is legal."""
    move = tuple(int(q) - int(p) for p, q in zip(a, b))
    kind, routes = _RULES[MOVES3.index(move)]
    return kind == 1 or any(not any(grid[tuple(p + o for p, o in zip(a, off))] for off in r) for r in routes)


def path_length3(path) -> float:
    """Sum of step lengths along ``path`` (section 2.5's L, in 3D)."""
    return sum(math.dist(path[i], path[i + 1]) for i in range(len(path) - 1))


def octile3(a, b) -> float:
    """The length of a shortest path on an empty 3D grid: cube diagonals, then edge, then face."""
    d = sorted(abs(p - q) for p, q in zip(a, b))
    return d[0] * STEP_LENGTHS[3] + (d[1] - d[0]) * STEP_LENGTHS[2] + (d[2] - d[1])


def validate_path3(grid: np.ndarray, path, start, goal) -> bool:
    """Right ends, 26-connected steps, no obstacle, every diagonal legal by the ordering rule."""
    if not path or tuple(path[0]) != tuple(start) or tuple(path[-1]) != tuple(goal):
        return False
    for cell in path:
        if not all(0 <= v < s for v, s in zip(cell, grid.shape)) or grid[tuple(cell)]:
            return False
    for a, b in zip(path, path[1:]):
        if max(abs(p - q) for p, q in zip(a, b)) != 1 or not move_allowed3(grid, tuple(a), tuple(b)):
            return False
    return True


def encode3(grid: np.ndarray, starts, goal) -> np.ndarray:
    """The network input: float32 ``(z, rows, cols, 3)``, channels (obstacles, start(s), goal)."""
    x = np.zeros(grid.shape + (3,), dtype=np.float32)
    x[..., 0] = grid
    for cell in starts:
        x[tuple(cell) + (1,)] = 1.0
    x[tuple(goal) + (2,)] = 1.0
    return x
