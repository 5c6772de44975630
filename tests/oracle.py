"""An independent shortest-path solver for the tests: scipy's Dijkstra on the grid graph."""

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
