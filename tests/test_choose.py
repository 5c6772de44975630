"""The chosen reading of symmetric views (issue 54): each view walked, the shortest legal path kept."""

from __future__ import annotations

import math

import numpy as np
import pytest

from repro.core import reconstruct
from repro.core.astar import path_length
from repro.core.choose import MEAN, chosen_path, octile
from repro.core.grid import path_map
from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import FunctionPredictor
from repro.core.views import turn

OPEN = np.zeros((5, 5), np.uint8)
START, GOAL = (0, 0), (0, 4)
STRAIGHT = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4)]  # length 4, the optimum
DETOUR = [(0, 0), (1, 1), (2, 2), (1, 3), (0, 4)]  # four diagonals: 4 sqrt 2


def drawn(path, value: float) -> np.ndarray:
    return path_map(OPEN.shape, path).astype(np.float32) * value


def test_the_chosen_reading_keeps_a_views_optimum_where_the_average_walks_a_detour():
    # one view draws the detour strongly, the other the optimum faintly: their average favours
    # the detour at every step, the faint view alone walks straight
    outputs = np.stack([drawn(DETOUR, 1.0), drawn(STRAIGHT, 0.6)])
    mean = outputs.mean(axis=0)
    assert reconstruct.reconstruct_path(mean, OPEN, START, GOAL) == DETOUR
    path, winner = chosen_path(outputs, mean, OPEN, START, GOAL)
    assert path == STRAIGHT and winner == 1


def test_a_tie_goes_to_the_lowest_view_and_the_octile_bound_stops_early(monkeypatch):
    outputs = np.stack([drawn(STRAIGHT, 0.9), drawn(STRAIGHT, 0.7), drawn(DETOUR, 1.0)])
    walked = []
    real = reconstruct.reconstruct_path

    def counting(output, *args, **kwargs):
        walked.append(output)
        return real(output, *args, **kwargs)

    monkeypatch.setattr("repro.core.choose.reconstruct_path", counting)
    path, winner = chosen_path(outputs, outputs.mean(axis=0), OPEN, START, GOAL)
    assert path == STRAIGHT and winner == 0
    assert octile(START, GOAL) == 4.0 and len(walked) == 1  # view 0 met the bound: nothing else walked


def test_the_average_is_a_candidate_too():
    # neither view reaches the goal alone; their average joins the two halves
    first, second = STRAIGHT[:3], STRAIGHT[2:]
    outputs = np.stack([drawn(first, 1.0), drawn(second, 1.0)])
    path, winner = chosen_path(outputs, outputs.sum(axis=0), OPEN, START, GOAL)
    assert path == STRAIGHT and winner == MEAN


def test_an_illegal_candidate_never_wins(monkeypatch):
    wall = OPEN.copy()
    wall[:2, 2] = 1  # the straight row is cut; the way round passes row 2
    through = [(0, 0), (0, 1), (0, 3), (0, 4)]  # jumps the wall: shorter, and no path
    real_walk = reconstruct.walk

    def walk(prediction, grid, start, goal, movement="paper"):
        if prediction[0, 0] == 7.0:  # view 0 is marked: its walk "finds" the jump
            return through, through[:2], through[2:][::-1]
        return real_walk(prediction, grid, start, goal, movement)

    monkeypatch.setattr(reconstruct, "walk", walk)
    legal = [(0, 0), (1, 1), (2, 2), (1, 3), (0, 4)]
    outputs = np.stack([drawn(through, 1.0), drawn(legal, 1.0)])
    outputs[0, 0, 0] = 7.0
    path, winner = chosen_path(outputs, outputs[1], wall, START, GOAL)
    assert path == legal and winner == 1


def views_predictor(outputs_by_view: dict, count: int):
    """A network that answers each turned view with the given map-frame output turned into that view."""
    reference = {}

    def predict(x):
        out = []
        for view in x:
            key = view.tobytes()
            if key not in reference:
                raise AssertionError("an input that is no view of the planned map")
            out.append(reference[key])
        return np.stack(out)

    def prepare(x):
        for s in range(count):
            shown = np.ascontiguousarray(turn(x, s))
            wanted = outputs_by_view.get(s, np.zeros(x.shape[:2], np.float32))
            reference[shown.tobytes()] = np.ascontiguousarray(turn(wanted, s))

    return FunctionPredictor(predict), prepare


def plan_with(outputs_by_view, starts, goal, count=4, **options):
    from repro.core.grid import encode

    predictor, prepare = views_predictor(outputs_by_view, count)
    prepare(encode(OPEN, starts, goal))
    options.setdefault("mode", "single")
    return Planner(predictor, PlanOptions(symmetries=count, **options)).plan(OPEN, starts, goal)


def test_the_planner_chooses_and_the_mean_reading_does_not_and_the_json_names_the_winner():
    outputs = {0: drawn(DETOUR, 1.0), 1: drawn(STRAIGHT, 0.6)}
    best = plan_with(outputs, [START], GOAL)
    mean = plan_with(outputs, [START], GOAL, views="mean")
    assert best.paths[0].path == STRAIGHT and best.paths[0].view == 1
    assert mean.paths[0].path == DETOUR and mean.paths[0].view is None
    record = best.to_json()
    assert record["views"] == "best" and record["paths"][0]["view"] == 1
    assert plan_with(outputs, [START], GOAL).paths[0].path == STRAIGHT  # the same plan twice


