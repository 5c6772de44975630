"""Independent oracles for the tests: scipy's Dijkstra on the grid graph, and a path checker.

Neither uses the package's own movement rule or validation, so a bug there cannot hide itself.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra


def dijkstra_costs(grid: np.ndarray, start, corner_cutting: str = "paper") -> np.ndarray:
    """Shortest cost from ``start`` to every cell (inf where unreachable or blocked)."""
    rows, cols = grid.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    sources, targets, weights = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        for r in range(rows):
            for c in range(cols):
                nr, nc = r + dr, c + dc
                if not (0 <= nr < rows and 0 <= nc < cols) or grid[r, c] or grid[nr, nc]:
                    continue
                if dr and dc:
                    sides = (grid[r, nc], grid[nr, c])
                    if all(sides) if corner_cutting == "paper" else any(sides):
                        continue
                sources.append(index[r, c])
                targets.append(index[nr, nc])
                weights.append(math.sqrt(2) if dr and dc else 1.0)
    graph = coo_matrix((weights, (sources, targets)), shape=(rows * cols, rows * cols)).tocsr()
    costs = dijkstra(graph, directed=False, indices=index[start])
    return costs.reshape(rows, cols)


def is_legal_path(grid: np.ndarray, path, start, goal) -> bool:
    """Written from section 2.2 alone: right ends, king steps on free cells, no diagonal squeeze."""
    rows, cols = len(grid), len(grid[0])
    cells = [(int(r), int(c)) for r, c in path]
    if not cells or cells[0] != tuple(start) or cells[-1] != tuple(goal):
        return False
    if any(not (0 <= r < rows and 0 <= c < cols) or grid[r][c] for r, c in cells):
        return False
    for (r0, c0), (r1, c1) in zip(cells, cells[1:]):
        dr, dc = r1 - r0, c1 - c0
        if (dr, dc) == (0, 0) or abs(dr) > 1 or abs(dc) > 1:
            return False
        if dr and dc and grid[r0][c1] and grid[r1][c0]:  # between two diagonal obstacles
            return False
    return True
