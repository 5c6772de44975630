"""The rule modules' smaller rules, each against a hand-checked case (issue 65: what make
mutation found no test holding). Paths and numbers here are worked out by hand on maps small
enough to see."""

from __future__ import annotations

import math

import numpy as np
import pytest

from repro.core import astar as astar_module
from repro.core.astar import astar_search, reachable, shortest_path_cells
from repro.core.choose import chosen_path, unbeatable
from repro.core.grid import Movement, encode, encode_batch, octile, path_map
from repro.core.reconstruct import (
    Cleanup,
    cleanup_at_join,
    join_position,
    reconstruct_path,
    remove_zigzags,
    walk,
)

OPEN = np.zeros((5, 5), np.uint8)


def test_a_start_one_step_from_the_goal_joins_at_once_whatever_the_output():
    output = np.ones((5, 5))  # every neighbour scores: a walk that did not join first would wander
    path, forward, backward = walk(output, OPEN, (2, 2), (2, 3))
    assert path == [(2, 2), (2, 3)] and forward == [(2, 2)] and backward == [(2, 3)]


def test_a_stuck_forward_walk_still_lets_the_backward_one_come_all_the_way():
    grid = np.zeros((3, 6), np.uint8)
    output = np.zeros((3, 6))
    output[2, 1:5] = [0.4, 0.5, 0.6, 0.7]  # a ridge climbing towards the goal's side only
    # forward from (0, 0): its neighbours (0, 1), (1, 0), (1, 1) score 0: stuck at once
    path, forward, backward = walk(output, grid, (0, 0), (2, 5))
    assert forward == [(0, 0)]
    assert backward == [(2, 5), (2, 4), (2, 3), (2, 2), (2, 1)]
    assert path is None  # (2, 1) is two steps from (0, 0): the walks never meet
    output[1, 0] = 0.3  # now (2, 1) steps to (1, 0), one step from the stuck start
    path, _, backward = walk(output, grid, (0, 0), (2, 5))
    assert path == [(0, 0), (1, 0), (2, 1), (2, 2), (2, 3), (2, 4), (2, 5)]


def test_zigzags_are_removed_to_the_last_interior_point_and_again_after_each_removal():
    # a staircase whose every corner cuts: three passes of removal leave the diagonal
    stairs = [(0, 0), (0, 1), (1, 1), (1, 2), (2, 2), (2, 3), (3, 3)]
    assert remove_zigzags(stairs, OPEN) == [(0, 0), (1, 1), (2, 2), (3, 3)]
    tail = [(0, 0), (0, 1), (0, 2), (1, 2), (1, 3)]  # the one zig-zag is the last interior point
    assert remove_zigzags(tail, OPEN) == [(0, 0), (0, 1), (1, 2), (1, 3)]
    corner = np.zeros((3, 3), np.uint8)
    corner[0, 1] = 1
    around = [(0, 0), (1, 0), (1, 1), (0, 2)]
    assert remove_zigzags(around, corner, Movement.PAPER) == [(0, 0), (1, 1), (0, 2)]
    assert remove_zigzags(around, corner, Movement.NONE) == around  # no corner cut past (0, 1)


def test_a_search_reads_the_clock_every_4096_expanded_cells(monkeypatch):
    calls = []
    monkeypatch.setattr(astar_module, "check", lambda: calls.append(1))
    grid = np.zeros((100, 100), np.uint8)
    grid[98, 98:] = grid[99, 98] = 1  # the goal walled in: every other cell is expanded
    for tie_break in ("ours", "authors"):
        calls.clear()
        result = astar_search(grid, (0, 0), (99, 99), tie_break=tie_break)
        assert result.expanded == 100 * 100 - 4 and len(calls) == result.expanded // 4096 == 2


def test_expanded_counts_the_cells_taken_off_the_open_list():
    corridor = np.ones((3, 7), np.uint8)
    corridor[1] = 0  # one row: every cell before the goal is expanded once, by either rule
    for tie_break in ("ours", "authors"):
        result = astar_search(corridor, (1, 0), (1, 6), tie_break=tie_break)
        assert result.expanded == 6 and result.cost == 6.0


def test_the_flood_follows_the_corner_rule():
    squeeze = np.array([[0, 1], [1, 0]], np.uint8)
    assert reachable(squeeze, (0, 0)) == {(0, 0)}  # the paper refuses the squeeze
    assert reachable(squeeze, (0, 0), movement="any") == {(0, 0), (1, 1)}
    post = np.array([[0, 1], [0, 0]], np.uint8)
    assert reachable(post, (0, 0), movement="none") == {(0, 0), (1, 0), (1, 1)}


