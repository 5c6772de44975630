"""One start to several goals (issue 30; the journal version's other direction, not in this paper)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import FunctionPredictor
from repro.drawing import draw
from repro.files import InputError
from tests.oracle import Oracle, blind, dijkstra_costs, is_legal_path

# A hand-made map: walls in rows 1 and 3 leave one gap each; the start is in the corridor between.
ROOMS = """\
.......
#.#####
.......
.######
.......
"""
START = (2, 3)
# Hand-checked optima: right along the corridor (3); 1 left, then up the gap on two diagonals
# (1 + 2 sqrt 2); 2 left, down the gap diagonally, 1 down (3 + sqrt 2).
GOALS = {(2, 6): 3.0, (0, 0): 1 + 2 * math.sqrt(2), (4, 0): 3 + math.sqrt(2)}


def grid() -> np.ndarray:
    return np.array([[c == "#" for c in row] for row in ROOMS.splitlines()], np.uint8)


def seen_by(calls: list):
    def predict(x):
        calls.append(x.copy())
        return Oracle()(x)

    return FunctionPredictor(predict)


def test_three_goals_get_their_known_optimal_paths_in_one_pass_shortest_first():
    calls = []
    goals = [(0, 0), (2, 6), (4, 0)]
    # A perfect network's output is the union of three optimal paths; the authors' clean-up cuts
    # the zig-zag the greedy walk makes where two of them run side by side.
    options = PlanOptions(compare=True, cleanup="path")
    result = Planner(seen_by(calls), options).plan(grid(), [START], goals)
    assert len(calls) == 1 and result.passes == 1
    x = calls[0][0]
    assert np.argwhere(x[..., 1]).tolist() == [list(START)]  # one start, every goal in one pass
    assert sorted(map(tuple, np.argwhere(x[..., 2]).tolist())) == sorted(goals)
    assert [p.goal for p in result.paths] == [(2, 6), (0, 0), (4, 0)]  # by length
    costs = dijkstra_costs(grid(), START)
    for p in result.paths:
        assert is_legal_path(grid(), p.path, START, p.goal) and p.path[-1] == p.goal
        assert p.length == pytest.approx(GOALS[p.goal]) == pytest.approx(costs[p.goal])
        assert p.astar_length == pytest.approx(GOALS[p.goal]) and p.optimal
    assert result.nearest_goal == (2, 6) and result.goal is None and result.goals == goals
    walked = Planner(FunctionPredictor(Oracle()), PlanOptions(compare=True)).plan(grid(), [START], goals)
    for p in walked.paths:  # the paper's walk alone: legal, never shorter than the optimum
        assert is_legal_path(grid(), p.path, START, p.goal) and p.length >= GOALS[p.goal] - 1e-9


def test_several_goals_print_their_goals_and_the_nearest_in_json_and_drawing():
    result = Planner(FunctionPredictor(Oracle()), PlanOptions()).plan(grid(), [START], list(GOALS))
    record = json.loads(json.dumps(result.to_json()))
    assert record["goal"] is None and record["goals"] == [list(g) for g in GOALS]
    assert record["nearest_goal"] == [2, 6] and [p["goal"] for p in record["paths"]][0] == [2, 6]
    text = draw(result)
    assert text.count("G") == 3 + text.count("G the goals") and "S the start, G the goals" in text
    assert "path 1 from (2, 3) to (2, 6): 3 steps" in text and "nearest goal: (2, 6)" in text


def test_a_missed_goal_is_told_apart_from_a_walled_off_one():
    walled = grid()
    walled[3, 0] = 1  # (4, 0) is now cut off
    result = Planner(FunctionPredictor(blind), PlanOptions()).plan(walled, [START], [(4, 0), (2, 6)])
    assert not result.complete and result.nearest_goal is None
    assert {p.goal: p.unreachable for p in result.paths} == {(4, 0): True, (2, 6): False}
    assert result.unreachable == [(4, 0)]
    assert "nearest goal: none reached" in draw(result)


def test_several_starts_with_several_goals_are_refused_in_one_line():
    with pytest.raises(InputError, match="not 2 starts and 2 goals"):
        Planner(FunctionPredictor(blind)).plan(grid(), [START, (2, 0)], [(0, 0), (4, 0)])


def test_several_goals_in_windows_mode_reach_each_goal():
    side = 36
    big = np.zeros((side, side), np.uint8)
    big[10, 3:30] = 1
    goals = [(0, 0), (side - 1, side - 1), (0, side - 1)]
    options = PlanOptions(mode="windows", compare=True)
    result = Planner(FunctionPredictor(Oracle()), options).plan(big, [(20, 5)], goals)
    assert result.mode == "windows" and result.complete
    for p in result.paths:
        assert is_legal_path(big, p.path, (20, 5), p.goal)


def test_the_reversed_multi_path_set_starts_in_the_centre_with_each_corners_optimum():
    from repro.core.astar import astar, path_length
    from repro.data.goals import authors_goals

    data = authors_goals(limit=20)
    assert len(data) == 20 and (data.starts == (7, 7)).all()
    assert data.goals[0].tolist() == [[0, 0], [14, 0], [0, 14]]
    for i in range(0, 20, 5):  # the lengths carried over equal A* run from the centre outwards
        for goal, length in zip(data.goals[i], data.lengths[i]):
            assert path_length(astar(data.maps[i], (7, 7), tuple(goal))) == pytest.approx(length)


def test_goal_evaluation_scores_a_perfect_and_a_blind_network():
    from repro.data.goals import authors_goals
    from repro.paper.evaluate import evaluate_goals

    data = authors_goals(limit=5)
    perfect = evaluate_goals(Oracle(), data)["rows"]
    assert perfect[3]["found_at_least_3"] == 100.0 and perfect[3]["paths"] == 15
    assert perfect[2]["near_optimal_all"] == 100.0 and perfect[3]["nearest_right"] == 100.0
    none = evaluate_goals(blind, data)["rows"]
    assert none[3]["sr"] == 0.0 and none[3]["near_optimal_all"] == 0.0 and none[3]["nearest_right"] == 0.0


def test_the_cli_takes_goal_repeated_with_one_start(tmp_path, capsys):
    from repro.__main__ import main
    from tests.conftest import ROOT

    (tmp_path / "m.txt").write_text(ROOMS)
    model = ROOT / "export" / "fcn_10_float32_resizable.tflite"
    argv = ["plan", "--map", str(tmp_path / "m.txt"), "--model", str(model), "--start", "2,3"]
    code = main([*argv, "--goal", "0,0", "--goal", "2,6", "--goal", "4,0", "--json", "--compare"])
    record = json.loads(capsys.readouterr().out)
    assert code == (0 if record["complete"] else 1) and len(record["paths"]) == 3
    assert sorted(p["goal"] for p in record["paths"]) == [[0, 0], [2, 6], [4, 0]]
    for p in record["paths"]:
        assert p["astar_length"] == pytest.approx(GOALS[tuple(p["goal"])])
        assert not p["found"] or is_legal_path(grid(), p["path"], START, p["goal"])
