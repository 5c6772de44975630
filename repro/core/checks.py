"""A map and its points as every entry point takes them (section 2.2's grid, and its 3D
extension): checked once, each problem said in one line (an ``InputError``), never a traceback.

Input, not the rules: the moves and the corner rule are ``repro.core.moves``, a map with its
moves ``repro.core.grid.Grid``. numpy only.
"""

from __future__ import annotations

import numpy as np

from repro.files import InputError

Point = tuple[int, ...]  # a cell: (row, col), or (z, row, col)
LAYOUTS = {2: "(row, col) pair", 3: "(z, row, col) triple"}


def dims_of(grid) -> int:
    """2 or 3: how many axes a map has (0 for what is no map at all; its own check names it)."""
    try:
        return int(np.ndim(grid))
    except ValueError:  # numpy's "inhomogeneous shape": a ragged list
        return 0


def check_grid(grid, dims: int | None = None) -> np.ndarray:
    """``grid`` as a 2-D or 3-D uint8 0/1 array (``dims`` to ask for one), or an InputError."""
    try:
        array = np.asarray(grid)
    except ValueError:  # numpy's "inhomogeneous shape": rows of different lengths
        raise InputError("grid rows must all have the same length") from None
    if array.dtype == object:
        raise InputError("grid must be an array of 0 and 1 numbers")
    if array.ndim not in ((dims,) if dims else (2, 3)):
        wanted = f"{dims}-D" if dims else "2-D (rows, cols) or 3-D (z, rows, cols)"
        raise InputError(f"grid must be {wanted}, got shape {array.shape}")
    if array.size == 0:
        raise InputError("grid is empty")
    if not ((array == 0) | (array == 1)).all():  # np.isin's set logic costs more on small maps
        raise InputError("grid must contain only 0 (free) and 1 (obstacle)")
    return array.astype(np.uint8, copy=False)


def _shown(value) -> str:
    """A point as a person wrote it: ``(2.9, 3.9)``, not ``(np.float64(2.9), ...)``."""
    if isinstance(value, np.ndarray):
        return repr(value.tolist())
    if isinstance(value, list | tuple):
        return "(" + ", ".join(_shown(v) for v in value) + ("," if len(value) == 1 else "") + ")"
    return repr(value.item() if isinstance(value, np.generic) else value)


def check_point(grid: np.ndarray, point, name: str) -> Point:
    """``point`` as a tuple of ints, one per axis of ``grid``, or an InputError if malformed, off
    the map or on an obstacle."""
    layout = LAYOUTS[grid.ndim]
    try:
        values = tuple(point)
    except TypeError:
        values = ()
    if len(values) != grid.ndim or not all(
        isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_) for v in values
    ):  # a float would be truncated to another cell without a word
        raise InputError(f"{name} must be a {layout} of integers, got {_shown(point)}")
    cell = tuple(int(v) for v in values)
    if not all(0 <= v < s for v, s in zip(cell, grid.shape)):
        raise InputError(f"{name} {cell} is outside the {'x'.join(map(str, grid.shape))} grid")
    if grid[cell]:
        raise InputError(f"{name} {cell} is on an obstacle")
    return cell


def check_points(grid: np.ndarray, points, name: str) -> list[Point]:
    """Points given as a list of tuples or an integer array of shape (k, dims), each checked."""
    dims = grid.ndim
    if isinstance(points, np.ndarray):
        if points.ndim != 2 or points.shape[1] != dims:
            raise InputError(
                f"{name}s must be an array of shape (k, {dims}), got shape {tuple(points.shape)}"
            )
        points = list(points)
    elif not isinstance(points, list | tuple):
        raise InputError(f"{name}s must be a list of {LAYOUTS[dims]}s, got {_shown(points)}")
    if len(points) == 0:
        raise InputError(f"give at least one {name}")
    return [check_point(grid, p, name) for p in points]
