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
from repro.core.reconstruct import reconstruct_path
from repro.core.views import Views
from repro.data.maps3d import column_map
from tests.oracle import free_ends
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


def test_the_chosen_3d_path_is_the_shortest_candidate_and_the_lowest_view_of_equal_ones():
    """Each view's walk and the mean's, measured here, against the planner's choice: the
    shortest wins, ties to the lowest view (a rule that took the last, or a longer one, fails)."""

    def noisy(x):  # each view's path faint under noise fixed by what the view shows
        noise = [np.random.default_rng(list(v.astype(np.uint8).tobytes())).random(v.shape[:-1]) for v in x]
        return (0.4 * oracle(x) + np.stack(noise)).astype(np.float32)

    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(12):
        grid = column_map(N, rng)
        start, goal = free_ends(grid)
        if astar(grid, start, goal) is None:
            continue
        outputs = Views(FunctionPredictor(noisy), 8).each_view(encode(grid, [start], goal)[None])[:, 0]
        candidates = [*outputs, np.mean(outputs, axis=0, dtype=np.float64).astype(np.float32)]
        lengths = []
        for output in candidates:
            path = reconstruct_path(output, grid, start, goal)
            lengths.append(np.inf if path is None else path_length(path))
        chosen = Planner(FunctionPredictor(noisy), PlanOptions(symmetries=8, fallback=None)).plan(
            grid, [start], goal
        )
        found = chosen.paths[0]
        if np.isinf(min(lengths)):
            assert found.path is None
            continue
        first = next(i for i, length in enumerate(lengths) if length <= min(lengths) + 1e-9)
        if unbeatable(found.path, start, goal):  # view 0 at the bound stops the search early
            first = next(i for i, length in enumerate(lengths) if length <= octile(start, goal) + 1e-6)
        assert found.view == ("mean" if first == 8 else first)
        assert path_length(found.path) == pytest.approx(lengths[first])
        checked += 1
    assert checked >= 6
