"""The windows under no corner cutting (MovingAI's rule; ``repro.core.passes.window_walk``) and
the finishing's shortest lines (``repro.core.geometry``): not in the paper, our choices."""

from __future__ import annotations

import math

import numpy as np
import pytest

from repro.core.astar import path_length, reachable
from repro.core.grid import Grid, Movement
from repro.core.reconstruct import remove_loops, rounded_corners, validate_path
from repro.core.windows.geometry import lines, octile, straighten
from repro.core.windows.passes import window_walk
from repro.data import worlds
from tests.oracle import Oracle, dijkstra_costs, is_legal_path, windows_plan

SQRT2 = math.sqrt(2)


def test_a_rounded_corner_goes_through_the_free_side_cell():
    grid = np.zeros((3, 3), np.uint8)
    grid[1, 0] = 1  # the step (0,0) -> (1,1) passes this obstacle's corner
    cut = [(0, 0), (1, 1), (2, 2)]
    assert is_legal_path(grid, cut, (0, 0), (2, 2)) and not is_legal_path(grid, cut, (0, 0), (2, 2), "none")
    rounded = rounded_corners(cut, grid)
    assert rounded == [(0, 0), (0, 1), (1, 1), (2, 2)]
    assert is_legal_path(grid, rounded, (0, 0), (2, 2), "none")
    assert math.isclose(path_length(rounded), 2 + SQRT2)
    assert rounded_corners([(0, 0), (0, 1), (1, 2)], grid) == [(0, 0), (0, 1), (1, 2)]  # no corner


def test_a_rounded_corner_on_a_cell_the_path_visits_anyway_adds_no_loop():
    grid = np.zeros((3, 3), np.uint8)
    grid[1, 1] = 1
    path = [(0, 1), (1, 2), (2, 1)]  # round the obstacle's two corners, by the paper's rule
    rounded = rounded_corners(path, grid)
    assert rounded == [(0, 1), (0, 2), (1, 2), (2, 2), (2, 1)]
    assert len(set(rounded)) == len(rounded)


def _sharp(grid, path) -> np.ndarray:
    """A sharp output: its path's cells high, every other cell a little below zero (a trained
    network's off-path cells), so the walk has no second way past a corner."""
    out = np.full(grid.shape, -0.01, np.float32)
    for cell in path:
        out[cell] = 0.9
    return out


def test_a_sharp_output_cutting_a_corner_is_walked_round_it_only_with_no_corner_cutting():
    grid = np.zeros((5, 5), np.uint8)
    grid[1:4, 2] = 1  # a wall; the paper's rule cuts past its end
    path = [(2, 1), (1, 1), (0, 2), (1, 3), (2, 3)]
    prediction = _sharp(grid, path)
    start, goal = (2, 1), (2, 3)
    assert window_walk(prediction, grid, start, goal, Movement.PAPER) == path
    assert window_walk(prediction, grid, start, goal, Movement.NONE) is None  # stuck at the corner
    rounded = window_walk(prediction, grid, start, goal, Movement.NONE, rounded=True)
    assert rounded == [(2, 1), (1, 1), (0, 1), (0, 2), (0, 3), (1, 3), (2, 3)]
    assert validate_path(grid, rounded, start, goal, Movement.NONE)
    assert window_walk(prediction, grid, start, goal, Movement.PAPER, rounded=True) is None


@pytest.mark.parametrize("seed", [1, 2])
def test_a_perfect_network_of_the_papers_rule_plans_through_windows_with_no_corner_cutting(seed):
    grid, start, goal, _, _ = worlds.tasks("density 0.2-0.3, opposite corners", 40, 1, seed=seed)[0]
    optimum = dijkstra_costs(grid, start, "none")[goal]
    assert np.isfinite(optimum)
    plan = windows_plan(grid, [start], goal, Oracle("paper"), movement="none")
    path = plan.paths[0]
    assert path is not None and is_legal_path(grid, path, start, goal, "none")
    assert path_length(path) <= 1.10 * optimum  # the route of the paper's rule, its corners rounded


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_with_no_corner_cutting_the_windows_plan_by_the_papers_rule_and_round_the_corners_after(seed):
    grid, start, goal, _, _ = worlds.tasks("density 0.2-0.3, opposite corners", 40, 1, seed=seed)[0]
    oracle = Oracle("paper")

    def sharp(x):  # a trained network's output: off-path cells a little below zero
        return 0.91 * oracle(x) - 0.01

    learnt = windows_plan(grid, [start], goal, sharp, movement="paper").paths[0]
    path = windows_plan(grid, [start], goal, sharp, movement="none").paths[0]
    assert is_legal_path(grid, path, start, goal, "none")
    # no longer than the paper-rule plan with its corners rounded, near the no-cutting optimum
    assert path_length(path) <= path_length(rounded_corners(learnt, grid)) + 1e-9
    assert path_length(path) <= 1.10 * dijkstra_costs(grid, start, "none")[goal]


