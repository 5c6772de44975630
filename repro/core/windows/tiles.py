"""The exit search's graph (``repro.core.windows.search``, step 4 of ``repro.core.windows``):
the map cut into tiles, the free cells of each tile joined by legal moves inside it into
components, the components joined where a legal move leads from one to the other. numpy only.

Every path of the map is a walk through this graph and every walk of the graph a path of the
map, so the graph joins two cells exactly where the map does. The map is labelled once, every
tile at once (label propagation with pointer jumping, in numpy), and the search walks the
graph, not the cells: its cost grows with the map's area, not with the number of stations
times their boxes' area (issue 55: 20,000 floods on a 300 x 300 map with one long wall).
Not in the paper: our choice, for maps past the window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repro.core.budget import check
from repro.core.grid import MOVES, Movement, Point, octile
from repro.core.windows.graph_search import graph_search, walked_back

BLOCKED = np.iinfo(np.int64).max  # a blocked cell's label: larger than any cell's index


def legal_moves(grid: np.ndarray, step: Point, movement: Movement):
    """Where one ``step`` is legal: ``(source, target, legal)``, the two slices of the map
    (each cell of ``source`` steps to the same place in ``target``) and the mask over them."""
    dr, dc = step
    rows, cols = grid.shape
    source = (slice(max(0, -dr), rows - max(0, dr)), slice(max(0, -dc), cols - max(0, dc)))
    target = (slice(max(0, dr), rows - max(0, -dr)), slice(max(0, dc), cols - max(0, -dc)))
    free = grid == 0
    legal = free[source] & free[target]
    if dr and dc:  # the cells beside the step in its row and in its column
        legal &= movement.allows_all(grid[source[0], target[1]], grid[target[0], source[1]])
    return source, target, legal


def _same_tile(length: int, shift: int, tile: int, part: slice) -> np.ndarray:
    """Along one axis, whether index i of ``part`` and i + ``shift`` lie in one tile."""
    index = np.arange(length)[part]
    return index // tile == (index + shift) // tile


class Crossings:
    """The moves from one component to another, sorted by the component they leave."""

    def __init__(self, origin: np.ndarray, following: np.ndarray, entered: np.ndarray, cols: int):
        self.origin, self.cols = origin, cols
        self.following, self.entered = following.tolist(), entered.tolist()

    def of(self, component: int):
        """(next component, flat index of the cell entered) of each move leaving ``component``."""
        lo, hi = np.searchsorted(self.origin, [component, component + 1])
        return zip(self.following[lo:hi], self.entered[lo:hi], strict=True)

    def cell(self, flat: int) -> Point:
        return divmod(flat, self.cols)


@dataclass(frozen=True)
class TileGraph:
    """Components of the tiles of side ``tile`` and the moves between them."""

    tile: int
    labels: np.ndarray  # each free cell's component: the flat index of its first cell; BLOCKED
    crossings: Crossings  # the moves that leave a component for another, one per pair
    centres: dict  # component -> its cells' mean (row, col): where the search measures from


def tile_steps(grid: np.ndarray, tile: int, movement: Movement) -> list:
    """Per move of ``MOVES``: its source and target slices, where it is legal inside one tile,
    and where it is legal from one tile into another."""
    rows, cols = grid.shape
    steps = []
    for step in MOVES[2]:
        source, target, legal = legal_moves(grid, step, movement)
        inside = np.outer(
            _same_tile(rows, step[0], tile, source[0]), _same_tile(cols, step[1], tile, source[1])
        )
        steps.append((source, target, legal & inside, legal & ~inside))
    return steps


def component_labels(grid, tile: int, movement, steps=None) -> np.ndarray:
    """Each free cell's component inside its tile (a tile as large as the map: the map's own
    components), named by the flat index of its first cell; BLOCKED for a blocked cell. The
    components' flood, every tile at once: each label the least of its neighbours' in the tile,
    and pointer jumping (a label's own label is as small or smaller, in the same component)."""
    grid = np.asarray(grid, dtype=np.uint8)
    movement = Movement.parse(movement) if movement.__class__ is not Movement else movement
    rows, cols = grid.shape
    steps = steps or tile_steps(grid, tile, movement)
    labels = np.where(grid == 0, np.arange(rows * cols, dtype=np.int64).reshape(rows, cols), BLOCKED)
    flat = labels.reshape(-1)
    free = np.flatnonzero(flat != BLOCKED)
    while True:
        check()  # the plan's time budget (repro.core.budget)
        before = flat[free].copy()
        for source, target, within, _ in steps:
            np.minimum(labels[source], np.where(within, labels[target], BLOCKED), out=labels[source])
        while True:
            jumped = flat[flat[free]]
            if np.array_equal(jumped, flat[free]):
                break
            flat[free] = jumped
        if np.array_equal(before, flat[free]):
            return labels


def tile_graph(grid: np.ndarray, tile: int, movement: Movement) -> TileGraph:
    """Label every tile's components and join them (``TileGraph``)."""
    grid = np.asarray(grid, dtype=np.uint8)
    rows, cols = grid.shape
    steps = tile_steps(grid, tile, movement)
    labels = component_labels(grid, tile, movement, steps)
    flat = labels.reshape(-1)
    free = np.flatnonzero(flat != BLOCKED)
    index = np.arange(rows * cols, dtype=np.int64).reshape(rows, cols)
    left = np.concatenate([index[source][across] for source, _, _, across in steps])
    entered = np.concatenate([index[target][across] for _, target, _, across in steps])
    pairs = np.stack([flat[left], flat[entered]], axis=1)
    _, first = np.unique(pairs, axis=0, return_index=True)  # one crossing per pair of components
    order = first[np.argsort(pairs[first, 0], kind="stable")]
    crossings = Crossings(pairs[order, 0], pairs[order, 1], entered[order], cols)
    roots, inverse, counts = np.unique(flat[free], return_inverse=True, return_counts=True)
    cell_rows, cell_cols = np.divmod(free, cols)
    mean_rows = np.bincount(inverse, weights=cell_rows) / counts
    mean_cols = np.bincount(inverse, weights=cell_cols) / counts
    centres = {int(r): (float(y), float(x)) for r, y, x in zip(roots, mean_rows, mean_cols, strict=True)}
    return TileGraph(tile, labels, crossings, centres)


def search_chain(grid, start: Point, goal: Point, tile: int, movement) -> list | None:
    """Stations from ``start`` to ``goal``: after ``start``, the first cell of each component the
    graph's shortest walk enters, then ``goal``; None where no path joins them. Consecutive
    stations are joined inside one tile and the step out of it (a tile and one cell apart at most)."""
    movement = Movement.parse(movement) if movement.__class__ is not Movement else movement
    graph = tile_graph(grid, tile, movement)
    first, last = int(graph.labels[start]), int(graph.labels[goal])
    goal_centre = graph.centres[last]

    def edges(here):
        centre = graph.centres[here]
        for following, entered in graph.crossings.of(here):
            yield following, octile(centre, graph.centres[following]), entered

    reached = graph_search(first, last, edges, lambda c: octile(graph.centres[c], goal_centre))
    if reached is None:
        return None
    entries = [graph.crossings.cell(entered) for _, entered in walked_back(reached, last)[1:]]
    stations = [start, *entries]
    return stations + ([goal] if stations[-1] != goal else [])