def test_shortest_path_cells_is_a_bool_map_of_every_tied_route():
    cells = shortest_path_cells(np.zeros((2, 3), np.uint8), (0, 0), (1, 2))
    assert cells.dtype == bool  # 1 + sqrt 2 through (0, 1) or through (1, 1)
    assert cells.tolist() == [[True, True, False], [False, True, True]]


@pytest.mark.parametrize(
    ("movement", "expected"),
    [("paper", [True, True, True, False]), ("none", [True, False, False, False]), ("any", [True] * 4)],
)
def test_the_corner_rule_over_its_two_side_cells(movement, expected):
    rule = Movement.parse(movement)
    sides = [(0, 0), (1, 0), (0, 1), (1, 1)]  # (side 1, side 2), 1 = obstacle
    assert [rule.allows(a, b) for a, b in sides] == expected
    first, second = (np.array(v) for v in zip(*sides))
    allowed = rule.allows_all(first, second)
    assert allowed.dtype == bool and allowed.shape == (4,) and allowed.tolist() == expected
    assert rule.permits([True, False]) == expected[2] and rule.permits([False, False]) == expected[3]


def test_the_open_grid_distance_of_two_off_origin_cells():
    assert octile((1, 1), (2, 3)) == pytest.approx(2 + (math.sqrt(2) - 1))
    assert octile((1, 2, 1), (3, 3, 4)) == pytest.approx(math.sqrt(3) + math.sqrt(2) + 1)


def test_a_path_at_the_open_grid_distance_cannot_be_beaten_and_one_step_more_can():
    assert unbeatable([(0, 0), (0, 1), (0, 2)], (0, 0), (0, 2))
    assert not unbeatable([(0, 0), (1, 1), (0, 2)], (0, 0), (0, 2))
    assert not unbeatable(None, (0, 0), (0, 2))


def test_the_chosen_reading_walks_with_the_options_given_and_stops_at_the_bound(monkeypatch):
    from repro.core import choose
    from repro.files import InputError

    walked = []
    real = choose.reconstruct_path
    monkeypatch.setattr(choose, "reconstruct_path", lambda *a, **k: walked.append(1) or real(*a, **k))
    grid = np.zeros((2, 5), np.uint8)
    straight, detour = np.zeros((2, 5)), np.zeros((2, 5))
    straight[0] = 1.0
    detour[0, [0, 4]], detour[1, 1:4] = 1.0, 1.0  # the walk dips through row 1: longer
    path, winner = chosen_path([straight, detour], straight, grid, (0, 0), (0, 4))
    assert winner == 0 and len(walked) == 1  # view 0 at the open grid's distance: no more walks
    walked.clear()
    path, winner = chosen_path([detour, straight], straight, grid, (0, 0), (0, 4))
    assert winner == 1 and len(walked) == 2 and path == [(0, c) for c in range(5)]
    with pytest.raises(InputError, match="join-cleanup"):  # each walk takes the options given
        chosen_path([straight], straight, grid, (0, 0), (0, 4), cleanup="join", repredict=1)


def test_the_clean_up_flags_parse_to_the_whole_path_or_nothing():
    assert Cleanup.parse(True) is Cleanup.PATH and Cleanup.parse(False) is Cleanup.NONE
    assert not Cleanup.NONE and Cleanup.JOIN


def test_the_join_is_the_forward_walks_last_cell_in_the_path():
    path = [(0, 0), (0, 1), (1, 2), (0, 3)]
    assert join_position(path, [(0, 0), (0, 1)]) == 1
    assert join_position(path, [(0, 0)]) == 0
    assert join_position(path, [(0, 0), (0, 1), (1, 2), (0, 3)]) == 3


def test_the_join_clean_up_reaches_exactly_its_window_either_side():
    grid = np.zeros((2, 8), np.uint8)
    # (0, 3) is a zig-zag point (its neighbours (0, 2) and (1, 3) are one step apart), 2 after the join
    after = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (1, 4)]
    assert cleanup_at_join(after, 1, grid, window=1) == after  # one cell either side: out of reach
    assert cleanup_at_join(after, 1, grid, window=2) == [(0, 0), (0, 1), (0, 2), (1, 3), (1, 4)]
    # the window reaching before the path's first cell starts at it: (0, 1) goes, not (1, 1)
    first = [(0, 0), (0, 1), (1, 1), (1, 2), (1, 3)]
    assert cleanup_at_join(first, 1, grid, window=3) == [(0, 0), (1, 1), (1, 2), (1, 3)]
    post = np.zeros((2, 8), np.uint8)
    post[0, 1] = 1
    bent = [(0, 0), (1, 0), (1, 1), (0, 2), (0, 3), (0, 4)]
    assert (1, 0) not in cleanup_at_join(bent, 1, post, window=3)  # the paper's rule cuts past the post
    assert (1, 0) in cleanup_at_join(bent, 1, post, window=3, movement=Movement.NONE)