def test_the_shortest_lines_are_the_even_line_and_its_two_elbows():
    a, b = (0, 0), (2, 5)
    found = lines(a, b)
    assert found[1] == [(0, 0), (1, 1), (2, 2), (2, 3), (2, 4), (2, 5)]  # the diagonal steps first
    assert found[2] == [(0, 0), (0, 1), (0, 2), (0, 3), (1, 4), (2, 5)]  # ... and last
    for cells in found:
        assert cells[0] == a and cells[-1] == b and math.isclose(path_length(cells), octile(a, b))
    assert lines((0, 0), (3, 3)) == [[(0, 0), (1, 1), (2, 2), (3, 3)]]  # one line: no elbow
    assert lines((4, 0), (4, 3)) == [[(4, 0), (4, 1), (4, 2), (4, 3)]]


@pytest.mark.parametrize("movement", ["paper", "none"])
def test_a_straightened_path_has_no_stretch_left_that_a_legal_shortest_line_would_shorten(movement):
    rng = np.random.default_rng(7)
    for _ in range(20):
        grid = (rng.random((16, 16)) < 0.2).astype(np.uint8)
        grid[0, 0] = grid[15, 15] = 0
        path = _wandering_path(grid, rng, movement)
        if path is None:
            continue
        straight = straighten(path, grid, movement)
        assert validate_path(grid, straight, path[0], path[-1], movement)
        assert path_length(straight) <= path_length(path) + 1e-9
        for i in range(len(straight) - 2):
            for j in range(i + 2, min(len(straight), i + 21)):
                saving = path_length(straight[i : j + 1]) - octile(straight[i], straight[j])
                if saving > 1e-6:
                    legal = [
                        validate_path(grid, c, straight[i], straight[j], movement)
                        for c in lines(straight[i], straight[j])
                    ]
                    assert not any(legal), (i, j)


def _wandering_path(grid, rng, movement):
    """A legal path from (0, 0) to the far corner that wanders: a random walk biased to the goal."""
    goal, here = (15, 15), (0, 0)
    if goal not in reachable(grid, here, movement=movement):
        return None
    path = [here]
    while here != goal and len(path) < 400:
        options = [cell for cell, _ in Grid(grid, movement).neighbours(here)]
        weights = np.array([1.0 / (1.0 + octile(o, goal)) ** 2 for o in options])
        here = options[rng.choice(len(options), p=weights / weights.sum())]
        path.append(here)
    return remove_loops(path) if here == goal else None


@pytest.mark.parametrize("seed", [1, 2])
def test_with_the_learnt_rule_off_a_sharp_corner_cutting_output_needs_the_rounded_walk(seed):
    grid, start, goal, _, _ = worlds.tasks("density 0.2-0.3, opposite corners", 40, 1, seed=seed)[0]
    oracle = Oracle("paper")

    def sharp(x):  # a trained network's output: off-path cells a little below zero
        return 0.91 * oracle(x) - 0.01

    # Walked by no corner cutting itself (learnt_rule off), each corner the output cuts sticks
    # the walk; the rounded walk of each stuck window (round_corners) gets it past.
    rounded = windows_plan(grid, [start], goal, sharp, movement="none", learnt_rule=False, search=False)
    path = rounded.paths[0]
    assert path is not None and is_legal_path(grid, path, start, goal, "none")
    stuck = windows_plan(
        grid, [start], goal, sharp, movement="none", learnt_rule=False, round_corners=False, search=False
    )
    assert stuck.paths == [None] and stuck.passes > rounded.passes  # no second way past a cut corner
