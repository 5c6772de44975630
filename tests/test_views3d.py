"""Symmetric views of 3D maps (issue 56 with issue 54's reading): turned in the (row, col) plane,
every floor alike, and read as in 2D: averaged, or chosen."""

from __future__ import annotations

import numpy as np
import pytest

from repro.core.astar import astar
from repro.core.choose import unbeatable
from repro.core.grid import encode, octile, path_length, validate_path
from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import FunctionPredictor
from repro.core.views import Views
from repro.data.maps3d import column_map
from tests.oracle import oracle3d as oracle

N = 5
OPEN = np.zeros((N, N, N), np.uint8)
START, GOAL = (0, 0, 0), (2, 0, 4)


def test_a_3d_map_turns_in_its_row_col_plane_and_back_with_its_floors_kept():
    grid = column_map(N, np.random.default_rng(3))
    x = encode(grid, [START], GOAL)[None]
    shown = []

    def obstacles(batch):
        shown.extend(batch)
        return batch[..., 0]

    outputs = Views(FunctionPredictor(obstacles), 8).each_view(x)
    assert outputs.shape == (8, 1, N, N, N)
    assert all(np.array_equal(o[0], grid) for o in outputs)  # each turned back into the map's frame
    for view in shown:  # each view is a map of columns on the same floor: z never turns
        heights = view[..., 0].sum(axis=0)
        assert sorted(heights.ravel()) == sorted(grid.sum(axis=0).ravel())
        assert np.all(np.diff(view[..., 0], axis=0) <= 0)  # every column still stands on z = 0
    assert len({v.tobytes() for v in shown}) > 1


def test_the_chosen_reading_finds_in_a_turned_view_what_view_0_misses():
    # the network answers only where its view's start lies right of its goal; view 0 has it left
    blind = FunctionPredictor(lambda x: oracle(x, when=lambda s, g: s[2] > g[2]))
    one = Planner(blind, PlanOptions(fallback=None)).plan(OPEN, [START], GOAL)
    assert one.paths[0].path is None
    chosen = Planner(blind, PlanOptions(symmetries=8, fallback=None)).plan(OPEN, [START], GOAL)
    found = chosen.paths[0]
    assert found.view not in (0, None) and validate_path(OPEN, found.path, START, GOAL)
    assert path_length(found.path) == pytest.approx(octile(START, GOAL))
    assert (
        chosen.passes == 2 and chosen.views == "best" and chosen.to_json()["paths"][0]["view"] == found.view
    )


def test_a_3d_plan_whose_view_0_walk_cannot_be_beaten_predicts_no_other_view():
    calls = []
    seeing = FunctionPredictor(lambda x: calls.append(len(x)) or oracle(x))
    result = Planner(seeing, PlanOptions(symmetries=8)).plan(OPEN, [START], GOAL)
    assert calls == [1] and result.passes == 1 and result.paths[0].view == 0
    assert unbeatable(result.paths[0].path, START, GOAL)


def test_the_averaged_reading_of_3d_views_walks_their_mean():
    calls = []
    seeing = FunctionPredictor(lambda x: calls.append(len(x)) or oracle(x))
    result = Planner(seeing, PlanOptions(symmetries=4, views="mean")).plan(OPEN, [START], GOAL)
    assert calls == [4] and result.views == "mean" and result.paths[0].view is None  # one batch
    assert validate_path(OPEN, result.paths[0].path, START, GOAL)


def test_chosen_3d_paths_are_never_longer_than_one_views_on_random_column_maps():
    rng = np.random.default_rng(5)
    weights = rng.normal(0, 1, 3).astype(np.float32)

    def noisy(x):  # a fixed, orientation-blind scoring: each view errs in its own frame
        return oracle(x) * 0.6 + np.tanh(x @ weights) * 0.3 + rng.random(x.shape[:-1]) * 0.2

    for _ in range(6):
        grid = column_map(N, rng)
        free = [tuple(int(v) for v in c) for c in np.argwhere(grid == 0)]
        start, goal = free[0], free[-1]
        if astar(grid, start, goal, tie_break="authors") is None or start == goal:
            continue
        state = rng.bit_generator.state
        one = Planner(FunctionPredictor(noisy), PlanOptions(fallback=None)).plan(grid, [start], goal)
        rng.bit_generator.state = state  # view 0 of the chosen plan sees the same noise
        best = Planner(FunctionPredictor(noisy), PlanOptions(symmetries=8, fallback=None)).plan(
            grid, [start], goal
        )
        if one.paths[0].path is not None:
            assert best.paths[0].path is not None
            assert path_length(best.paths[0].path) <= path_length(one.paths[0].path) + 1e-9
