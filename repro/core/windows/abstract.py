"""The route by the map's true distances (step 1 of ``repro.core.windows``): hierarchical
path-finding's abstract graph (HPA*: Botea, Mueller and Schaeffer 2004). numpy only.

The map is cut into square clusters. Where two side by side clusters share a run of free border
cells facing free cells across the border, that run is an entrance; a short run gets one
transition (its middle pair of cells), a run of ``SPLIT_RUN`` cells or more two (its ends), as
the HPA* paper places them. Each transition is two nodes, one each side, joined by the step
across; the nodes of one cluster are joined by their exact distances inside it (the corner
rule's octile steps, every cluster at once in numpy, an open cluster by the octile distance
itself). That graph depends on the map alone: ``RouteGraph.build`` makes it once when a map
arrives, and each query adds its two ends (their distances inside their own clusters), searches
the small graph, and returns the route's cells: the start, the transitions it passes, the goal.
Whether two cells are joined at all is the map's own components (``component_labels``, one
flood), so an unreachable goal is known before any search or network pass.

Not in the paper: our choice, for the windows' route (issue 64: the network's own route on a
map pooled by a share of blocked cells goes round the wrong blocks of a street map).
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass, field

import numpy as np

from repro.core.budget import check
from repro.core.grid import MOVES, Movement, Point, octile
from repro.core.windows.graph_search import graph_search, walked_back
from repro.core.windows.tiles import BLOCKED, component_labels

SPLIT_RUN = 6  # an entrance of this many cells or more gets two transitions (HPA*'s rule)
SOURCES_AT_ONCE = 4096  # distance fields relaxed together (memory: this many clusters' cells)
SQRT2 = math.sqrt(2.0)


def map_key(grid: np.ndarray, movement: Movement, cluster: int) -> str:
    """What a graph depends on: the map's cells, its shape, the corner rule and the cluster side."""
    digest = hashlib.blake2b(np.ascontiguousarray(grid, dtype=np.uint8).tobytes(), digest_size=16)
    digest.update(f"{grid.shape}|{movement.value}|{cluster}".encode())
    return digest.hexdigest()


def _step_costs(free: np.ndarray, movement: Movement) -> dict:
    """Per move of ``MOVES`` inside blocks ``free`` (K, C, C): the step's cost from each cell,
    inf where it is not legal or leaves the block (the corner rule read inside the block)."""
    size = free.shape[1]
    costs = {}
    for dr, dc in MOVES[2]:
        src = (slice(None), slice(max(0, -dr), size - max(0, dr)), slice(max(0, -dc), size - max(0, dc)))
        tgt = (slice(None), slice(max(0, dr), size - max(0, -dr)), slice(max(0, dc), size - max(0, -dc)))
        legal = free[src] & free[tgt]
        if dr and dc:
            side1, side2 = ~free[src[0], src[1], tgt[2]], ~free[src[0], tgt[1], src[2]]
            legal &= movement.allows_all(side1, side2)
        cost = np.full(free.shape, np.inf, np.float32)
        cost[src] = np.where(legal, np.float32(SQRT2 if dr and dc else 1.0), np.float32(np.inf))
        costs[dr, dc] = cost
    return costs


def _shifted(step: int, size: int) -> tuple[slice, slice]:
    """Along one axis, the source and target cells of a step of ``step`` (-1, 0 or 1)."""
    return slice(max(0, -step), size - max(0, step)), slice(max(0, step), size - max(0, -step))


def block_distances(free: np.ndarray, sources, movement: Movement) -> np.ndarray:
    """Distances inside each block from its source: ``free`` (K, C, C) the blocks' free cells,
    ``sources`` K (row, col) cells of them; (K, C, C) float32, inf where a cell is not reached
    inside its block. Every block at once, by sweeps down, up, right and left (each line from
    the one before, as a chamfer distance transform scans), until no distance falls: an open
    stretch is crossed in one sweep, so a few sweeps do where cell-by-cell steps take C. The
    blocks are the last axis inside, so that each line of every block is one stretch of memory."""
    count, size = free.shape[0], free.shape[1]
    distance = np.full((size, size, count), np.inf, np.float32)
    rows, cols = np.asarray(sources, dtype=np.int64).reshape(-1, 2).T
    distance[rows, cols, np.arange(count)] = 0.0
    costs = {m: np.ascontiguousarray(np.moveaxis(c, 0, -1)) for m, c in _step_costs(free, movement).items()}
    scans = []  # (axis, direction, the moves that go that way along that axis)
    for axis in (0, 1):
        for way in (1, -1):
            scans.append((axis, way, [m for m in MOVES[2] if m[axis] == way]))
    while True:
        check()  # the plan's time budget (repro.core.budget)
        before = distance.copy()
        for axis, way, moves in scans:
            lines = range(1, size) if way == 1 else range(size - 2, -1, -1)
            view = distance if axis == 0 else distance.transpose(1, 0, 2)
            steps = [
                (*_shifted(m[1 - axis], size), costs[m] if axis == 0 else costs[m].transpose(1, 0, 2))
                for m in moves
            ]
            for line in lines:
                for source, target, cost in steps:
                    stepped = view[line - way, source] + cost[line - way, source]
                    np.minimum(view[line, target], stepped, out=view[line, target])
        if np.array_equal(before, distance):
            return np.moveaxis(distance, -1, 0)


