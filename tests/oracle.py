"""Independent oracles for the tests: scipy's Dijkstra on the grid graph, and a path checker.

Neither uses the package's own movement rule or validation, so a bug there cannot hide itself.
``Oracle`` is a perfect network (A*'s paths as its output), to test what reads a network's output;
``oracle3d`` one for 3D maps, which answers each view as it is shown.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from repro.core.astar import astar
from repro.core.grid import path_map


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
                    if corner_cutting != "any" and (all(sides) if corner_cutting == "paper" else any(sides)):
                        continue
                sources.append(index[r, c])
                targets.append(index[nr, nc])
                weights.append(math.sqrt(2) if dr and dc else 1.0)
    graph = coo_matrix((weights, (sources, targets)), shape=(rows * cols, rows * cols)).tocsr()
    costs = dijkstra(graph, directed=False, indices=index[start])
    return costs.reshape(rows, cols)


def is_legal_path(grid: np.ndarray, path, start, goal, corner_cutting: str = "paper") -> bool:
    """Written from section 2.2 alone: right ends, king steps on free cells, no diagonal squeeze
    (``corner_cutting="none"``: no diagonal past any obstacle, MovingAI's rule)."""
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
        sides = (grid[r0][c1], grid[r1][c0]) if dr and dc else (0, 0)
        cut = {"paper": all(sides), "none": any(sides)}.get(corner_cutting, False)  # "any": none refused
        if cut:  # a squeeze, or a corner cut
            return False
    return True


class Oracle:
    """A perfect network: each map's output is the union of A*'s paths from its starts to its goal(s).

    It lets the tests check the stitching alone, whatever a trained network would predict.
    """

    def __init__(self, movement: str = "paper"):
        self.calls, self.movement = 0, movement

    def __call__(self, x: np.ndarray) -> np.ndarray:
        out = np.zeros(x.shape[:3], np.float32)
        for b, sample in enumerate(x):
            self.calls += 1
            grid = sample[..., 0].astype(np.uint8)
            goals = [tuple(int(v) for v in g) for g in np.argwhere(sample[..., 2] > 0)]
            for start in np.argwhere(sample[..., 1] > 0):
                for goal in goals:
                    path = astar(grid, tuple(int(v) for v in start), goal, movement=self.movement)
                    if path:
                        out[b] = np.maximum(out[b], path_map(grid.shape, path))
        return out


def blind(x: np.ndarray) -> np.ndarray:
    """A network that never finds anything."""
    return np.zeros(x.shape[:3], np.float32)


def windows_plan(grid, starts, goal, predictor, *, window=None, movement="paper", cleanup="none", **settings):
    """``plan_windows`` as the planner calls it: the window (the default's where None), the
    parsed corner rule and clean-up, and ``settings`` as a ``WindowsConfig``."""
    from repro.core.grid import Movement
    from repro.core.reconstruct import Cleanup
    from repro.core.windows import DEFAULT_WINDOW, WindowsConfig, plan_windows

    return plan_windows(
        grid,
        starts,
        goal,
        predictor,
        window=window or DEFAULT_WINDOW,
        config=WindowsConfig(**settings),
        cleanup=Cleanup.parse(cleanup),
        movement=Movement.parse(movement),
    )


def oracle3d(x, when=lambda start, goal: True):
    """A 3D network that draws the A* path of each map as it is shown, where ``when`` holds of that
    view's start and goal cells, and nothing elsewhere."""
    out = np.zeros(x.shape[:-1], np.float32)
    for i, shown in enumerate(x):
        grid = shown[..., 0].astype(np.uint8)
        start = tuple(int(v) for v in np.argwhere(shown[..., 1] > 0)[0])
        goal = tuple(int(v) for v in np.argwhere(shown[..., 2] > 0)[0])
        if when(start, goal):
            out[i] = path_map(grid.shape, astar(grid, start, goal, tie_break="authors"))
    return out


def legal3(grid: np.ndarray, a, b, rule: str = "paper") -> bool:
    """A king step in 3D, by the rule as the docs state it, written apart from the package: the
    target free, and some ordering of the step's axes, one axis at a time, on free cells only
    (``rule="none"``: every ordering; ``"any"``: the target alone)."""
    from itertools import permutations

    if grid[tuple(b)]:
        return False
    axes = [k for k in range(3) if a[k] != b[k]]
    clear_orders = []
    for order in permutations(axes):
        cell, clear = list(a), True
        for k in order:
            cell[k] = b[k]
            clear = clear and not grid[tuple(cell)]
        clear_orders.append(clear)
    return {"paper": any, "none": all}.get(rule, lambda _: True)(clear_orders)


def dijkstra_costs3(grid: np.ndarray, start, rule: str = "paper") -> np.ndarray:
    """Shortest cost from ``start`` to every cell of a 3D map (inf where unreachable), scipy's
    Dijkstra on the graph of ``legal3`` steps, each as long as its offset."""
    shape = grid.shape
    index = np.arange(grid.size).reshape(shape)
    sources, targets, weights = [], [], []
    offsets = [(dz, dr, dc) for dz in (-1, 0, 1) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dz or dr or dc]
    for cell in map(tuple, np.argwhere(grid == 0)):
        for offset in offsets:
            other = tuple(int(c + o) for c, o in zip(cell, offset))
            if all(0 <= v < n for v, n in zip(other, shape)) and legal3(grid, cell, other, rule):
                sources.append(index[cell])
                targets.append(index[other])
                weights.append(math.sqrt(sum(o * o for o in offset)))
    graph = coo_matrix((weights, (sources, targets)), shape=(grid.size, grid.size)).tocsr()
    return dijkstra(graph, indices=index[tuple(start)]).reshape(shape)


def authors_path3(grid: np.ndarray, start, goal):
    """The authors' tie-break by its statement, apart from the package: cells in order of path
    cost (counted in straight, face-diagonal and cube-diagonal steps, so equal sums are equal),
    ties to the smaller (z, row, col); a cell's parent fixed when first reached, moved only to a
    strictly cheaper route."""
    import heapq

    root2, root3 = math.sqrt(2), math.sqrt(3)
    steps, parent, done = {tuple(start): (0, 0, 0)}, {}, set()
    heap = [(0.0, tuple(start))]
    shape = grid.shape
    while heap:
        _, cell = heapq.heappop(heap)
        if cell in done:
            continue
        if cell == tuple(goal):
            break
        done.add(cell)
        for dz in (-1, 0, 1):
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    other = (cell[0] + dz, cell[1] + dr, cell[2] + dc)
                    moved = abs(dz) + abs(dr) + abs(dc)
                    if not moved or not all(0 <= v < n for v, n in zip(other, shape)) or other in done:
                        continue
                    if not legal3(grid, cell, other):
                        continue
                    count = list(steps[cell])
                    count[moved - 1] += 1
                    cost = count[0] + root2 * count[1] + root3 * count[2]
                    known = steps.get(other)
                    if known is None or cost < known[0] + root2 * known[1] + root3 * known[2] - 1e-9:
                        steps[other], parent[other] = tuple(count), cell
                        heapq.heappush(heap, (cost, other))
    if tuple(goal) not in steps:
        return None
    path = [tuple(goal)]
    while path[-1] != tuple(start):
        path.append(parent[path[-1]])
    return path[::-1]


def walk_oracle(prediction: np.ndarray, grid: np.ndarray, start, goal, cleanup: bool = False):
    """Section 2.4's two greedy walks, with the release's details and its clean-up, written from
    the text apart from the package, for 3D maps (its own ``legal3`` steps): obstacles masked, a
    visited cell set to 0, each walk bounded by the map's cell count, the neighbours tried z, then
    row, then col, each -1, 0, 1 (the first of equal scores wins), a walk stuck where no neighbour
    scores above 0, the walks joined as soon as one head is on or one legal step from the other
    walk. Returns the path or None."""
    values = np.where(grid.astype(bool), -np.inf, np.asarray(prediction, np.float64))
    forward, backward = [tuple(start)], [tuple(goal)]
    values[forward[0]] = values[backward[0]] = 0.0
    offsets = [m for m in np.ndindex(3, 3, 3) if m != (1, 1, 1)]

    def near(a, b):
        return a == b or (max(abs(p - q) for p, q in zip(a, b)) == 1 and legal3(grid, a, b))

    def meeting(head, other):
        return next((i for i, cell in enumerate(other) if near(head, cell)), None)

    def ended(path):
        if cleanup and path is not None:
            path = _without_zigzags(_without_loops(path), grid)
        return path

    met = meeting(forward[0], backward)
    if met is not None:
        return ended(forward + backward[met::-1])
    stuck = [False, False]
    for _ in range(grid.size):
        for side in (0, 1):
            walk, other = (forward, backward) if side == 0 else (backward, forward)
            if stuck[side]:
                continue
            here, best, score = walk[-1], None, 0.0
            for offset in offsets:
                cell = tuple(h + o - 1 for h, o in zip(here, offset))
                if all(0 <= v < n for v, n in zip(cell, grid.shape)) and legal3(grid, here, cell):
                    if values[cell] > score:
                        best, score = cell, values[cell]
            if best is None:
                stuck[side] = True
                continue
            values[best] = 0.0
            walk.append(best)
            met = meeting(best, other)
            if met is not None:
                joined = forward + backward[met::-1] if side == 0 else forward[: met + 1] + backward[::-1]
                return ended(joined)
        if all(stuck):
            return None
    return None


def _without_loops(path):
    out, i = [], 0
    while i < len(path):
        out.append(path[i])
        i = max(j for j, cell in enumerate(path) if cell == path[i]) + 1
    return out


def _without_zigzags(path, grid):
    path, changed = list(path), True
    while changed:
        changed, i = False, 1
        while i < len(path) - 1:
            a, b = path[i - 1], path[i + 1]
            if max(abs(p - q) for p, q in zip(a, b)) == 1 and legal3(grid, a, b):
                del path[i]
                changed = True
            else:
                i += 1
    return path


def ours_path(grid: np.ndarray, start, goal, rule: str = "paper"):
    """The "ours" tie-break of 2D A* by its statement, apart from the package: the open list
    ordered by (f, h, insertion count), the neighbours pushed N, NE, E, SE, S, SW, W, NW, a
    cell's parent fixed when first reached and moved only to a strictly cheaper route."""
    import heapq

    rows, cols = grid.shape
    order = ((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1))
    start, goal = tuple(start), tuple(goal)
    g, parent, closed, count = {start: 0.0}, {}, set(), 0
    h = math.dist(start, goal)
    heap = [(h, h, count, start)]
    while heap:
        cell = heapq.heappop(heap)[3]
        if cell in closed:
            continue
        if cell == goal:
            path = [goal]
            while path[-1] != start:
                path.append(parent[path[-1]])
            return path[::-1]
        closed.add(cell)
        for dr, dc in order:
            other = (cell[0] + dr, cell[1] + dc)
            if not (0 <= other[0] < rows and 0 <= other[1] < cols) or other in closed:
                continue
            if not is_legal_path(grid, [cell, other], cell, other, rule):
                continue
            cost = g[cell] + math.hypot(dr, dc)
            if cost < g.get(other, math.inf) - 1e-6:
                g[other], parent[other] = cost, cell
                h = math.dist(other, goal)
                count += 1
                heapq.heappush(heap, (cost + h, h, count, other))
    return None


def free_ends(grid: np.ndarray):
    """A random test map's start and goal: its first and last free cells, in index order."""
    free = [tuple(int(v) for v in c) for c in np.argwhere(np.asarray(grid) == 0)]
    return free[0], free[-1]
