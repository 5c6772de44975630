"""The windows' route by the map's true distances (``repro.core.windows.abstract``, issue 64):
HPA*'s abstract graph, built once a map, against an independent Dijkstra (``tests.oracle``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from repro.core.astar import path_length
from repro.core.grid import Movement
from repro.core.planner import Planner, PlanOptions
from repro.core.windows.abstract import GraphCache, RouteGraph, block_distances
from tests.oracle import Oracle, dijkstra_costs, is_legal_path, windows_plan


def edges_of(graph: RouteGraph) -> dict:
    """Every edge of the graph as {(a, b): cost}."""
    out = {}
    for a in range(len(graph.cells)):
        lo, hi = graph.first[a], graph.first[a + 1]
        for b, cost in zip(graph.targets[lo:hi], graph.costs[lo:hi]):
            out[a, b] = min(cost, out.get((a, b), math.inf))
    return out


@pytest.mark.parametrize("movement", ["paper", "none"])
def test_the_entrance_distances_equal_a_dijkstra_inside_each_cluster(movement):
    rng = np.random.default_rng(64)
    grid = (rng.random((37, 45)) < 0.3).astype(np.uint8)
    size = 8
    graph = RouteGraph.build(grid, size, Movement(movement))
    edges = edges_of(graph)
    checked = 0
    for (r, c), nodes in graph.members.items():
        # the cluster cut out alone (past the map's edge: blocked), its own Dijkstra
        block = np.ones((size, size), np.uint8)
        part = grid[r * size : (r + 1) * size, c * size : (c + 1) * size]
        block[: part.shape[0], : part.shape[1]] = part
        for a in nodes:
            costs = dijkstra_costs(
                block, (graph.cells[a][0] - r * size, graph.cells[a][1] - c * size), movement
            )
            for b in nodes:
                if b == a:
                    continue
                expected = costs[graph.cells[b][0] - r * size, graph.cells[b][1] - c * size]
                if math.isfinite(expected):
                    assert edges[a, b] == pytest.approx(expected, abs=1e-4)
                    checked += 1
                else:
                    assert (a, b) not in edges
    assert checked > 200
    # Across a border: side by side free cells of two clusters, one step apart.
    for (a, b), cost in edges.items():
        if graph.cluster_of(graph.cells[a]) != graph.cluster_of(graph.cells[b]):
            (ra, ca), (rb, cb) = graph.cells[a], graph.cells[b]
            assert cost == 1.0 and abs(ra - rb) + abs(ca - cb) == 1 and not grid[ra, ca] and not grid[rb, cb]


def test_a_cluster_field_is_the_dijkstra_of_the_block_alone():
    block = np.array(
        [
            [0, 0, 0, 0],
            [1, 1, 1, 0],
            [0, 0, 0, 0],
            [0, 1, 1, 1],
        ],
        np.uint8,
    )
    field = block_distances((block == 0)[None], [(0, 0)], Movement.PAPER)[0]
    # by hand: along the top row (3); to (2, 2) two straight steps, then (0,2) -> (1,3) -> (2,2),
    # two diagonals each past one obstacle (the paper's rule refuses only the squeeze)
    assert field[0, 3] == pytest.approx(3.0)
    assert field[2, 2] == pytest.approx(2 + 2 * math.sqrt(2))
    assert field[3, 0] == pytest.approx(dijkstra_costs(block, (0, 0))[3, 0])
    assert np.isinf(field[1, 0])  # blocked


def street_closed_by_pooling() -> tuple[np.ndarray, tuple, tuple]:
    """A block with a street two cells wide through it, across two pooled cells of 4 (each 3/4
    blocked: pooling closes it), and the open way round the block."""
    grid = np.zeros((64, 64), np.uint8)
    grid[8:56, 8:56] = 1
    grid[31:33, 8:56] = 0
    return grid, (31, 2), (32, 61)


def alley_opened_by_pooling() -> tuple[np.ndarray, tuple, tuple]:
    """A wall one cell thick (a quarter of each pooled cell: pooling opens it) with its only gap
    at the bottom: the way is down the wall and up again."""
    grid = np.zeros((64, 64), np.uint8)
    grid[:62, 30] = 1
    return grid, (5, 5), (5, 58)


@pytest.mark.parametrize("make", [street_closed_by_pooling, alley_opened_by_pooling])
def test_the_route_takes_the_shorter_side_where_pooling_misleads(make):
    grid, start, goal = make()
    optimum = dijkstra_costs(grid, start)[goal]
    planned = windows_plan(grid, [start], goal, Oracle())
    path = planned.paths[0]
    assert planned.routes == ["graph"] and planned.searched == [False]
    assert is_legal_path(grid, path, start, goal) and path_length(path) <= 1.02 * optimum
    pooled = windows_plan(grid, [start], goal, Oracle(), route="pooled")
    # the pooled route goes the wrong way: longer, or given up for the exit search's stations
    assert pooled.searched == [True] or path_length(pooled.paths[0]) > 1.2 * optimum


def test_unreachable_goals_answer_without_a_network_pass():
    grid = np.zeros((48, 48), np.uint8)
    grid[:, 20] = 1  # no gap
    oracle = Oracle()
    result = Planner(oracle, PlanOptions(mode="windows")).plan(grid, [(3, 3), (40, 30)], (5, 40))
    assert result.paths[0].unreachable and not result.paths[0].found
    assert result.paths[1].found and result.paths[1].route == "graph"
    counted = Oracle()
    cut_off = Planner(counted, PlanOptions(mode="windows")).plan(grid, [(3, 3)], (5, 40))
    assert cut_off.paths[0].unreachable and cut_off.passes == 0 and counted.calls == 0


def test_a_second_query_on_the_same_map_does_not_rebuild_the_graph():
    grid, start, goal = street_closed_by_pooling()
    planner = Planner(Oracle(), PlanOptions(mode="windows"))
    first = planner.plan(grid, [start], goal)
    second = planner.plan(grid, [(2, 2)], (60, 60))
    assert planner.graphs.builds == 1
    assert first.seconds["graph"] > 0 and second.seconds["graph"] == 0.0
    changed = grid.copy()
    changed[31, 30] = 1  # one cell more: another map, another graph
    planner.plan(changed, [start], goal)
    planner.plan(grid, [start], goal)  # the first map's is still kept
    assert planner.graphs.builds == 2


def test_the_cache_keeps_the_newest_maps_only():
    cache = GraphCache(size=2)
    maps = [np.eye(12, dtype=np.uint8)[::-1] * (k % 2) for k in range(2)] + [np.zeros((12, 12), np.uint8) + 0]
    maps[2][0, 5] = 1
    for grid in maps:
        cache.get(grid, 4, Movement.PAPER)
    assert cache.builds == 3 and len(cache) == 2
    cache.get(maps[0], 4, Movement.PAPER)  # the oldest was dropped: built again
    assert cache.builds == 4
    cache.clear()
    assert len(cache) == 0


def test_the_route_graph_is_refused_a_bad_setting():
    from repro.core.windows import WindowsConfig
    from repro.files import InputError

    with pytest.raises(InputError, match="route must be 'graph' or 'pooled'"):
        WindowsConfig(route="fastest")
    with pytest.raises(InputError, match="cluster side must be a whole number of at least 2"):
        WindowsConfig(cluster=1)
