"""A plan's time budget and cancellation (issue 55): nothing waits unbounded, and it says why."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from repro.core.astar import astar, path_length
from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import FunctionPredictor
from repro.core.windows import WindowsConfig
from repro.files import InputError
from tests.conftest import ROOT
from tests.oracle import Oracle


def slow(seconds: float):
    oracle = Oracle()

    def predict(x):
        time.sleep(seconds)
        return oracle(x)

    return FunctionPredictor(predict)


GRID = np.zeros((60, 60), np.uint8)
GRID[10:50, 30] = 1
START, GOAL = (0, 0), (59, 59)
# The network's route on the pooled map: a plan of many passes here, so that the budget and the
# cancel fall between two of them (the graph route's plan is one batch: issue 64)
POOLED = WindowsConfig(route="pooled")


def test_past_its_budget_a_plan_answers_with_the_fallback_and_says_why():
    options = PlanOptions(mode="windows", budget=0.5, fallback="astar", windows=POOLED)
    clock = time.monotonic()
    result = Planner(slow(0.3), options).plan(GRID, [START], GOAL)
    assert time.monotonic() - clock < 5
    path = result.paths[0]
    assert path.source == "astar" and path.reason == "past the time budget of 0.5 s"
    assert path.length == pytest.approx(path_length(astar(GRID, START, GOAL)))
    assert result.to_json()["paths"][0]["reason"] == "past the time budget of 0.5 s"


def test_without_a_fallback_it_gives_no_path_and_the_reason():
    result = Planner(slow(0.3), PlanOptions(mode="windows", budget=0.5, windows=POOLED)).plan(
        GRID, [START], GOAL
    )
    assert not result.paths[0].found and "time budget" in result.paths[0].reason
    from repro.drawing import draw

    assert "the plan stopped: past the time budget of 0.5 s" in draw(result)


def test_a_cancelled_plan_ends_at_its_next_pass():
    planner = Planner(slow(0.2), PlanOptions(mode="windows", budget=None, windows=POOLED))
    planner.cancel = threading.Event()
    threading.Timer(0.3, planner.cancel.set).start()
    clock = time.monotonic()
    result = planner.plan(GRID, [START], GOAL)
    assert time.monotonic() - clock < 2 and result.paths[0].reason == "cancelled"


def test_a_cancelled_plan_runs_no_fallback_and_the_search_labelling_checks_the_budget(monkeypatch):
    import repro.core.planner as planner_module
    from repro.core.budget import Budget, OverBudget, running
    from repro.core.windows.tiles import component_labels

    planner = Planner(slow(0.2), PlanOptions(mode="windows", budget=None, fallback="astar", windows=POOLED))
    planner.cancel = threading.Event()
    threading.Timer(0.3, planner.cancel.set).start()
    monkeypatch.setattr(planner_module, "astar", lambda *a, **k: pytest.fail("A* after a cancel"))
    path = planner.plan(GRID, [START], GOAL).paths[0]
    assert path.path is None and path.source is None and path.reason == "cancelled"
    stop = threading.Event()
    stop.set()
    with running(Budget(None, stop)), pytest.raises(OverBudget, match="cancelled"):
        component_labels(GRID, 6, "paper")
    from repro.core.grid import Movement
    from repro.core.windows.abstract import RouteGraph

    with running(Budget(None, stop)), pytest.raises(OverBudget, match="cancelled"):
        RouteGraph.build(GRID, 10, Movement.PAPER)  # the route graph's build checks it too


def test_within_its_budget_a_plan_is_the_networks_and_a_bad_budget_is_one_line():
    result = Planner(Oracle(), PlanOptions(mode="windows", budget=60)).plan(GRID, [START], GOAL)
    assert result.paths[0].source == "fcn" and result.paths[0].reason is None
    with pytest.raises(InputError, match="^budget must be a positive number of seconds"):
        PlanOptions(budget=0)


def test_the_cli_takes_seconds_or_none(tmp_path, capsys):
    from tests.plan_cli import run

    (tmp_path / "m.txt").write_text("....\n....\n")
    model = str(ROOT / "export" / "fcn_10_float32_resizable.tflite")
    argv = ["--map", str(tmp_path / "m.txt"), "--start", "0,0", "--goal", "1,3", "--model", model]
    assert run(capsys, *argv, "--budget", "none")[0] == 0
    code, _, err = run(capsys, *argv, "--budget", "0")
    assert code == 2 and "positive number of seconds or none" in err


def test_a_3d_plan_keeps_its_budget_and_its_cancel_between_passes():
    from tests.oracle import oracle3d

    calls = []

    def slow3d(x):
        calls.append(len(x))
        time.sleep(0.3)
        return oracle3d(x, when=lambda start, goal: False)  # nothing drawn: every view is asked

    grid = np.zeros((6, 6, 6), np.uint8)
    options = PlanOptions(symmetries=8, budget=0.1, fallback="astar")
    result = Planner(FunctionPredictor(slow3d), options).plan(grid, [(0, 0, 0)], (5, 5, 5))
    path = result.paths[0]
    # view 0 alone, then the budget is past: no second pass, A*'s path and the reason
    assert len(calls) == 1 and path.source == "astar" and path.reason == "past the time budget of 0.1 s"
    planner = Planner(FunctionPredictor(slow3d), PlanOptions(symmetries=8, budget=None, fallback="astar"))
    planner.cancel = threading.Event()
    planner.cancel.set()
    cancelled = planner.plan(grid, [(0, 0, 0)], (5, 5, 5)).paths[0]
    assert cancelled.path is None and cancelled.reason == "cancelled"  # no A* after a cancel


def test_a_windows_plan_of_chosen_views_stopped_by_its_budget_counts_the_passes_it_made():
    options = PlanOptions(mode="windows", budget=0.5, symmetries=8, windows=POOLED)
    result = Planner(slow(0.3), options).plan(GRID, [START], GOAL)
    assert result.paths[0].reason == "past the time budget of 0.5 s"
    assert result.passes > 0 and result.seconds["predict"] >= 0.3  # 2 or more calls of 0.3 s were made


def test_the_fallback_and_the_comparison_keep_the_budget_and_total_is_the_wall_time():
    from tests.oracle import blind

    grid = np.zeros((400, 400), np.uint8)
    grid[200, :398] = 1  # one long wall, its gap at one end: pure-Python A* takes seconds here
    start, goal = (0, 0), (399, 0)
    for options in (
        PlanOptions(mode="single", budget=0.3, fallback="astar"),
        PlanOptions(mode="single", budget=0.3, compare=True),
    ):
        clock = time.monotonic()
        result = Planner(FunctionPredictor(blind), options).plan(grid, [start], goal)
        wall = time.monotonic() - clock
        path = result.paths[0]
        assert path.path is None and path.reason == "past the time budget of 0.3 s"  # A* cut too
        assert wall < 1.5 and abs(result.seconds["total"] - wall) < 0.2  # the call's own time
