"""The exit search of the windows (``repro.core.search``): stations where the coarse route fails."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from repro.core.astar import path_length
from repro.core.windows import DEFAULT_WINDOW, WindowsConfig
from repro.core.windows.passes import box
from repro.core.windows.search import search_chain
from repro.data import worlds
from tests.conftest import ROOT
from tests.oracle import Oracle, blind, dijkstra_costs, is_legal_path, windows_plan

RESIZABLE = ROOT / "export" / "fcn_20_float32_resizable.tflite"
REACH = WindowsConfig().search_reach(DEFAULT_WINDOW)  # the search's box round a station reaches this far


def serpentine(n: int = 32) -> np.ndarray:
    """Walls one cell wide every other row, each open at one end, the ends alternating: one
    corridor, one cell wide, that runs the whole map back and forth (a 1-wide maze)."""
    grid = np.zeros((n, n), np.uint8)
    for k, row in enumerate(range(1, n - 1, 2)):
        grid[row, :] = 1
        grid[row, n - 1 if k % 2 == 0 else 0] = 0
    return grid


def joined_in_box(grid, a, b, reach) -> bool:
    """Whether a path inside the box of ``reach`` round ``a`` joins ``a`` to ``b`` (scipy's Dijkstra)."""
    r0, c0 = max(0, a[0] - reach), max(0, a[1] - reach)
    view = grid[r0 : a[0] + reach + 1, c0 : a[1] + reach + 1]
    inside = (b[0] - r0, b[1] - c0)
    if not (0 <= inside[0] < view.shape[0] and 0 <= inside[1] < view.shape[1]):
        return False
    return bool(np.isfinite(dijkstra_costs(view, (a[0] - r0, a[1] - c0))[inside]))


def test_the_search_finds_a_chain_wherever_a_path_joins_the_ends_and_none_elsewhere():
    rng = np.random.default_rng(30)
    checked = {True: 0, False: 0}
    for draw in range(24):
        n = int(rng.integers(12, 40))
        grid = (rng.random((n, n)) < rng.uniform(0.2, 0.45)).astype(np.uint8)
        start, goal = (0, 0), (n - 1, n - 1)
        grid[start] = grid[goal] = 0
        joined = bool(np.isfinite(dijkstra_costs(grid, start)[goal]))
        chain = search_chain(grid, start, goal, REACH, "paper")
        assert (chain is not None) == joined, draw
        checked[joined] += 1
        if chain is None:
            continue
        assert chain[0] == start and chain[-1] == goal and len(set(chain)) == len(chain)
        for a, b in zip(chain, chain[1:]):
            # each station on the edge of the box round the one before, joined to it inside the box
            distance = max(abs(a[0] - b[0]), abs(a[1] - b[1]))
            assert distance == REACH or (b == goal and distance <= REACH)
            assert joined_in_box(grid, a, b, REACH)
    assert checked[True] >= 5 and checked[False] >= 5  # both answers were put to the test


def test_each_legs_window_holds_the_whole_box_of_its_first_station():
    for n in (20, 23, 64):
        for a in [(0, 0), (n // 2, 3), (n - 1, n - 1), (5, n - 2)]:
            for dr in range(-REACH, REACH + 1):
                for dc in (-REACH, REACH):
                    b = (min(max(a[0] + dr, 0), n - 1), min(max(a[1] + dc, 0), n - 1))
                    r0, c0 = box((n, n), a, b, DEFAULT_WINDOW)
                    size = min(DEFAULT_WINDOW, n)
                    assert r0 <= max(0, a[0] - REACH) and min(n, a[0] + REACH + 1) <= r0 + size
                    assert c0 <= max(0, a[1] - REACH) and min(n, a[1] + REACH + 1) <= c0 + size


def test_a_one_wide_maze_the_coarse_route_loses_is_planned_on_its_only_route():
    grid = serpentine(32)
    start, goal = (0, 0), (31, 0)
    optimum = dijkstra_costs(grid, start)[goal]
    without = windows_plan(grid, [start], goal, Oracle(), search=False)
    assert without.paths == [None]  # the pooled map opens the walls: the route leads into them
    planned = windows_plan(grid, [start], goal, Oracle())
    path = planned.paths[0]
    assert planned.searched == [True] and is_legal_path(grid, path, start, goal)
    assert path_length(path) == pytest.approx(optimum)  # a maze has one route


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
    # Each leg tried in every view, then each split once into legs of half the reach, tried the
    # same way; never legs of one step, which would walk without the network.
    chain = search_chain(grid, start, goal, REACH, "paper")
    finer = [search_chain(grid, a, b, REACH // 2, "paper") for a, b in zip(chain, chain[1:])]
    legs = len(chain) - 1 + sum(len(c) - 1 for c in finer)
    views = len(WindowsConfig().symmetries)
    assert planned.passes - without.passes == views * legs
    assert planned.calls - without.calls == views * 2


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
