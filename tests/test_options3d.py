"""Every plan option on a 3D map (issue 65): one planner for both dimensions, so what 2D
gains 3D has. Oracle networks (A*'s paths drawn, ``tests.oracle``) and independent checkers:
scipy's Dijkstra over the tests' own 3D step rule (``legal3``), never the package's."""

from __future__ import annotations

import numpy as np
import pytest

from repro.core.grid import path_length
from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import FunctionPredictor
from repro.core.reconstruct import reconstruct_path
from repro.data.maps3d import column_map
from repro.files import InputError
from tests.oracle import dijkstra_costs3, free_ends, legal3, oracle3d


def legal_path3(grid, path, start, goal, rule="paper") -> bool:
    cells = [tuple(c) for c in path]
    return (
        cells[0] == tuple(start)
        and cells[-1] == tuple(goal)
        and all(max(abs(p - q) for p, q in zip(a, b)) == 1 for a, b in zip(cells, cells[1:]))
        and all(legal3(grid, a, b, rule) for a, b in zip(cells, cells[1:]))
    )


def corner_map():
    """A 2x3x3 map whose shortest paper-rule path cuts between two blocks that no-corner-cutting
    must go round: from (0, 0, 0) to (0, 2, 2) on the floor, two posts beside the diagonal."""
    grid = np.zeros((2, 3, 3), np.uint8)
    grid[0, 0, 1] = grid[0, 1, 0] = 1  # (0,0,0) -> (0,1,1): the paper's rule allows it (an order
    grid[1, 0, 1] = 1  # through z stays free); no corner cutting refuses it
    return grid, (0, 0, 0), (0, 2, 2)


def test_no_corner_cutting_holds_in_3d_for_the_walk_the_fallback_and_the_comparison():
    grid, start, goal = corner_map()
    network = FunctionPredictor(oracle3d)  # draws the paper-rule path, which cuts the corner
    options = PlanOptions(movement="none", fallback="astar", compare=True)
    path = Planner(network, options).plan(grid, [start], goal).paths[0]
    assert legal_path3(grid, path.path, start, goal, rule="none")
    assert not legal_path3(grid, [start, (0, 1, 1), goal], start, goal, rule="none")
    best = dijkstra_costs3(grid, start, rule="none")[goal]
    assert path.astar_length == pytest.approx(best) and path.length == pytest.approx(best)
    paper = Planner(network, PlanOptions(compare=True)).plan(grid, [start], goal).paths[0]
    shorter = dijkstra_costs3(grid, start)[goal]
    assert paper.astar_length == pytest.approx(shorter) and shorter < best - 0.1


def test_re_prediction_bridges_a_gap_in_a_3d_output():
    grid = np.zeros((3, 5, 5), np.uint8)
    start, goal = (0, 0, 0), (0, 4, 4)
    calls = []

    def gapped(x):  # the first pass draws the path with its middle cell missing; later ones whole
        out = oracle3d(x)
        if not calls:
            out[0, 0, 2, 2] = 0.0
        calls.append(len(x))
        return out

    one = Planner(FunctionPredictor(gapped), PlanOptions(fallback=None)).plan(grid, [start], goal)
    assert one.paths[0].path is None
    calls.clear()
    again = Planner(FunctionPredictor(gapped), PlanOptions(repredict=2, fallback=None)).plan(
        grid, [start], goal
    )
    found = again.paths[0]
    assert found.source == "fcn" and again.passes == 2 and legal_path3(grid, found.path, start, goal)


def test_the_3d_reading_of_a_one_floor_map_is_the_2d_reading_of_its_floor():
    """2D is the 3D rule restricted to a plane: every clean-up, corner rule and re-prediction
    reads a (1, n, m) map as it reads the (n, m) one."""
    rng = np.random.default_rng(4)
    compared = 0
    for _ in range(30):
        flat = (rng.random((7, 8)) < 0.25).astype(np.uint8)
        start, goal = free_ends(flat)
        output = rng.random(flat.shape)
        for cleanup in ("none", "path", "join"):
            for movement in ("paper", "none", "any"):
                two = reconstruct_path(output, flat, start, goal, cleanup=cleanup, movement=movement)
                three = reconstruct_path(
                    output[None], flat[None], (0, *start), (0, *goal), cleanup=cleanup, movement=movement
                )
                assert three == (None if two is None else [(0, *c) for c in two])
                compared += two is not None
    assert compared > 20


def test_several_goals_on_a_3d_map_come_back_shortest_first():
    grid = column_map(6, np.random.default_rng(2))
    free = [tuple(int(v) for v in c) for c in np.argwhere(grid == 0)]
    start, goals = free[0], [free[-1], free[len(free) // 2]]
    result = Planner(FunctionPredictor(oracle3d), PlanOptions(fallback="astar")).plan(grid, [start], goals)
    lengths = [path_length(p.path) for p in result.paths]
    assert sorted(p.goal for p in result.paths) == sorted(goals) and lengths == sorted(lengths)
    costs = dijkstra_costs3(grid, start)
    for p in result.paths:
        assert legal_path3(grid, p.path, start, p.goal) and p.length == pytest.approx(costs[p.goal])


def test_windows_on_a_3d_map_are_one_line_in_the_apis_words_and_the_clis():
    grid = np.zeros((4, 4, 4), np.uint8)
    network = FunctionPredictor(oracle3d)
    for options, said in ((PlanOptions(mode="windows"), "mode windows"), (PlanOptions(window=8), "window 8")):
        with pytest.raises(InputError) as refused:
            Planner(network, options).plan(grid, [(0, 0, 0)], (3, 3, 3))
        assert str(refused.value).startswith(said) and refused.value.cli().startswith("--" + said)