def test_a_plan_whose_view_0_walk_cannot_be_beaten_predicts_no_other_view():
    from repro.core.grid import encode

    shown = []
    predictor, prepare = views_predictor({0: drawn(STRAIGHT, 0.9), 2: drawn(STRAIGHT, 1.0)}, 8)
    inner = predictor.function
    predictor.function = lambda x: shown.append(len(x)) or inner(x)
    prepare(encode(OPEN, [START], GOAL))
    planner = Planner(predictor, PlanOptions(symmetries=8, mode="single"))
    result = planner.plan(OPEN, [START], GOAL)
    assert result.paths[0].path == STRAIGHT and result.paths[0].view == 0  # as the full choice: view 0
    assert shown == [1] and result.passes == 1  # at the octile distance: views 1-7 never ran
    far = plan_with({0: drawn(DETOUR, 1.0), 5: drawn(STRAIGHT, 0.6)}, [START], GOAL, count=8)
    assert far.paths[0].path == STRAIGHT and far.paths[0].view == 5 and far.passes == 2  # the rest, one batch


def test_several_starts_choose_each_on_its_own():
    a, b, goal = (0, 0), (4, 0), (2, 4)
    a_best = [(0, 0), (1, 1), (2, 2), (2, 3), (2, 4)]  # 2 sqrt 2 + 2, the octile distance
    b_best = [(4, 0), (3, 1), (2, 2), (2, 3), (2, 4)]
    a_detour = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 4), (2, 4)]  # 3 + sqrt 2 + 1
    b_detour = [(4, 0), (4, 1), (4, 2), (4, 3), (3, 4), (2, 4)]
    outputs = {
        0: np.maximum(drawn(a_detour, 1.0), drawn(b_best, 0.5)),
        2: np.maximum(drawn(a_best, 0.8), drawn(b_detour, 1.0)),
    }
    result = plan_with(outputs, [a, b], goal)
    by_start = {p.start: p for p in result.paths}
    assert by_start[a].path == a_best and by_start[a].view == 2
    assert by_start[b].path == b_best and by_start[b].view == 0


def test_where_no_candidate_is_found_the_fallback_answers_as_with_one_view():
    result = plan_with({}, [START], GOAL, fallback="astar")
    assert result.paths[0].source == "astar" and result.paths[0].view is None
    assert math.isclose(path_length(result.paths[0].path), 4.0)


def test_an_unknown_reading_is_one_line():
    from repro.files import InputError

    with pytest.raises(InputError, match="^views must be one of best, mean"):
        PlanOptions(views="median")


def test_the_headline_block_gains_the_chosen_reading_row():
    from repro.paper.faithful import CHOSEN_ROW, headline_table

    row = {"paths": 1000, "sr": 100.0, "op": 99.9}
    table = headline_table({"single": {}, "authors_10": {"rows": {CHOSEN_ROW: row}}})
    assert "8 views, the shortest walk kept" in table and "| 1000 | 100.0 | 99.9 | 99.9 | 97.5 |" in table
    assert "shortest walk" not in headline_table({"single": {}, "authors_10": {"rows": {}}})


def test_evaluation_scores_the_chosen_reading_of_a_views_predictor():
    from repro.core.views import Views
    from repro.data import dataset
    from repro.paper.evaluate import evaluate_single

    data = dataset.build(8, 20, seed=2, workers=1)
    truth = {m.tobytes(): p for m, p in zip(data.maps, data.paths[:, 0])}

    def only_view_0(x):  # the true path in the map as given, nothing in any turned view
        return np.stack([truth.get(v[..., 0].astype(np.uint8).tobytes(), np.zeros(v.shape[:2])) for v in x])

    best = evaluate_single(Views(FunctionPredictor(only_view_0), 8), data, reading="best")
    assert best["summary"]["sr"] == 100.0 and best["summary"]["op"] == 100.0
    # the candidates' average is the one output a caller sees, as with the mean reading
    mean = evaluate_single(Views(FunctionPredictor(only_view_0), 8), data, reading="mean")
    assert np.allclose(best["predictions"], mean["predictions"])


def test_windows_choose_among_whole_plans_in_each_view_and_the_mean_reading_walks_the_average():
    from repro.core.windows import WindowsConfig

    raw = WindowsConfig(tighten=False, straighten=False)  # the walks as walked, no finishing lines
    outputs = {0: drawn(DETOUR, 1.0), 1: drawn(STRAIGHT, 0.6)}
    plans = {
        views: plan_with(outputs, [START], GOAL, mode="windows", window=5, windows=raw, views=views)
        for views in ("best", "mean")
    }
    best = plans["best"]
    assert best.mode == "windows" and best.paths[0].path == STRAIGHT and best.paths[0].view == 1
    assert plans["mean"].paths[0].path == DETOUR and plans["mean"].paths[0].view is None
    assert best.to_json()["views"] == "best" and best.to_json()["paths"][0]["view"] == 1


def test_equally_long_walks_above_the_bound_go_to_the_lowest_view():
    # two other paths of the same length, 2 + 2 sqrt 2, both past the octile bound of 4: no early
    # stop, so only the tie rule (a later candidate must be strictly shorter) keeps view 0
    first = [(0, 0), (1, 1), (1, 2), (1, 3), (0, 4)]
    second = [(0, 0), (0, 1), (1, 2), (1, 3), (0, 4)]
    outputs = np.stack([drawn(first, 0.9), drawn(second, 0.7)])
    for view, path in enumerate((first, second)):
        assert reconstruct.reconstruct_path(outputs[view], OPEN, START, GOAL) == path
    path, winner = chosen_path(outputs, outputs.mean(axis=0), OPEN, START, GOAL)
    assert path == first and winner == 0
