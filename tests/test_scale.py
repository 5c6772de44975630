"""The user-map suite (``repro.data.worlds``) and ``make bench-scale`` that plans it (issue 29)."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from repro.core.astar import path_length
from repro.data import worlds
from repro.files import InputError
from tests.conftest import ROOT


def test_maze_rooms_and_random_maps_are_what_they_say():
    from scipy.ndimage import label

    rng = np.random.default_rng(0)
    maze = worlds.maze(31, rng)
    assert label(maze == 0)[1] == 1  # a perfect maze: one connected corridor system
    assert maze[0].all() and maze[:, 0].all() and 0.3 < maze.mean() < 0.6  # walls round corridors
    dense = [worlds.random_density(64, np.random.default_rng(s)).mean() for s in range(5)]
    assert all(0.15 < d < 0.3 for d in dense)
    rooms = worlds.rooms(40, rng)
    doors = np.flatnonzero(np.diff(np.r_[1, rooms[8], 1].astype(int)) == -1)  # where a gap in the wall begins
    assert len(doors) >= 4 and rooms[8].sum() >= 40 - 4 * 3  # one door 2 wide per room, little else
    first = worlds.tasks("rooms, pairs >= n/2 apart", 40, 2, seed=1)
    again = worlds.tasks("rooms, pairs >= n/2 apart", 40, 2, seed=1)
    assert all(np.array_equal(a[0], b[0]) and a[1:4] == b[1:4] for a, b in zip(first, again))
    assert all(math.dist(t[1], t[2]) >= 20 for t in first)


def test_the_scale_benchmark_scores_and_resumes_from_its_partial_file(tmp_path, monkeypatch):
    from repro.bench import scale

    partial = tmp_path / "scale.md.partial.json"
    rows = scale.scale(sizes=(24,), maps=2, arena=None, partial=partial)
    assert {r["planner"] for r in rows} == {*scale.PLANNERS, *scale.GENERAL_PLANNERS}  # export/ ships both
    for r in rows:  # 2 maps a row: SR is 0, 50 or 100; no path found is shorter than A*'s optimum
        assert r["SR"] in (0.0, 50.0, 100.0) and r["maps"] == 2 and r["passes"] >= 1
        assert (r["OP"] is None) == (r["SR"] == 0) and (r["LR"] is None or r["LR"] >= 1 - 1e-9)
    one_pass = next(r for r in rows if r["planner"] == scale.PLANNERS[0])
    assert one_pass["passes"] == 1.0
    monkeypatch.setattr(scale, "_score", lambda *a, **k: pytest.fail("a finished row was scored again"))
    assert scale.scale(sizes=(24,), maps=2, arena=None, partial=partial) == rows
    assert "| density 0.2-0.3, opposite corners | 24 | windows |" in scale.scale_table(rows)


def test_the_robot_part_plans_the_long_wall_beside_astar():
    from repro.bench import scale

    grid, start, goal, optimum, _ = worlds.tasks("one long wall, its gap at one end", 40, 1, seed=2)[0]
    assert grid[20, :38].all() and not grid[20, 38:].any() and (start, goal) == ((0, 0), (39, 0))
    assert path_length(optimum) > 2 * 38  # along the wall and back
    robot = (("one long wall, its gap at one end", 40, 1),)
    rows = scale.scale(sizes=(), arena=None, part="robot", robot=robot)
    assert [r["planner"] for r in rows] == ["windows", scale.GENERAL_PLANNERS[1]]
    for r in rows:
        assert r["size"] == 40 and r["SR"] == 100.0 and r["LR"] <= 1.05 and r["astar_ms"] > 0
    assert scale.scale(sizes=(24,), maps=1, arena=None, part="robot", robot=()) == []


def test_the_scale_benchmark_adds_the_general_models_rows_where_it_is_shipped(tmp_path):
    from repro.bench import scale

    # The paper's file twice, once under the general model's name: the same network, the same scores.
    paper = ROOT / "export" / "fcn_20_float32_resizable.tflite"
    shutil.copy(paper, tmp_path / paper.name)
    shutil.copy(paper, tmp_path / "fcn_20_general_float32_resizable.tflite")
    rows = scale.scale(sizes=(24,), maps=2, models_dir=tmp_path, arena=None)
    by_planner = {(r["family"], r["planner"]): r for r in rows}
    assert {r["planner"] for r in rows} == {*scale.PLANNERS, *scale.GENERAL_PLANNERS}
    for family in {r["family"] for r in rows}:
        for general, paper_row in zip(scale.GENERAL_PLANNERS, scale.PLANNERS):
            got, expected = by_planner[family, general], by_planner[family, paper_row]
            assert [got[k] for k in ("SR", "OP", "LR", "passes")] == [
                expected[k] for k in ("SR", "OP", "LR", "passes")
            ]
    # Below the window the nearest paper model is no longer plan's default: its rows say so.
    shutil.copy(ROOT / "export" / "fcn_10_float32.tflite", tmp_path)
    small = scale.scale(sizes=(10,), maps=1, models_dir=tmp_path, arena=None)
    assert {r["planner"] for r in small} == {
        *scale.PLANNERS,
        *scale.GENERAL_PLANNERS,
        scale.NEAREST_PLANNERS[1],
    }
    (tmp_path / paper.name).unlink()
    with pytest.raises(InputError, match="fcn_20_float32_resizable.tflite is absent"):
        scale.scale(sizes=(24,), maps=2, models_dir=tmp_path, arena=None)


def test_below_the_window_the_scale_bench_scores_the_nearest_paper_model_and_the_default_as_plan_does():
    from repro import api
    from repro.bench import scale

    rows = scale.scale(sizes=(10,), maps=2, arena=None)
    # export/ ships the general model: the nearest paper model's rows are no more plan's default
    nearest = {r["family"]: r for r in rows if r["planner"] == scale.NEAREST_PLANNERS[1]}
    default = {r["family"]: r for r in rows if r["planner"] == scale.GENERAL_PLANNERS[1]}
    assert set(nearest) == set(default) == set(worlds.FAMILIES)  # every family gets both rows
    for family in worlds.FAMILIES:
        # the same tasks through the public API: the nearest paper model, and no model at all
        for row, model, name, mode in (
            (nearest[family], api.paper_model((10, 10)), "fcn_10_float32.tflite", "single"),
            (default[family], None, "fcn_20_general_float32_resizable.tflite", "windows"),
        ):
            ratios = []
            for grid, start, goal, optimum, _ in worlds.tasks(family, 10, 2, scale.SEED):
                result = api.plan(grid, [start], goal, model=model)
                assert result.model.endswith(name) and result.mode == mode
                if result.paths[0].found:
                    ratios.append(result.paths[0].length / path_length(optimum))
            assert row["SR"] == 50.0 * len(ratios), family
            assert row["LR"] == (pytest.approx(np.mean(ratios)) if ratios else None), family
    past_the_window = scale.scale(sizes=(24,), maps=1, arena=None)
    assert not any(r["planner"] in scale.NEAREST_PLANNERS for r in past_the_window)
