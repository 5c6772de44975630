"""Maps past the network's reach (``repro.core.windows``, ``--mode windows``)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from repro.core.astar import astar, path_length
from repro.core.views import turn
from repro.core.windows.coarse import coarse_grid
from repro.core.windows.geometry import line, octile, pulled, straighten
from repro.data import worlds
from tests.conftest import ROOT
from tests.oracle import Oracle, blind, dijkstra_costs, is_legal_path, windows_plan
from tests.plan_cli import run

RESIZABLE = ROOT / "export" / "fcn_20_float32_resizable.tflite"


def test_pooling_blocks_a_coarse_cell_where_half_its_cells_are():
    grid = np.array(
        [
            [1, 1, 0, 0, 1],
            [1, 0, 0, 0, 0],
            [0, 0, 1, 1, 0],
            [0, 0, 0, 1, 0],
        ],
        np.uint8,
    )
    # 2x2 blocks: 3/4, 0/4, (1 + padding 1)/4 ; 0/4, 3/4, (0 + padding 2)/4
    assert coarse_grid(grid, 2).tolist() == [[1, 0, 1], [0, 1, 1]]
    assert coarse_grid(grid, 2, blocked_share=0.8).tolist() == [[0, 0, 0], [0, 0, 0]]


def test_a_line_is_as_short_as_any_path_on_open_ground():
    for a, b in [((0, 0), (3, 7)), ((5, 5), (0, 1)), ((2, 2), (2, 9)), ((4, 0), (0, 4))]:
        cells = line(a, b)
        assert cells[0] == a and cells[-1] == b
        assert all(max(abs(p[0] - q[0]), abs(p[1] - q[1])) == 1 for p, q in zip(cells, cells[1:]))
        assert math.isclose(path_length(cells), octile(a, b))
    assert math.isclose(octile((0, 0), (3, 7)), 4 + 3 * math.sqrt(2))


def test_straightening_shortens_a_staircase_and_keeps_clear_of_obstacles():
    open_ground = np.zeros((6, 6), np.uint8)
    stairs = [(0, 0), (0, 1), (1, 1), (1, 2), (2, 2), (2, 3), (3, 3)]
    straight = straighten(stairs, open_ground)
    assert straight == [(0, 0), (1, 1), (2, 2), (3, 3)]
    walled = open_ground.copy()
    walled[1:3, 1:3] = 1  # the diagonal is blocked: the way round stays
    around = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (2, 3), (3, 3)]
    kept = straighten(around, walled)
    assert is_legal_path(walled, kept, (0, 0), (3, 3)) and path_length(kept) <= path_length(around)
    assert math.isclose(path_length(kept), dijkstra_costs(walled, (0, 0))[3, 3])


def test_string_pulling_keeps_the_turn_round_an_obstacle():
    grid = np.zeros((5, 5), np.uint8)
    grid[0:4, 2] = 1
    path = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 1), (4, 2), (4, 3), (3, 4), (2, 4), (1, 4), (0, 4)]
    turns = pulled(path, grid)
    assert turns[0] == (0, 0) and turns[-1] == (0, 4) and 3 <= len(turns) < len(path)
    assert (4, 2) in turns or (4, 1) in turns or (4, 3) in turns  # it still goes below the wall


@pytest.mark.parametrize("symmetry", range(8))
def test_each_view_of_a_window_turns_back_exactly(symmetry):
    x = np.random.default_rng(symmetry).random((7, 7, 3))
    assert np.array_equal(turn(turn(x, symmetry), symmetry, inverse=True), x)
    assert symmetry == 0 or not np.array_equal(turn(x, symmetry), x)


def test_a_perfect_network_through_windows_gives_legal_near_optimal_paths_from_every_start():
    starts, goal = [(0, 0), (59, 0), (0, 59)], (59, 59)
    for seed in range(20):  # the first map where every start reaches the goal
        grid = worlds.random_density(60, np.random.default_rng(seed))
        for cell in (*starts, goal):
            grid[cell] = 0
        if np.isfinite(dijkstra_costs(grid, goal)[tuple(zip(*starts))]).all():
            break
    oracle = Oracle()
    planned = windows_plan(grid, starts, goal, oracle)
    for start, path in zip(starts, planned.paths):
        cost = dijkstra_costs(grid, start)[goal]
        assert path is not None and is_legal_path(grid, path, start, goal)
        assert path_length(path) <= 1.05 * cost
    assert planned.passes == oracle.calls and planned.passes > len(starts)
    assert planned.output.shape == grid.shape and planned.output.max() == 1.0


def test_every_window_map_is_padded_to_the_window_with_obstacles():
    seen = []

    def spy(x):
        seen.append(x.shape)
        assert x[..., 0][:, 10:, :].min() == 1  # rows past the 10 x 30 map: obstacles
        return Oracle()(x)

    grid = np.zeros((10, 30), np.uint8)
    planned = windows_plan(grid, [(0, 0)], (9, 29), spy, window=12)
    assert planned.paths[0] is not None and {shape[1:] for shape in seen} == {(12, 12, 3)}
    assert sum(shape[0] for shape in seen) == planned.passes > len(seen) == planned.calls  # batches


@pytest.mark.parametrize("settings", [{}, {"tries": 1, "commit": 4, "replans": 1}, {"symmetries": (0, 2)}])
def test_a_network_that_finds_nothing_ends_within_its_budget_and_counts_what_it_ran(settings):
    from repro.core.windows import WindowsConfig

    config = WindowsConfig(**settings)
    grid = np.zeros((64, 64), np.uint8)
    ran = []

    def counted(x):  # the maps each call really ran
        ran.append(len(x))
        return blind(x)

    # Without the exit search, which tests/test_search.py bounds on its own.
    receding = windows_plan(grid, [(0, 0)], (63, 63), counted, batched=False, search=False, **settings)
    assert receding.paths == [None] and receding.passes == sum(ran) and receding.calls == len(ran)
    # The receding window gives up within a bound on the diagonal route, whatever the settings:
    # each window along it tried at most ``tries`` times per route planned, one coarse pass a
    # view per route.
    routes = config.replans + 1
    fine = config.tries * (math.ceil(63 * math.sqrt(2) / config.commit) + 1) * routes
    assert config.tries <= receding.passes <= fine + routes * len(config.symmetries)
    # Batched, the legs between the stations are tried in each view (one call a view) before the
    # receding window takes over: at least one leg a view more, at most one a station spacing
    # of the corner-to-corner diagonal.
    ran.clear()
    batched = windows_plan(grid, [(0, 0)], (63, 63), counted, search=False, **settings)
    assert batched.paths == [None] and batched.passes == sum(ran)
    views = len(config.symmetries)
    extra = batched.passes - receding.passes
    assert views <= extra <= views * math.ceil(63 / config.spacing(20) + 1)
    assert batched.calls == receding.calls + views


def test_a_map_within_the_window_gets_the_papers_single_pass_first():
    oracle = Oracle()
    grid = np.zeros((15, 15), np.uint8)
    planned = windows_plan(grid, [(0, 0), (14, 0)], (7, 14), oracle, tighten=False, straighten=False)
    assert planned.passes == 1 and oracle.calls == 1 and all(planned.paths)


def test_the_second_sweep_runs_with_straightening_off(monkeypatch):
    # issue 55: the sweep (tighten) was gated on straighten, so straighten=False dropped it too
    from repro.core.windows import finishing

    sweeps = []
    real = finishing.tighten
    monkeypatch.setattr(finishing, "tighten", lambda *args, **kw: sweeps.append(1) or real(*args, **kw))
    grid = np.zeros((15, 15), np.uint8)
    windows_plan(grid, [(0, 0), (14, 0)], (7, 14), Oracle(), tighten=True, straighten=False)
    assert len(sweeps) == 2  # one a start
    sweeps.clear()
    windows_plan(grid, [(0, 0), (14, 0)], (7, 14), Oracle(), tighten=False, straighten=False)
    assert sweeps == []


@pytest.mark.slow  # asserts the shipped model's quality: retraining must not break make test
def test_the_shipped_model_plans_a_48_map_through_windows_and_a_small_one_in_one_pass():
    from repro.core.planner import Planner, PlanOptions
    from repro.core.runtime import LiteRTPredictor

    planner = Planner(LiteRTPredictor(RESIZABLE))
    grid, start, goal, optimum, _ = worlds.tasks("density 0.2-0.3, opposite corners", 48, 1, seed=5)[0]
    result = planner.plan(grid, [start], goal)  # auto: 48 > 20
    path = result.paths[0].path
    assert result.mode == "windows" and is_legal_path(grid, path, start, goal) and result.passes > 2
    assert path_length(path) <= 1.1 * path_length(optimum) and result.prediction.shape == grid.shape
    small = planner.plan(np.zeros((12, 12), np.uint8), [(0, 0)], (11, 11))
    assert small.mode == "single" and small.passes == 1
    with pytest.raises(ValueError, match="mode"):
        PlanOptions(mode="tiles")


@pytest.mark.slow  # asserts the shipped model's quality: retraining must not break make test
def test_a_fixed_size_file_plans_a_large_map_through_windows_of_its_size():
    from repro.core.planner import Planner
    from repro.core.runtime import LiteRTPredictor

    planner = Planner(LiteRTPredictor(ROOT / "export" / "fcn_20_float32.tflite"))
    grid = np.zeros((30, 30), np.uint8)
    grid[10, :25] = 1
    result = planner.plan(grid, [(0, 0)], (29, 0))
    assert is_legal_path(grid, result.paths[0].path, (0, 0), (29, 0)) and result.passes > 1
    assert planner.window == 20 and result.mode == "windows"


@pytest.mark.slow  # asserts the shipped model's quality: retraining must not break make test
def test_plan_reports_the_mode_and_its_passes(tmp_path, capsys):
    grid = worlds.random_density(40, np.random.default_rng(1))
    grid[0, 0] = grid[39, 39] = 0
    (tmp_path / "m.txt").write_text("\n".join("".join("#" if v else "." for v in row) for row in grid))
    argv = ["--map", str(tmp_path / "m.txt"), "--start", "0,0", "--goal", "39,39", "--compare"]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "windows mode:" in out and "network passes" in out  # several: plural
    code, out, _ = run(capsys, *argv, "--json")
    record = json.loads(out)
    assert record["mode"] == "windows" and record["passes"] > 1 and record["paths"][0]["source"] == "fcn"
    assert record["paths"][0]["ratio"] < 1.1
    code, out, _ = run(capsys, *argv, "--json", "--mode", "single")
    assert json.loads(out)["mode"] == "single" and json.loads(out)["passes"] == 1


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--mode", "windows", "--repredict", "2"], "--repredict works on the single pass"),
        (["--mode", "windows", "--join-cleanup"], "--join-cleanup works on the single pass"),
        # auto chose the windows: the message names auto and the way out, not an option never given
        (["--repredict", "2"], "passes the window of 20 cells (mode auto); pass --mode single"),
        (["--window", "1"], "--window must be at least 5"),
    ],
)
def test_options_the_windows_cannot_take_are_one_line_and_exit_2(tmp_path, capsys, extra, message):
    (tmp_path / "m.txt").write_text("\n".join("." * 30 for _ in range(30)))
    argv = ["--map", str(tmp_path / "m.txt"), "--start", "0,0", "--goal", "29,29", *extra]
    code, _, err = run(capsys, *argv)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow  # asserts the shipped model's quality: retraining must not break make test
def test_the_arena_benchmark_map_is_planned_by_the_network_through_windows(movingai_dir, capsys):
    argv = ["--map", str(movingai_dir / "arena.map"), "--start", "5,39", "--goal", "39,3"]
    code, out, _ = run(capsys, *argv, "--corner-rule", "none", "--compare", "--json")
    record = json.loads(out)
    assert code == 0 and record["mode"] == "windows" and record["paths"][0]["source"] == "fcn"
    assert record["paths"][0]["length"] <= 1.05 * 50.08326111  # the scenario file's optimum


def test_pooling_keeps_a_one_wide_corridor_that_the_share_alone_loses():
    grid = np.ones((8, 8), np.uint8)
    grid[1, :] = 0  # a corridor along row 1 ...
    grid[1:, 6] = 0  # ... turning down column 6
    assert coarse_grid(grid, 4).tolist() == [[1, 1], [1, 1]]  # 4 and 6 of 16 cells free: blocked
    assert coarse_grid(grid, 4, corridors=True).tolist() == [[0, 0], [1, 0]]  # the L survives
    dead_end = np.ones((3, 3), np.uint8)
    dead_end[0, 1] = 0  # free cells touching one side only do not cross the block
    assert coarse_grid(dead_end, 3, corridors=True).tolist() == [[1]]
    dead_end[1:, 1] = 0  # top to bottom: they do
    assert coarse_grid(dead_end, 3, corridors=True).tolist() == [[0]]


def test_window_goals_fixed_along_the_route_are_free_and_within_one_spacing():
    from repro.core.windows import WindowsConfig
    from repro.core.windows.stations import stations as fixed_stations

    grid = np.zeros((40, 60), np.uint8)
    grid[5:35, 30] = 1  # a wall the route passes below
    route = [(0, 0), (37, 30), (39, 59)]
    spacing = WindowsConfig().spacing(20)
    stations = fixed_stations(grid, route, (0, 0), (39, 59), 20, spacing, "paper")
    assert stations[0] == (0, 0) and stations[-1] == (39, 59) and len(set(stations)) == len(stations)
    assert all(grid[s] == 0 for s in stations)
    gaps = [max(abs(a[0] - b[0]), abs(a[1] - b[1])) for a, b in zip(stations, stations[1:])]
    assert max(gaps) <= spacing and min(gaps[:-1]) >= spacing - 1  # as far apart as the spacing lets
    assert math.ceil(39 / spacing) <= len(stations) - 1 <= 2 * math.ceil(59 / spacing)
    assert any(s[0] >= 35 for s in stations if 25 <= s[1] <= 35)  # they follow the route round the wall


def test_the_batched_windows_give_the_paths_of_the_windows_one_by_one():
    from repro.core.predictor import FunctionPredictor
    from repro.core.runtime import LiteRTPredictor

    model = LiteRTPredictor(RESIZABLE)
    one_by_one = FunctionPredictor(lambda x: np.concatenate([model(x[i : i + 1]) for i in range(len(x))]))
    for seed in (3, 4):
        grid, start, goal, _, _ = worlds.tasks("density 0.2-0.3, opposite corners", 48, 1, seed=seed)[0]
        batched = windows_plan(grid, [start], goal, model)
        single = windows_plan(grid, [start], goal, one_by_one)
        assert batched.paths == single.paths and batched.passes == single.passes
        assert batched.calls < batched.passes and np.array_equal(batched.output, single.output)
        if batched.paths[0] is not None:
            assert is_legal_path(grid, batched.paths[0], start, goal)


def test_batched_windows_of_a_perfect_network_take_fewer_calls_and_passes_than_the_receding_window():
    grid = worlds.random_density(64, np.random.default_rng(2))
    start, goal = (0, 0), (63, 63)
    grid[start] = grid[goal] = 0
    cost = dijkstra_costs(grid, start)[goal]
    assert np.isfinite(cost)
    receding = windows_plan(grid, [start], goal, Oracle(), batched=False)
    batched = windows_plan(grid, [start], goal, Oracle())
    for planned in (receding, batched):
        path = planned.paths[0]
        assert is_legal_path(grid, path, start, goal) and path_length(path) <= 1.05 * cost
    assert receding.calls == receding.passes and batched.calls < batched.passes <= receding.passes
    # the walks alone (the second sweep skips the stretches already straight in both)
    receding = windows_plan(grid, [start], goal, Oracle(), batched=False, tighten=False)
    batched = windows_plan(grid, [start], goal, Oracle(), tighten=False)
    assert batched.calls < batched.passes < receding.passes == receding.calls


# Mazes and the text generator's p_o = 0.6 maps are left out here: their corridors' topology is
# lost in the pooled map, so even a perfect network's coarse route can lead into a wall (README,
# "Maps of any size"); the exit search plans them (tests/test_search.py).
SUITE_WINDOWS_HOLD = [f for f in worlds.FAMILIES if not f.startswith(("mazes", "text generator"))]


@pytest.mark.parametrize("family", SUITE_WINDOWS_HOLD)
def test_every_open_family_of_the_user_map_suite_is_planned_through_windows_by_a_perfect_network(family):
    # The suite's machinery on each family at a small size: with a perfect network the windows
    # reach the goal near the optimum, in batches.
    for grid, start, goal, optimum, _ in worlds.tasks(family, 40, 3, seed=29):
        planned = windows_plan(grid, [start], goal, Oracle())
        path = planned.paths[0]
        assert path is not None and is_legal_path(grid, path, start, goal)
        assert path_length(path) <= 1.05 * path_length(optimum) + 1e-9 and planned.calls < planned.passes


def test_a_window_goal_is_one_a_path_inside_the_window_reaches():
    from repro.core.windows.passes import candidates

    grid = np.zeros((10, 10), np.uint8)
    grid[:, 5] = 1  # a wall: the cells right of it are nearer the target but cut off in this window
    cells = candidates(grid, (0, 0), 10, (0, 0), (0, 9), 3, "paper")
    assert cells and all(c[1] < 5 for c in cells) and cells[0] == (0, 4)
    grid[9, 5] = 0  # a gap at the bottom joins both sides inside the window
    assert candidates(grid, (0, 0), 10, (0, 0), (0, 9), 1, "paper") == [(0, 9)]


def test_a_map_within_one_window_gets_the_straight_lines_of_the_finishing():
    # A network that wanders: its output marks a detour along the top and right edges.
    def wandering(x):
        out = np.zeros(x.shape[:3], np.float32)
        out[:, 0, :] = out[:, :, -1] = 1.0
        return out

    grid = np.zeros((12, 12), np.uint8)
    walked = windows_plan(grid, [(0, 0)], (11, 11), wandering, window=12, straighten=False)
    straight = windows_plan(grid, [(0, 0)], (11, 11), wandering, window=12)
    assert math.isclose(path_length(walked.paths[0]), 20 + math.sqrt(2))  # along two edges
    assert math.isclose(path_length(straight.paths[0]), 11 * math.sqrt(2))  # the diagonal
    assert is_legal_path(grid, straight.paths[0], (0, 0), (11, 11)) and straight.passes == 1
    assert straight.output.max() == 1.0  # the pass's output is the plan's


def test_with_several_starts_in_one_window_each_walk_is_predicted_again_alone():
    # A network that mixes its starts up: given several, it draws the first start's path
    # through the wall's far gap and joins the others to it; given one, the optimum, through
    # the near gap. The detour is too long for the finishing's straight lines to undo.
    grid = np.zeros((16, 16), np.uint8)
    grid[:, 8] = 1
    grid[1, 8] = grid[14, 8] = 0
    far_only = grid.copy()
    far_only[14, 8] = 1
    starts, goal = [(0, 0), (15, 0)], (15, 15)

    def mixed_up(x):
        out = np.zeros(x.shape[:3], np.float32)
        for b, sample in enumerate(x):
            found = [tuple(int(v) for v in s) for s in np.argwhere(sample[..., 1] > 0)]
            end = tuple(int(v) for v in np.argwhere(sample[..., 2] > 0)[0])
            legs = [(found[0], end, grid if len(found) == 1 else far_only)]
            legs += [(s, found[0], far_only) for s in found[1:]]
            for a, z, world in legs:
                out[b][tuple(np.transpose(astar(world, a, z)))] = 1.0
        return out

    optimum = path_length(astar(grid, starts[1], goal))
    shared = windows_plan(grid, starts, goal, mixed_up, tighten=False)
    alone = windows_plan(grid, starts, goal, mixed_up)
    assert path_length(shared.paths[1]) > 1.5 * optimum  # along the first start's trace
    assert math.isclose(path_length(alone.paths[1]), optimum)
    assert is_legal_path(grid, alone.paths[1], starts[1], goal)
    assert math.isclose(path_length(alone.paths[0]), path_length(astar(grid, starts[0], goal)))


def test_each_step_is_switched_by_its_setting_alone():
    from repro.core.windows import WindowsConfig

    grid = np.zeros((48, 48), np.uint8)
    grid[10:40, 24] = 1  # one wall: the route goes round one end
    start, goal = (24, 2), (24, 45)
    oracle = Oracle()
    base = windows_plan(grid, [start], goal, oracle)
    assert base.paths[0] is not None and is_legal_path(grid, base.paths[0], start, goal)
    # No stations: the receding window alone walks it, one window a call (batched windows
    # share calls: test_batched_windows_of_a_perfect_network_take_fewer_calls_and_passes...).
    receding = windows_plan(grid, [start], goal, Oracle(), batched=False)
    assert receding.paths[0] is not None and receding.passes == receding.calls
    # No finishing: the joined walks as they are, never shorter than the finished path (on the
    # network's pooled route, whose paths get the second sweep; on a graph route it is
    # graph_tighten's: only where the joined walks are longer than the route by that share).
    pooled = windows_plan(grid, [start], goal, Oracle(), route="pooled")
    raw = windows_plan(grid, [start], goal, Oracle(), route="pooled", tighten=False, straighten=False)
    assert path_length(raw.paths[0]) >= path_length(pooled.paths[0]) - 1e-9 and raw.passes < pooled.passes
    swept = windows_plan(grid, [start], goal, Oracle(), graph_tighten=0.0)
    assert swept.passes > base.passes and base.routes == swept.routes == ["graph"]
    # Fewer views: a network that finds nothing is tried in fewer views before giving up.
    assert (
        windows_plan(grid, [start], goal, blind, symmetries=(0,), search=False).passes
        < windows_plan(grid, [start], goal, blind, search=False).passes
    )
    # A setting out of range is one line, before any pass.
    with pytest.raises(ValueError, match="^window must be at least 7 cells"):
        WindowsConfig(margin=3, window=6)
