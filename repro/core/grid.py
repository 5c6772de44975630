"""Grid worlds of section 2.2: maps, points, the movement rule and the network encoding.

A map is an ``(n, m)`` ``uint8`` array, 1 = obstacle, and points are zero-indexed ``(row, col)``.
This module is numpy only: an embedded planner imports it without TensorFlow.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from repro.files import InputError

Point = tuple[int, int]

# The 8-neighbourhood in a fixed order. A* and the reconstruction both iterate in this order,
# so every tie between equally good moves is broken the same way on every run.
MOVES: tuple[Point, ...] = ((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1))


class Movement(StrEnum):
    """Which diagonal steps are legal: the one movement rule of A*, the walk and validation."""

    PAPER = "paper"  # section 2.2: refused only in the squeeze between two diagonal obstacles
    NONE = "none"  # no corner cutting: both side cells free (MovingAI's rule)
    # Every diagonal: it measures the length of a drawn path map, where every cell off the
    # path counts as blocked.
    ANY = "any"

    @classmethod
    def parse(cls, name) -> Movement:
        try:
            return cls(name)
        except ValueError:
            names = ", ".join(m.value for m in cls)
            raise InputError(f"movement rule must be one of {names}, got {name!r}") from None

    def allows(self, side1, side2) -> bool:
        """Whether a diagonal step is legal given the two cells beside it (1 = obstacle)."""
        if self is Movement.PAPER:
            return not (side1 and side2)
        if self is Movement.NONE:
            return not (side1 or side2)
        return True

    def allows_all(self, side1: np.ndarray, side2: np.ndarray) -> np.ndarray:
        """``allows`` over arrays of side cells at once (the exit search's labelling)."""
        side1, side2 = side1.astype(bool), side2.astype(bool)
        if self is Movement.PAPER:
            return ~(side1 & side2)
        if self is Movement.NONE:
            return ~(side1 | side2)
        return np.ones(side1.shape, bool)


def check_grid(grid) -> np.ndarray:
    """Return ``grid`` as a 2-D uint8 0/1 array, or raise ValueError naming the problem."""
    try:
        array = np.asarray(grid)
    except ValueError:  # numpy's "inhomogeneous shape": rows of different lengths
        raise InputError("grid rows must all have the same length") from None
    if array.dtype == object:
        raise InputError("grid must be a 2-D array of 0 and 1 numbers")
    if array.ndim != 2:
        raise InputError(f"grid must be 2-D, got shape {array.shape}")
    if array.size == 0:
        raise InputError("grid is empty")
    if not ((array == 0) | (array == 1)).all():  # np.isin's set logic costs more on small maps
        raise InputError("grid must contain only 0 (free) and 1 (obstacle)")
    return array.astype(np.uint8, copy=False)


def check_point(grid: np.ndarray, point, name: str) -> Point:
    """Return ``point`` as ``(row, col)`` ints, or raise ValueError if off the map or blocked."""
    try:
        row, col = point
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a (row, col) pair of integers, got {_shown(point)}") from None
    if not all(isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_) for v in (row, col)):
        # a float would be truncated to another cell without a word
        raise InputError(f"{name} must be a (row, col) pair of integers, got {_shown(point)}")
    row, col = int(row), int(col)
    rows, cols = grid.shape
    if not (0 <= row < rows and 0 <= col < cols):
        raise InputError(f"{name} {(row, col)} is outside the {rows}x{cols} grid")
    if grid[row, col]:
        raise InputError(f"{name} {(row, col)} is on an obstacle")
    return row, col


def neighbours(blocked, cell: Point, movement: Movement = Movement.PAPER) -> list[tuple[Point, bool]]:
    """The free cells one legal step from ``cell``, each with whether the step is diagonal, in the
    fixed order of ``MOVES``: the one legal-move rule of A*, the flood, the walk, the windows'
    search and coarse map. ``blocked``: the map as rows of 0/1 (a list of lists is fastest)."""
    allows = movement.allows if movement.__class__ is Movement else Movement.parse(movement).allows
    rows, cols = len(blocked), len(blocked[0])
    r, c = cell
    out = []
    for dr, dc in MOVES:
        nr, nc = r + dr, c + dc
        if 0 <= nr < rows and 0 <= nc < cols and not blocked[nr][nc]:
            diagonal = bool(dr and dc)
            if not diagonal or allows(blocked[r][nc], blocked[nr][c]):
                out.append(((nr, nc), diagonal))
    return out


def _shown(value) -> str:
    """A point as a person wrote it: ``(2.9, 3.9)``, not ``(np.float64(2.9), ...)``."""
    if isinstance(value, np.ndarray):
        return repr(value.tolist())
    if isinstance(value, list | tuple):
        return "(" + ", ".join(_shown(v) for v in value) + ("," if len(value) == 1 else "") + ")"
    return repr(value.item() if isinstance(value, np.generic) else value)


def check_points(grid: np.ndarray, points, name: str) -> list[Point]:
    """Points given as a list of pairs or an integer array of shape (k, 2), each checked."""
    if isinstance(points, np.ndarray):
        if points.ndim != 2 or points.shape[1] != 2:
            raise InputError(f"{name}s must be an array of shape (k, 2), got shape {tuple(points.shape)}")
        points = list(points)
    elif not isinstance(points, list | tuple):
        raise InputError(f"{name}s must be a list of (row, col) pairs, got {_shown(points)}")
    if len(points) == 0:
        raise InputError(f"give at least one {name}")
    return [check_point(grid, p, name) for p in points]


def move_allowed(grid: np.ndarray, a: Point, b: Point, movement: Movement = Movement.PAPER) -> bool:
    """Whether one step from free cell ``a`` to free neighbour ``b`` is legal."""
    if a[0] == b[0] or a[1] == b[1]:
        return True
    if movement.__class__ is not Movement:  # a name from a caller; the walk passes the member
        movement = Movement.parse(movement)
    return movement.allows(grid[a[0], b[1]], grid[b[0], a[1]])


def encode(grid: np.ndarray, starts, goal) -> np.ndarray:
    """The network input: float32 ``(n, m, 3)``, channels (obstacles, start(s), goal(s)).

    ``goal`` is one ``(row, col)`` or, for the journal's one-to-many direction, several."""
    x = np.zeros(grid.shape + (3,), dtype=np.float32)
    x[..., 0] = grid
    for row, col in starts:
        x[row, col, 1] = 1.0
    for row, col in np.asarray(goal, dtype=np.int64).reshape(-1, 2):
        x[row, col, 2] = 1.0
    return x


def encode_batch(maps: np.ndarray, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Vectorised ``encode`` for a dataset: maps (M,n,n), starts (M,k,2), goals (M,2) or (M,j,2).

    A point of (-1, -1) is padding (a map with fewer starts or goals than k) and is left out.
    3-D maps (M,n,n,n) take (z, row, col) points the same way (``repro.core.grid3d``).
    """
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
