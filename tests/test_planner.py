"""The one planner (``repro.core.planner``): every entry point plans the same way."""

from __future__ import annotations

import json

import numpy as np
import pytest

from repro.api import plan
from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import FunctionPredictor
from repro.core.reconstruct import Cleanup
from repro.core.runtime import LiteRTPredictor
from repro.data import worlds
from tests.conftest import ROOT
from tests.oracle import Oracle, blind, is_legal_path

MODEL = ROOT / "export" / "fcn_20_float32_resizable.tflite"
FIELDS = ("found", "source", "length", "steps", "astar_length", "ratio", "optimal", "unreachable", "path")


def text_map(grid: np.ndarray) -> str:
    return "\n".join("".join("#" if v else "." for v in row) for row in grid) + "\n"


def cli_json(capsys, map_file, starts, goal, *extra) -> dict:
    from repro.__main__ import main

    argv = ["plan", "--map", str(map_file), "--model", str(MODEL), "--goal", f"{goal[0]},{goal[1]}", "--json"]
    for start in starts:
        argv += ["--start", f"{start[0]},{start[1]}"]
    code = main([*argv, *extra])
    captured = capsys.readouterr()
    assert code in (0, 1), captured.err
    return json.loads(captured.out)


CASES = [
    # (map side, mode, clean-up): the single pass with each clean-up, the windows with theirs
    (16, "single", "none"),
    (16, "single", "path"),
    (16, "single", "join"),
    (36, "windows", "none"),
    (36, "windows", "path"),
]
FLAGS = {"none": [], "path": ["--cleanup"], "join": ["--join-cleanup"]}


@pytest.mark.parametrize("side, mode, cleanup", CASES)
def test_plan_the_cli_and_the_device_runtime_give_the_same_paths_and_fields(
    tmp_path, capsys, side, mode, cleanup
):
    grid, _, goal, _, _ = worlds.tasks("density 0.2-0.3, opposite corners", side, 1, seed=3)[0]
    starts = [(0, 0), (side - 1, 0)]
    for cell in (*starts, goal):
        grid[cell] = 0
    (tmp_path / "m.txt").write_text(text_map(grid))
    api = plan(grid, starts, goal, model=MODEL, mode=mode, cleanup=cleanup, compare=True).to_json()
    device = Planner(LiteRTPredictor(MODEL), PlanOptions(mode=mode, cleanup=cleanup, compare=True))
    on_device = device.plan(grid, starts, goal).to_json()
    cli = cli_json(capsys, tmp_path / "m.txt", starts, goal, "--mode", mode, "--compare", *FLAGS[cleanup])
    for record in (on_device, cli):
        assert record["mode"] == api["mode"] == mode and record["passes"] == api["passes"]
        assert record["complete"] == api["complete"] and record["model_sha256"] == api["model_sha256"]
        assert set(record["seconds"]) == set(api["seconds"]) == {"predict", "reconstruct", "graph", "total"}
        for mine, theirs in zip(record["paths"], api["paths"], strict=True):
            assert {k: mine[k] for k in FIELDS} == {k: theirs[k] for k in FIELDS}
    assert api["passes"] == 1 if mode == "single" else api["passes"] > 2


def test_the_clean_ups_change_what_they_should_on_the_same_prediction():
    # The greedy walk steps down to the bright (1, 1) and back up: a zig-zag that the clean-up cuts.
    grid = np.zeros((3, 7), np.uint8)
    output = np.zeros((3, 7), np.float32)
    output[0, 1:6] = (1.5, 1, 1, 1, 1)
    output[1, 1] = 2.0
    predictor = FunctionPredictor(lambda x: np.repeat(output[None], len(x), axis=0))
    paths = {
        cleanup: Planner(predictor, PlanOptions(cleanup=cleanup)).plan(grid, [(0, 0)], (0, 6)).paths[0]
        for cleanup in Cleanup
    }
    assert paths[Cleanup.NONE].path[:3] == [(0, 0), (1, 1), (0, 1)]
    assert paths[Cleanup.NONE].length == pytest.approx(6 + 2**0.5)  # one diagonal, six straight steps
    assert paths[Cleanup.PATH].path == [(0, c) for c in range(7)]
    assert paths[Cleanup.JOIN].length <= paths[Cleanup.NONE].length


def test_a_start_on_the_goal_gets_a_zero_length_path_beside_the_others(tmp_path, capsys):
    grid = np.zeros((10, 10), np.uint8)
    result = Planner(FunctionPredictor(Oracle())).plan(grid, [(9, 9), (0, 0)], (9, 9))
    trivial, walked = result.paths
    assert trivial.path == [(9, 9)] and trivial.source == "trivial" and trivial.length == 0
    assert walked.source == "fcn" and is_legal_path(grid, walked.path, (0, 0), (9, 9)) and result.complete
    (tmp_path / "m.txt").write_text(text_map(grid))
    cli = cli_json(capsys, tmp_path / "m.txt", [(9, 9)], (9, 9))
    assert cli["complete"] and cli["paths"][0]["steps"] == 0 and cli["passes"] == 0


