"""The exit search of the windows (``repro.core.windows.search``, ``tiles``): stations where the
coarse route fails, from one labelling of the map's tiles."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from repro.core.astar import path_length
from repro.core.grid import Movement
from repro.core.windows import DEFAULT_WINDOW, WindowsConfig
from repro.core.windows.passes import box
from repro.core.windows.search import fewer_stations
from repro.core.windows.tiles import search_chain, tile_graph
from repro.data import worlds
from tests.conftest import ROOT
from tests.oracle import Oracle, blind, dijkstra_costs, is_legal_path, windows_plan

RESIZABLE = ROOT / "export" / "fcn_20_float32_resizable.tflite"
TILE = WindowsConfig().search_tile(DEFAULT_WINDOW)  # the search's tile side


def serpentine(n: int = 32) -> np.ndarray:
    """Walls one cell wide every other row, each open at one end, the ends alternating: one
    corridor, one cell wide, that runs the whole map back and forth (a 1-wide maze)."""
    grid = np.zeros((n, n), np.uint8)
    for k, row in enumerate(range(1, n - 1, 2)):
        grid[row, :] = 1
        grid[row, n - 1 if k % 2 == 0 else 0] = 0
    return grid


def joined_in_window(grid, a, b, window=DEFAULT_WINDOW) -> bool:
    """Whether a path inside the window of the leg a -> b joins its ends (scipy's Dijkstra)."""
    r0, c0 = box(grid.shape, a, b, window)
    view = grid[r0 : r0 + window, c0 : c0 + window]
    return bool(np.isfinite(dijkstra_costs(view, (a[0] - r0, a[1] - c0))[b[0] - r0, b[1] - c0]))


def random_task(rng):
    n, m = int(rng.integers(12, 40)), int(rng.integers(12, 40))
    grid = (rng.random((n, m)) < rng.uniform(0.2, 0.45)).astype(np.uint8)
    start, goal = (0, 0), (n - 1, m - 1)
    grid[start] = grid[goal] = 0
    return grid, start, goal


def test_the_search_finds_a_chain_wherever_a_path_joins_the_ends_and_none_elsewhere():
    rng = np.random.default_rng(30)
    checked = {True: 0, False: 0}
    for draw in range(24):
        grid, start, goal = random_task(rng)
        joined = bool(np.isfinite(dijkstra_costs(grid, start)[goal]))
        chain = search_chain(grid, start, goal, TILE, "paper")
        assert (chain is not None) == joined, draw
        checked[joined] += 1
        if chain is None:
            continue
        assert chain[0] == start and chain[-1] == goal and len(set(chain)) == len(chain)
        for a, b in zip(chain, chain[1:]):
            # each station in the tile of the one before or one step past it, joined inside its window
            assert max(abs(a[0] - b[0]), abs(a[1] - b[1])) <= TILE + 1  # its tile and the step out of it
            assert joined_in_window(grid, a, b)
    assert checked[True] >= 5 and checked[False] >= 5  # both answers were put to the test


@pytest.mark.parametrize("movement", ["paper", "none", "any"])
def test_each_tiles_components_are_the_cells_a_path_inside_the_tile_joins(movement):
    rng = np.random.default_rng(31)
    for _ in range(6):
        grid, _, _ = random_task(rng)
        tile = int(rng.integers(1, 8))
        labels = tile_graph(grid, tile, Movement(movement)).labels
        for top in range(0, grid.shape[0], tile):
            for left in range(0, grid.shape[1], tile):
                view = grid[top : top + tile, left : left + tile]
                for a in [tuple(c) for c in np.argwhere(view == 0)][:4]:
                    reached = np.isfinite(dijkstra_costs(view, a, movement))
                    same = labels[top : top + tile, left : left + tile] == labels[top + a[0], left + a[1]]
                    assert np.array_equal(same, reached)


def test_fewer_stations_keeps_legs_within_the_reach_that_a_path_inside_their_window_joins():
    rng = np.random.default_rng(32)
    reach = WindowsConfig().reach(DEFAULT_WINDOW)
    merged = 0
    for _ in range(20):
        grid, start, goal = random_task(rng)
        chain = search_chain(grid, start, goal, TILE, "paper")
        if chain is None:
            continue
        fewer = fewer_stations(grid.shape, chain, DEFAULT_WINDOW, reach, TILE)
        assert fewer[0] == start and fewer[-1] == goal and set(fewer) <= set(chain)
        merged += len(chain) - len(fewer)
        for a, b in zip(fewer, fewer[1:]):
            assert max(abs(a[0] - b[0]), abs(a[1] - b[1])) <= reach and joined_in_window(grid, a, b)
    assert merged > 0  # some legs were merged


def test_each_legs_window_holds_its_tile_and_the_step_past_it():
    for window in (5, 7, 12, DEFAULT_WINDOW):
        tile = WindowsConfig().search_tile(window)
        for n in (window, window + 3, 64):
            for top, left in [(0, 0), (tile, 2 * tile), ((n - 1) // tile * tile, (n - 1) // tile * tile)]:
                cells = [(top + i, left + j) for i in range(tile) for j in range(tile)]
                cells = [c for c in cells if c[0] < n and c[1] < n]
                ring = [
                    (r, c)
                    for r in range(top - 1, top + tile + 1)
                    for c in range(left - 1, left + tile + 1)
                    if 0 <= r < n and 0 <= c < n
                ]
                for a in cells:
                    for b in ring:
                        r0, c0 = box((n, n), a, b, window)
                        rect = [*cells, b]
                        assert all(r0 <= r < r0 + window and c0 <= c < c0 + window for r, c in rect)


def test_a_one_wide_maze_the_coarse_route_loses_is_planned_on_its_only_route():
    grid = serpentine(32)
    start, goal = (0, 0), (31, 0)
    optimum = dijkstra_costs(grid, start)[goal]
    without = windows_plan(grid, [start], goal, Oracle(), route="pooled", search=False)
    assert without.paths == [None]  # the pooled map opens the walls: the route leads into them
    planned = windows_plan(grid, [start], goal, Oracle(), route="pooled")
    path = planned.paths[0]
    assert planned.searched == [True] and is_legal_path(grid, path, start, goal)
    assert path_length(path) == pytest.approx(optimum)  # a maze has one route
    # The route by true distances follows the maze itself: no search needed.
    by_graph = windows_plan(grid, [start], goal, Oracle(), search=False)
    assert by_graph.routes == ["graph"] and is_legal_path(grid, by_graph.paths[0], start, goal)
    assert path_length(by_graph.paths[0]) == pytest.approx(optimum)


@pytest.mark.parametrize("family", [f for f in worlds.FAMILIES if f.startswith(("mazes", "text generator"))])
def test_a_perfect_network_plans_the_maze_families_through_the_search(family):
    for grid, start, goal, optimum, _ in worlds.tasks(family, 40, 3, seed=30):
        path = windows_plan(grid, [start], goal, Oracle()).paths[0]
        assert path is not None and is_legal_path(grid, path, start, goal)
        assert path_length(path) <= 1.05 * path_length(optimum) + 1e-9


def test_a_blind_network_gets_no_path_however_the_stations_are_found():
    grid = np.zeros((64, 64), np.uint8)
    start, goal = (0, 0), (63, 63)
    without = windows_plan(grid, [start], goal, blind, search=False)
    planned = windows_plan(grid, [start], goal, blind)
    assert without.paths == planned.paths == [None] and planned.searched == [False]
    # The search tries its legs in every view, then each leg again split into legs of tiles half
    # the size, one batch per view and level; each leg spans a step at least (two levels: at most
    # one pass per view for each step of the line from corner to corner, and level).
    views = len(WindowsConfig().symmetries)
    extra = planned.passes - without.passes
    assert planned.calls - without.calls == views * 2
    assert views * 2 <= extra <= views * 2 * 63


@pytest.mark.slow  # the shipped model's quality: retraining it must not break make test
@pytest.mark.skipif(not RESIZABLE.is_file(), reason="needs the shipped resizable model")
def test_the_shipped_model_walks_a_maze_past_its_window_through_the_search(tmp_path, capsys):
    from repro.cli import main

    grid = serpentine(32)
    text = tmp_path / "maze.txt"
    text.write_text("\n".join("".join("#" if v else "." for v in row) for row in grid) + "\n")
    code = main(["plan", "--map", str(text), "--start", "0,0", "--goal", "31,0", "--json", "--compare"])
    result = json.loads(capsys.readouterr().out)["paths"][0]
    assert code == 0 and result["found"] and result["source"] == "fcn" and result["searched"]
    assert result["optimal"] and math.isclose(result["length"], result["astar_length"])
    assert is_legal_path(grid, result["path"], (0, 0), (31, 0))
    assert main(["plan", "--map", str(text), "--start", "0,0", "--goal", "31,0"]) == 0
    assert "(FCN); its stations from the exit search" in capsys.readouterr().out


def test_the_exit_search_retries_a_failed_leg_with_new_legs_only(monkeypatch):
    from repro.core.grid import Movement
    from repro.core.predictor import FunctionPredictor
    from repro.core.windows import search
    from repro.core.windows.passes import WindowRun

    oracle, walked = Oracle(), []

    def short_sighted(x):  # walks a leg only where its ends lie at most 4 cells apart
        out = oracle(x)
        for i, sample in enumerate(x):
            start, goal = np.argwhere(sample[..., 1] > 0)[0], np.argwhere(sample[..., 2] > 0)[0]
            if np.abs(start - goal).max() > 4:
                out[i] = 0
        return out

    def recorded(run, grid, legs, level):
        walked.extend((a, b) for _, a, b in legs)
        return window_paths(run, grid, legs, level)

    window_paths = search.window_paths
    monkeypatch.setattr(search, "window_paths", recorded)
    grid = np.zeros((40, 40), np.uint8)
    grid[5:35, 20] = 1
    run = WindowRun(FunctionPredictor(short_sighted), 20, Movement.PAPER, WindowsConfig(symmetries=(0,)))
    path = search.searched_path(run, grid, (2, 2), (37, 37))
    assert path is not None and is_legal_path(grid, path, (2, 2), (37, 37))
    assert len(walked) > 2 and len(walked) == len(set(walked))  # no leg walked twice