def test_re_prediction_takes_every_round_it_is_given():
    grid = np.zeros((1, 7), np.uint8)
    passes = []

    def predictor(x):  # the first pass leaves (0, 3) dark again; the second draws the row whole
        passes.append(1)
        out = np.ones(x.shape[:-1])
        if len(passes) < 2:
            out[0, 0, 3] = 0.0
        return out

    first = np.ones((1, 7))
    first[0, 3] = 0.0
    assert reconstruct_path(first, grid, (0, 0), (0, 6), repredict=1, predictor=predictor) is None
    passes.clear()
    path = reconstruct_path(first, grid, (0, 0), (0, 6), repredict=2, predictor=predictor)
    assert path == [(0, c) for c in range(7)] and len(passes) == 2  # two rounds: two passes


def test_the_encodings_are_float32_and_keep_every_goal_and_row_0_start():
    grid = np.zeros((3, 3), np.uint8)
    x = encode(grid, [(0, 0)], [(2, 2), (1, 2)])
    assert x.dtype == np.float32 and x[..., 2].sum() == 2 and x[0, 0, 1] == 1
    maps = np.zeros((1, 3, 3), np.uint8)
    batch = encode_batch(maps, np.array([[[0, 1], [-1, -1]]]), np.array([[[2, 2], [0, 2]]]))
    assert batch.dtype == np.float32
    assert batch[0, ..., 1].tolist() == [[0, 1, 0], [0, 0, 0], [0, 0, 0]]  # (0, 1) kept, padding left out
    assert batch[0, ..., 2].tolist() == [[0, 0, 1], [0, 0, 0], [0, 0, 1]]


def test_a_path_map_is_uint8_ones_on_the_path():
    drawn = path_map((2, 3), [(0, 0), (1, 1)])
    assert drawn.dtype == np.uint8 and drawn.tolist() == [[1, 0, 0], [0, 1, 0]]


def test_windows_chosen_plans_keep_each_ends_shortest_path_turned_back_ties_to_the_lowest_view():
    from repro.core.choose import MEAN, chosen_plans
    from repro.core.views import cell_maps
    from repro.core.windows.plan import WindowPlan

    grid = np.zeros((4, 4), np.uint8)
    ends, target = [(0, 0), (3, 0)], (0, 3)
    straight = {(0, 0): [(0, 0), (0, 1), (0, 2), (0, 3)], (3, 0): [(3, 0), (2, 1), (1, 2), (0, 3)]}
    bent = {(0, 0): [(0, 0), (1, 1), (1, 2), (0, 3)], (3, 0): [(3, 0), (3, 1), (2, 2), (1, 3), (0, 3)]}
    # what each view's plan finds, in the map's frame: view 0 bends end 0 and misses end 1, view 1
    # finds end 1 bent, view 2 both straight, view 3 end 0 straight too (a tie: view 2 keeps it)
    found = {
        0: {(0, 0): bent},
        1: {(3, 0): bent},
        2: {(0, 0): straight, (3, 0): straight},
        3: {(0, 0): straight},
    }
    planned_views = []

    def plan(turned, turned_ends, turned_target):
        view = len(planned_views)
        planned_views.append(view)
        forward, _ = cell_maps(grid.shape, view)
        assert turned.shape == grid.shape and forward(target) == turned_target
        paths = []
        for end in ends:
            table = found.get(view, {}).get(end)
            paths.append(None if table is None else [forward(c) for c in table[end]])
        return WindowPlan(paths=paths, searched=[view == 2, False], routes=[f"v{view}", f"v{view}"])

    mean_paths = [None, None]

    def mean_plan(given, given_ends, given_target):  # the averaged plan, in the map's own frame
        assert given is grid and given_ends == ends and given_target == target
        planned_views.append(MEAN)
        return WindowPlan(paths=list(mean_paths), searched=[False, False], routes=[])

    first, winners = chosen_plans(plan, grid, ends, target, 8, mean_plan)
    assert first.paths == [straight[(0, 0)], straight[(3, 0)]] and winners == [2, 2]
    assert first.searched == [True, False] and first.routes == ["v2", "v2"]
    assert planned_views == [0, 1, 2]  # both ends at the open grid's distance after view 2: stop
    planned_views.clear()
    found[2] = {(0, 0): straight}  # end 1 now only bent (view 1): every view and the mean are asked
    first, winners = chosen_plans(plan, grid, ends, target, 8, mean_plan)
    assert winners == [2, 1] and first.paths[1] == bent[(3, 0)]
    assert planned_views == [0, 1, 2, 3, 4, 5, 6, 7, MEAN]
    found.clear()  # no view finds a path; the mean finds end 1's, and keeps no route
    planned_views.clear()
    mean_paths[1] = straight[(3, 0)]
    first, winners = chosen_plans(plan, grid, ends, target, 8, mean_plan)
    assert winners == [None, MEAN] and first.paths == [None, straight[(3, 0)]]
    assert first.searched == [False, False] and first.routes == [None, None]