def _runs(pairs: np.ndarray, cluster: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Runs of True down each column of ``pairs`` (rows, borders), cut where a cluster ends:
    (border, first row, last row) of every run."""
    rows, borders = pairs.shape
    segments = pairs.T.reshape(borders, rows // cluster, cluster)
    padded = np.zeros((borders, rows // cluster, cluster + 2), np.int8)
    padded[:, :, 1:-1] = segments
    steps = np.diff(padded.reshape(-1))
    first, last = np.flatnonzero(steps == 1), np.flatnonzero(steps == -1)
    width = cluster + 2
    border = first // (width * (rows // cluster))
    offset = first % (width * (rows // cluster))
    row0 = offset // width * cluster + offset % width  # the padding's cell before the run
    return border, row0, row0 + (last - first) - 1


def _transitions(border, first, last):
    """HPA*'s cells of each entrance: the middle of a short run, both ends of a long one."""
    short = last - first + 1 < SPLIT_RUN
    middle = (first + last) // 2
    cells = np.concatenate([np.where(short, middle, first), last[~short]])
    return np.concatenate([border, border[~short]]), cells


@dataclass
class RouteGraph:
    """The abstract graph of one map (``build``), and its searches (``route``)."""

    key: str
    shape: tuple
    cluster: int
    movement: Movement
    components: np.ndarray  # the map's own components (component_labels of the whole map)
    free: np.ndarray  # the map padded to whole clusters, True where free
    cells: list = field(default_factory=list)  # node -> (row, col)
    members: dict = field(default_factory=dict)  # cluster (row, col) -> its nodes
    # the edges of node i, both ways: targets[first[i]:first[i + 1]] at costs[...] (plain lists)
    first: list = field(default_factory=lambda: [0])
    targets: list = field(default_factory=list)
    costs: list = field(default_factory=list)
    seconds: float = 0.0  # the build's wall time

    @classmethod
    def build(cls, grid, cluster: int, movement: Movement = Movement.PAPER) -> RouteGraph:
        clock = time.perf_counter()
        grid = np.asarray(grid, dtype=np.uint8)
        rows, cols = grid.shape
        up_rows, up_cols = -(-rows // cluster) * cluster, -(-cols // cluster) * cluster
        free = np.zeros((up_rows, up_cols), bool)
        free[:rows, :cols] = grid == 0
        labels = component_labels(grid, max(rows, cols), movement)
        if grid.size < 2**31:  # half the memory a kept graph holds (a 2000 x 2000 map: 16 MB)
            labels = np.where(labels == BLOCKED, -1, labels).astype(np.int32)
        graph = cls(map_key(grid, movement, cluster), grid.shape, cluster, movement, labels, free)
        a, b = graph._entrances()
        nodes, ends = np.unique(np.concatenate([a, b]), return_inverse=True)
        graph.cells = [divmod(int(v), up_cols) for v in nodes]
        node_rows, node_cols = np.divmod(nodes, up_cols)
        keys = node_rows // cluster * (up_cols // cluster) + node_cols // cluster
        order = np.argsort(keys, kind="stable")
        bounds = np.flatnonzero(np.diff(keys[order])) + 1
        for group in np.split(order, bounds):
            if group.size:
                graph.members[divmod(int(keys[group[0]]), up_cols // cluster)] = group.tolist()
        crossing = (ends[: len(a)], ends[len(a) :], np.ones(len(a), np.float32))
        graph._set_edges([crossing, *graph._inside_edges(node_rows, node_cols)])
        graph.seconds = time.perf_counter() - clock
        return graph

    def cluster_of(self, cell: Point) -> tuple[int, int]:
        return cell[0] // self.cluster, cell[1] // self.cluster

    def _entrances(self) -> tuple[np.ndarray, np.ndarray]:
        """Transitions on every border between side by side clusters: the flat indices of their
        two cells, one each side of the border."""
        free, size = self.free, self.cluster
        width = free.shape[1]
        a, b = [], []
        xs = np.arange(size, free.shape[1], size)
        if xs.size:  # borders between columns x - 1 and x
            border, rows = _transitions(*_runs(free[:, xs - 1] & free[:, xs], size))
            a.append(rows * width + xs[border] - 1)
            b.append(rows * width + xs[border])
        ys = np.arange(size, free.shape[0], size)
        if ys.size:  # borders between rows y - 1 and y
            border, cols = _transitions(*_runs((free[ys - 1] & free[ys]).T, size))
            a.append((ys[border] - 1) * width + cols)
            b.append(ys[border] * width + cols)
        empty = np.zeros(0, np.int64)
        return (np.concatenate(a) if a else empty), (np.concatenate(b) if b else empty)

    def _set_edges(self, parts) -> None:
        """Adjacency lists from (from, to, cost) arrays, each edge both ways."""
        src = np.concatenate([p[0] for p in parts] + [p[1] for p in parts])
        dst = np.concatenate([p[1] for p in parts] + [p[0] for p in parts])
        cost = np.concatenate([p[2] for p in parts] * 2).astype(np.float64)
        order = np.argsort(src, kind="stable")
        counts = np.bincount(src, minlength=len(self.cells))
        self.first = np.concatenate(
            [[0], np.cumsum(counts)]
        ).tolist()  # node i's edges: first[i]:first[i + 1]
        self.targets, self.costs = dst[order].tolist(), cost[order].tolist()

    def _blocks(self, keys) -> np.ndarray:
        size = self.cluster
        return np.stack([self.free[r * size : (r + 1) * size, c * size : (c + 1) * size] for r, c in keys])

    def _inside_edges(self, node_rows: np.ndarray, node_cols: np.ndarray) -> list:
        """Each cluster's nodes joined by their exact distances inside it: (from, to, cost)
        arrays, an open cluster by the octile distance, the others by their relaxed fields."""
        size = self.cluster
        grid_cols = self.free.shape[1] // size
        blocks = self.free.reshape(-1, size, grid_cols, size)
        open_ = blocks.all(axis=(1, 3)).reshape(-1)
        pairs_a, pairs_b, by_count = [], [], {}
        for nodes in self.members.values():
            if len(nodes) > 1:
                by_count.setdefault(len(nodes), []).append(nodes)
        for count, groups in by_count.items():  # every pair of each cluster's nodes, a count at once
            i, j = np.triu_indices(count, 1)
            groups = np.asarray(groups)
            pairs_a.append(groups[:, i].reshape(-1))
            pairs_b.append(groups[:, j].reshape(-1))
        if not pairs_a:
            return []
        a, b = np.concatenate(pairs_a), np.concatenate(pairs_b)
        cluster_id = node_rows[a] // size * grid_cols + node_cols[a] // size
        local_rows, local_cols = node_rows % size, node_cols % size
        cost = np.empty(len(a), np.float32)
        is_open = open_[cluster_id]
        dr, dc = np.abs(node_rows[a] - node_rows[b]), np.abs(node_cols[a] - node_cols[b])
        cost[is_open] = (np.maximum(dr, dc) + (SQRT2 - 1) * np.minimum(dr, dc))[is_open]
        mixed = np.flatnonzero(~is_open)
        sources = np.unique(a[mixed])  # a field from each node that some pair in a mixed cluster starts at
        index = np.full(len(self.cells), -1)
        index[sources] = np.arange(len(sources))
        for low in range(0, len(sources), SOURCES_AT_ONCE):
            part = sources[low : low + SOURCES_AT_ONCE]
            keys = [
                divmod(int(k), grid_cols)
                for k in node_rows[part] // size * grid_cols + node_cols[part] // size
            ]
            fields = block_distances(
                self._blocks(keys), np.stack([local_rows[part], local_cols[part]], 1), self.movement
            )
            here = mixed[(index[a[mixed]] >= low) & (index[a[mixed]] < low + len(part))]
            cost[here] = fields[index[a[here]] - low, local_rows[b[here]], local_cols[b[here]]]
        keep = np.isfinite(cost)
        return [(a[keep], b[keep], cost[keep])]

    def _local(self, cell: Point) -> tuple[int, int]:
        return cell[0] % self.cluster, cell[1] % self.cluster

    def _end_edges(self, cell: Point) -> tuple[list, np.ndarray]:
        """A query's end: its distances inside its cluster to the cluster's nodes, and the field."""
        key = self.cluster_of(cell)
        distance = block_distances(self._blocks([key]), [self._local(cell)], self.movement)[0]
        edges = []
        for node in self.members.get(key, []):
            d = float(distance[self._local(self.cells[node])])
            if math.isfinite(d):
                edges.append((node, d))
        return edges, distance

    def joined(self, a: Point, b: Point) -> bool:
        """Whether the map joins two free cells at all (its components: no search)."""
        return bool(self.components[a] == self.components[b])

    def refined(self, route: list) -> list:
        """The route's cells joined into a path of the map (HPA*'s refinement): each stretch
        inside one cluster by its shortest path there (all stretches' fields in one relaxation),
        each step across a border (a transition's two cells, side by side) as it is."""
        inside = [(a, b) for a, b in zip(route, route[1:]) if self.cluster_of(a) == self.cluster_of(b)]
        fields = {}
        if inside:
            keys = [self.cluster_of(b) for _, b in inside]
            relaxed = block_distances(self._blocks(keys), [self._local(b) for _, b in inside], self.movement)
            fields = {leg: distance for leg, distance in zip(inside, relaxed)}
        path = [route[0]]
        for a, b in zip(route, route[1:]):
            path += self._descent(fields[a, b], a, b)[1:] if (a, b) in fields else [b]
        return path

    def _descent(self, distance: np.ndarray, a: Point, b: Point) -> list:
        """From ``a`` down ``distance`` (a field from ``b`` inside their cluster) to ``b``."""
        size = self.cluster
        r0, c0 = a[0] // size * size, a[1] // size * size
        block = self.free[r0 : r0 + size, c0 : c0 + size]
        here, path = (a[0] - r0, a[1] - c0), [a]
        while distance[here] > 0:
            best = None
            for dr, dc in MOVES[2]:
                r, c = here[0] + dr, here[1] + dc
                if not (0 <= r < size and 0 <= c < size) or not block[r, c]:
                    continue
                if dr and dc and not self.movement.allows(not block[here[0], c], not block[r, here[1]]):
                    continue
                value = distance[r, c] + (SQRT2 if dr and dc else 1.0)
                if best is None or value < best[0] - 1e-12:
                    best = (value, (r, c))
            here = best[1]
            path.append((here[0] + r0, here[1] + c0))
        return path

    def route(self, start: Point, goal: Point) -> tuple[list, float] | None:
        """The route's cells (start, the transitions it passes, goal) and its length on the graph;
        None where the graph joins no route (the map may still join the ends: ``joined``)."""
        start, goal = tuple(int(v) for v in start), tuple(int(v) for v in goal)
        if start == goal:
            return [start], 0.0
        out_edges, start_field = self._end_edges(start)
        in_edges, _ = self._end_edges(goal)
        # The two ends are nodes -1 (start) and -2 (goal); the goal is reached from its cluster's nodes.
        into_goal = dict(in_edges)
        direct = math.inf
        if self.cluster_of(start) == self.cluster_of(goal):
            direct = float(start_field[self._local(goal)])

        def edges(here):
            if here == -1:
                yield from ((n, d, None) for n, d in out_edges)
                if math.isfinite(direct):
                    yield -2, direct, None
                return
            lo, hi = self.first[here], self.first[here + 1]
            yield from ((n, d, None) for n, d in zip(self.targets[lo:hi], self.costs[lo:hi]))
            if here in into_goal:
                yield -2, into_goal[here], None

        def estimate(node):
            return 0.0 if node == -2 else octile(start if node == -1 else self.cells[node], goal)

        reached = graph_search(-1, -2, edges, estimate)
        if reached is None:
            return None
        nodes = [node for node, _ in walked_back(reached, -2)]
        cells = [start, *(self.cells[n] for n in nodes[1:-1]), goal]
        return cells, reached[-2][0]


def cluster_side(window: int) -> int:
    """The clusters' side for windows of ``window`` cells: half the window (10 for 20). Chosen by
    a development run on Boston_0_256 (the refined route's turning points against an independent
    Dijkstra), where sides of 8 and 16 did no better; ``WindowsConfig.cluster`` sets another."""
    return max(2, window // 2)


class GraphCache:
    """The graphs of the last ``size`` maps, by their content (``map_key``): a second query on a
    map reuses its graph; ``builds`` counts the graphs made."""

    def __init__(self, size: int = 9):  # a map's 8 views (the chosen reading) and the next map
        self.size, self.builds = size, 0
        self._graphs: dict[str, RouteGraph] = {}

    def get(self, grid, cluster: int, movement: Movement) -> tuple[RouteGraph, bool]:
        """The map's graph and whether this call built it."""
        grid = np.asarray(grid, dtype=np.uint8)
        key = map_key(grid, movement, cluster)
        graph = self._graphs.pop(key, None)
        built = graph is None
        if built:
            graph = RouteGraph.build(grid, cluster, movement)
            self.builds += 1
        self._graphs[key] = graph  # the newest last
        while len(self._graphs) > self.size:
            self._graphs.pop(next(iter(self._graphs)))
        return graph, built

    def __len__(self) -> int:
        return len(self._graphs)

    def clear(self) -> None:
        self._graphs.clear()