def test_passes_count_every_re_prediction():
    grid = np.zeros((8, 8), np.uint8)
    planner = Planner(FunctionPredictor(blind), PlanOptions(repredict=3))
    result = planner.plan(grid, [(0, 0)], (7, 7))
    assert result.paths[0].path is None and result.passes == 4  # the pass and three more


def test_views_are_counted_once_and_averaged_in_every_mode_and_chosen_windows_stop_at_the_octile_distance():
    grid = np.zeros((30, 30), np.uint8)
    seen = []

    def spy(x):
        seen.append(len(x))
        return Oracle()(x)

    single = Planner(FunctionPredictor(spy), PlanOptions(symmetries=8, views="mean")).plan(
        grid[:12, :12], [(0, 0)], (11, 11)
    )
    assert single.passes == 1 and seen == [8] and single.symmetries == 8
    seen.clear()  # chosen, the map as it is walks the diagonal: the octile distance, no other view
    assert Planner(FunctionPredictor(spy), PlanOptions(symmetries=8)).plan(
        grid[:12, :12], [(0, 0)], (11, 11)
    ).paths[0].view == 0 and seen == [1]
    windows = Planner(
        FunctionPredictor(spy), PlanOptions(symmetries=4, mode="windows", window=12, views="mean")
    )
    result = windows.plan(grid, [(0, 0)], (29, 29))
    # Each window comes as its 4 views; a batch of windows as 4 views of each.
    assert result.complete and all(n % 4 == 0 for n in seen[1:]) and max(seen[1:]) > 4
    assert result.passes == sum(seen[1:]) // 4
    # Chosen, windows plan whole in each view; the map as it is already gives the octile
    # distance on open ground, so no other view is planned: a one-view plan's passes.
    one = Planner(FunctionPredictor(spy), PlanOptions(mode="windows", window=12)).plan(
        grid, [(0, 0)], (29, 29)
    )
    best = Planner(FunctionPredictor(spy), PlanOptions(symmetries=4, mode="windows", window=12))
    chosen = best.plan(grid, [(0, 0)], (29, 29))
    assert chosen.paths[0].view == 0 and chosen.passes == one.passes and chosen.views == "best"


@pytest.mark.parametrize(
    "options, message",
    [
        ({"mode": "tiles"}, "^mode must be one of"),
        ({"cleanup": "zigzag"}, "clean-up must be one of"),
        ({"cleanup": "join", "repredict": 1}, "not with --repredict"),
        ({"symmetries": 3}, "^symmetries must be one of 1, 4, 8"),
        ({"movement": "knight"}, "movement rule must be one of"),
        ({"window": 1}, "^window must be at least 5"),
        ({"repredict": -1}, "^repredict must be 0 or more"),
        ({"fallback": "dijkstra"}, "fallback must be 'astar'"),
    ],
)
def test_bad_options_are_refused_before_any_model_is_opened(options, message):
    with pytest.raises(ValueError, match=message):
        plan(np.zeros((4, 4), np.uint8), [(0, 0)], (3, 3), model="no-such-file.tflite", **options)


def test_options_are_parsed_once_into_their_types():
    options = PlanOptions(cleanup=True, movement="none")
    assert options.cleanup is Cleanup.PATH and options.movement.value == "none"
    assert PlanOptions(cleanup=False).cleanup is Cleanup.NONE and not Cleanup.NONE and Cleanup.JOIN
    predictor = LiteRTPredictor(ROOT / "export" / "fcn_10_float32.tflite")
    assert predictor.map_shape == (10, 10) and not predictor.resizable and predictor.window == 10
    assert Planner(predictor).window == 10 and len(predictor.sha256) == 64
    assert LiteRTPredictor(MODEL).resizable and LiteRTPredictor(MODEL).window == 20


def test_the_window_is_one_setting_and_the_predictor_needs_no_windows_to_know_it():
    import dataclasses
    import subprocess
    import sys

    from repro.core.windows import WindowsConfig
    from tests.conftest import ROOT

    assert "window" not in {f.name for f in dataclasses.fields(PlanOptions)}  # windows.window alone
    assert PlanOptions(window=12).windows.window == 12
    assert PlanOptions(windows=WindowsConfig(window=14)).windows.window == 14
    assert Planner(FunctionPredictor(lambda x: x[..., :1]), PlanOptions(window=12)).window == 12
    probe = "import sys, repro.core.predictor, repro.registry; print('repro.core.windows' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"


def test_a_bad_option_is_said_in_the_apis_words_to_the_api_and_the_clis_to_the_cli(tmp_path, capsys):
    from repro.__main__ import main

    with pytest.raises(ValueError, match=r"^window must be at least 5 cells"):
        plan(np.zeros((4, 4), np.uint8), [(0, 0)], (3, 3), window=2)
    (tmp_path / "m.txt").write_text("....\n....\n")
    assert (
        main(["plan", "--map", str(tmp_path / "m.txt"), "--start", "0,0", "--goal", "1,3", "--window", "2"])
        == 2
    )
    assert capsys.readouterr().err.startswith("error: --window must be at least 5 cells")
