"""A map generator fitted to the authors' released maps (an approximation; see NOTES.md).

Section 2.2 describes i.i.d. obstacles with p_o = 0.6, but the maps the authors released have
about 33% obstacles in short straight segments, with sparser and denser border rows. Their
generator is unpublished, so we fit a causal Markov mesh: each cell, in raster order, is an
obstacle with a probability that depends on its left, upper-left, upper and upper-right
neighbours and on whether its row and column are the first, second, middle, second-to-last or
last. Three of those neighbours and the cell form a 2x2 window, so the mesh reproduces the 2x2
window statistics, and the two forbidden diagonal patterns, which never occur in the released
maps, are never drawn. ``repro/data/released_fit.json`` holds the fitted tables, the start/goal
placement of single-path maps (``repro.data.placement``) and the matched generator's weights
(``repro.data.corridors``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from repro.files import InputError

FIT_FILE = Path(__file__).with_name("released_fit.json")
CLASSES = 5  # first, second, middle, second-to-last, last
MIN_COUNT = 20  # below this many observations a context falls back to the position-free table


def position_class(index: int, size: int) -> int:
    if index == 0:
        return 0
    if index == size - 1:
        return 4
    if index == 1:
        return 1
    if index == size - 2:
        return 3
    return 2


def _context(grid: np.ndarray, r: int, c: int) -> int:
    """4-bit code of the causal neighbours: left, up-left, up, up-right (off the map = free)."""
    cols = grid.shape[1]
    left = grid[r, c - 1] if c > 0 else 0
    up_left = grid[r - 1, c - 1] if r > 0 and c > 0 else 0
    up = grid[r - 1, c] if r > 0 else 0
    up_right = grid[r - 1, c + 1] if r > 0 and c + 1 < cols else 0
    return int(8 * left + 4 * up_left + 2 * up + up_right)


def fit(maps: np.ndarray) -> dict:
    """Obstacle counts per (row class, column class, context), and per context alone."""
    hits = np.zeros((CLASSES, CLASSES, 16))
    seen = np.zeros((CLASSES, CLASSES, 16))
    for grid in np.asarray(maps, dtype=np.uint8):
        rows, cols = grid.shape
        for r in range(rows):
            rc = position_class(r, rows)
            for c in range(cols):
                key = (rc, position_class(c, cols), _context(grid, r, c))
                seen[key] += 1
                hits[key] += grid[r, c]
    return {"hits": hits.tolist(), "seen": seen.tolist(), "maps": len(maps), "size": list(maps.shape[1:])}


def probabilities(table: dict) -> np.ndarray:
    hits, seen = np.asarray(table["hits"]), np.asarray(table["seen"])
    pooled = hits.sum(axis=(0, 1)) / np.maximum(1, seen.sum(axis=(0, 1)))
    local = hits / np.maximum(1, seen)
    p = np.where(seen >= MIN_COUNT, local, pooled[None, None, :])
    # The forbidden windows: (up-left, up, left) = (free, blocked, blocked) forces an obstacle,
    # (blocked, free, free) forces a free cell. Context bits: left 8, up-left 4, up 2.
    for context in range(16):
        left, up_left, up = (context >> 3) & 1, (context >> 2) & 1, (context >> 1) & 1
        if (up_left, up, left) == (0, 1, 1):
            p[..., context] = 1.0
        elif (up_left, up, left) == (1, 0, 0):
            p[..., context] = 0.0
    return p


# The two obstacle tables: "multi" is fitted on the authors' multi-path set (its three corner
# starts are always free, so its corners never hold an obstacle), "single" on their 10x10
# single-path maps, whose border and corner cells are blocked as often as in their generator.
TABLES = ("single", "multi")


def load_fit(path=FIT_FILE) -> dict:
    return json.loads(Path(path).read_text())


_TABLES: dict = {}


def table_for(kind: str) -> np.ndarray:
    if kind not in TABLES:
        raise InputError(f"released table must be one of {TABLES}, got {kind!r}")
    if kind not in _TABLES:
        _TABLES[kind] = probabilities(load_fit()[kind])
    return _TABLES[kind]


def forget_tables() -> None:
    """Drop the tables read so far (after a refit)."""
    _TABLES.clear()


def fitted(key: str) -> dict:
    """A fitted table read once: ``"placement"`` (``repro.data.placement``), the start/goal
    placement of single-path maps, or ``"corridors"`` (``repro.data.corridors``), the matched
    generator's acceptance weights."""
    if key not in _TABLES:
        table = load_fit()
        if key not in table:
            raise InputError(f"{FIT_FILE.name} has no {key!r} table: run repro fit-released")
        _TABLES[key] = table[key]
    return _TABLES[key]


def released_map(n: int, rng: np.random.Generator, table: np.ndarray | str = "multi") -> np.ndarray:
    """An n x n map drawn like the authors' maps, with the ``"single"`` or ``"multi"`` table."""
    if isinstance(table, str):
        table = table_for(table)
    grid = np.zeros((n, n), dtype=np.uint8)
    draws = rng.random((n, n))
    for r in range(n):
        rc = position_class(r, n)
        for c in range(n):
            grid[r, c] = draws[r, c] < table[rc, position_class(c, n), _context(grid, r, c)]
    return grid