def test_the_orders_of_a_diagonal_step_are_its_axis_by_axis_routes():
    from repro.core.moves import orders

    assert orders((1, 0)) == ((),)  # a straight step passes no cell on the way
    assert orders((1, -1)) == (((0, -1),), ((1, 0),))  # col first, or row first
    assert orders((1, 1, -1)) == (
        ((0, 0, -1), (0, 1, -1)),
        ((0, 0, -1), (1, 0, -1)),
        ((0, 1, 0), (0, 1, -1)),
        ((0, 1, 0), (1, 1, 0)),
        ((1, 0, 0), (1, 0, -1)),
        ((1, 0, 0), (1, 1, 0)),
    )


def test_the_ours_tie_break_is_first_in_first_out_among_equal_f_and_h():
    from tests.oracle import free_ends, ours_path

    rng = np.random.default_rng(12)
    differ = 0
    for _ in range(60):
        grid = (rng.random((9, 9)) < 0.2).astype(np.uint8)
        start, goal = free_ends(grid)
        expected = ours_path(grid, start, goal)
        assert astar_search(grid, start, goal, tie_break="ours").path == expected
        differ += astar_search(grid, start, goal, tie_break="authors").path != expected
    assert differ > 0  # the two rules draw different paths on some of these maps
    # a wall with a way round either side: south's first step is pushed (SW) before north's
    # (NW), so first-in, first-out goes south where "the smaller cell first" would go north
    wall = np.zeros((3, 5), np.uint8)
    wall[1, 1:4] = 1
    assert astar_search(wall, (1, 4), (1, 0)).path == [(1, 4), (2, 3), (2, 2), (2, 1), (1, 0)]


def test_a_search_names_its_bad_ends_and_says_how_long_it_took():
    from repro.files import InputError

    grid = np.zeros((3, 3), np.uint8)
    grid[0, 0] = 1
    with pytest.raises(InputError, match=r"^start \(0, 0\) is on an obstacle"):
        astar_search(grid, (0, 0), (2, 2))
    with pytest.raises(InputError, match=r"^goal \(0, 0\) is on an obstacle"):
        astar_search(grid, (2, 2), (0, 0), tie_break="authors")
    with pytest.raises(InputError, match=r"^goal \(0, 0\) is on an obstacle"):
        reachable(grid, (0, 0))  # the flood runs from the goal
    with pytest.raises(InputError, match="paper, none, any"):
        Movement.parse("diagonal")
    walled = np.zeros((3, 3), np.uint8)
    walled[1] = 1
    for tie_break in ("ours", "authors"):
        for goal in ((2, 2), (0, 2)):  # unreachable, then found
            result = astar_search(walled, (0, 0), goal, tie_break=tie_break)
            assert isinstance(result.search_seconds, float) and 0 <= result.search_seconds < 10


def test_validation_refuses_cells_off_the_map_a_wrong_start_and_an_obstacle_start():
    from repro.core.grid import validate_path

    grid = np.zeros((3, 3), np.uint8)
    assert validate_path(grid, [(0, 0), (1, 1), (2, 2)], (0, 0), (2, 2))
    assert not validate_path(grid, [(0, 0), (-1, 0), (0, 0)], (0, 0), (0, 0))  # off the top
    assert not validate_path(grid, [(2, 2), (3, 2), (2, 2)], (2, 2), (2, 2))  # off the bottom
    assert not validate_path(grid, [(0, 1), (1, 1), (2, 2)], (0, 0), (2, 2))  # starts elsewhere
    blocked = grid.copy()
    blocked[0, 0] = 1
    assert not validate_path(blocked, [(0, 0), (1, 1), (2, 2)], (0, 0), (2, 2))


def test_the_walk_alone_follows_the_corner_rule_it_is_given():
    grid = np.zeros((2, 2), np.uint8)
    grid[0, 1] = 1
    output = np.ones((2, 2))
    assert walk(output, grid, (0, 0), (1, 1), Movement.PAPER)[0] == [(0, 0), (1, 1)]
    assert walk(output, grid, (0, 0), (1, 1), Movement.NONE)[0] == [(0, 0), (1, 0), (1, 1)]
