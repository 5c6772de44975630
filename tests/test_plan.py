"""``python -m repro plan``: paths, exit codes, the fallback, the default model, MovingAI maps."""

from __future__ import annotations

import json

import numpy as np
import pytest

from repro.core.astar import astar, path_length
from repro.core.planner import PlanOptions
from repro.files import InputError
from tests.conftest import ROOT
from tests.plan_cli import ROOT_MAPS, run, write_formats


def test_plan_draws_the_paths_and_exits_0_when_all_are_found(tmp_path, models, capsys):
    write_formats(tmp_path)
    code, out, _ = run(
        capsys,
        "--map",
        str(tmp_path / "map.txt"),
        "--start",
        "0,0",
        "--start",
        "5,0",
        "--goal",
        "5,9",
        "--model",
        str(models / "blind.keras"),
        "--fallback",
        "astar",
        "--compare",
        "--png",
        str(tmp_path / "plan.png"),
    )
    assert code == 0
    assert out.splitlines()[0].startswith("S") and "G" in out.splitlines()[5]
    assert "(A* fallback)" in out and "ratio 1.000" in out
    from PIL import Image

    pixels = np.asarray(Image.open(tmp_path / "plan.png").convert("RGB")).astype(int)
    spread = pixels.max(axis=2) - pixels.min(axis=2)  # 0 for greys, large for a coloured path
    assert (pixels.sum(axis=2) < 150).any() and (pixels.min(axis=2) > 240).any()  # obstacles, free cells
    assert (spread > 100).sum() > 50  # the paths' coloured lines


def test_a_missed_path_exits_1_and_json_says_why(tmp_path, models, capsys):
    write_formats(tmp_path)
    code, out, _ = run(
        capsys,
        "--map",
        str(tmp_path / "map.npy"),
        "--start",
        "0,0",
        "--goal",
        "5,9",
        "--model",
        str(models / "blind.keras"),
        "--json",
        "--compare",
    )
    assert code == 1
    record = json.loads(out)
    assert record["complete"] is False and record["paths"][0]["found"] is False
    assert record["paths"][0]["astar_length"] == pytest.approx(
        path_length(astar(np.load(tmp_path / "map.npy"), (0, 0), (5, 9)))
    )
    assert record["paths"][0]["unreachable"] is False  # missed, not impossible
    from repro.files import sha256_file

    assert record["model_sha256"] == sha256_file(models / "blind.keras")
    assert record["seconds"]["predict"] > 0 and record["seconds"]["reconstruct"] >= 0


def test_an_unreachable_goal_exits_1_even_with_the_fallback(tmp_path, models, capsys):
    (tmp_path / "walled.txt").write_text("..#..\n..#..\n..#..\n")
    code, out, _ = run(
        capsys,
        "--map",
        str(tmp_path / "walled.txt"),
        "--start",
        "0,0",
        "--goal",
        "2,4",
        "--model",
        str(models / "blind.keras"),
        "--fallback",
        "astar",
    )
    assert code == 1 and "unreachable" in out
    argv = ["--map", str(tmp_path / "walled.txt"), "--start", "0,0", "--goal", "2,4", "--json"]
    code, out, _ = run(capsys, *argv, "--model", str(models / "blind.keras"), "--compare")
    assert code == 1 and json.loads(out)["paths"][0]["unreachable"] is True
    code, out, _ = run(capsys, *argv, "--model", str(models / "blind.keras"))
    assert json.loads(out)["paths"][0]["unreachable"] is True  # no A*: the flood from the goal says so


@pytest.mark.slow  # the shipped model's quality: retraining it must not break make test
@pytest.mark.parametrize("model", ["fcn_10.keras", "fcn_10_float32_resizable.tflite"])
def test_the_shipped_network_finds_the_path_itself_on_a_movingai_map(tmp_path, capsys, model):
    rows = ["." * 12 for _ in range(12)]
    rows[5] = "TTTTTTTTT..."
    (tmp_path / "room.map").write_text("type octile\nheight 12\nwidth 12\nmap\n" + "\n".join(rows) + "\n")
    argv = ["--map", str(tmp_path / "room.map"), "--start", "0,0", "--goal", "11,0"]
    code, out, _ = run(capsys, *argv, "--model", str(ROOT / "export" / model), "--json", "--compare")
    record = json.loads(out)
    path = record["paths"][0]
    assert code == 0 and record["shape"] == [12, 12] and path["source"] == "fcn"  # no fallback given
    assert path["path"][0] == [0, 0] and path["path"][-1] == [11, 0]
    assert all(cell[0] != 5 or cell[1] >= 9 for cell in path["path"])  # through the gap in the wall
    assert path["length"] >= path["astar_length"] - 1e-9


def test_the_python_api_gives_one_result_per_start(models):
    from repro.api import plan

    result = plan(
        np.zeros((8, 8), np.uint8), [(0, 0), (7, 0)], (4, 7), model=models / "blind.keras", fallback="astar"
    )
    assert [p.source for p in result.paths] == ["astar", "astar"] and result.complete


def test_drawing_labels_stay_unique_past_nine_starts_and_mark_shared_cells():
    from repro.core.result import PathResult, PlanResult
    from repro.drawing import LABELS, draw

    grid = np.zeros((12, 12), np.uint8)
    goal = (11, 11)
    paths = [PathResult((r, 0), [(r, 0), (r, 1)], "fcn") for r in range(11)]
    paths.append(PathResult((0, 5), [(0, 5), (1, 1)], "fcn"))  # (1, 1) is on path 2 too
    text = draw(PlanResult(grid=grid, goal=goal, paths=paths, prediction=np.zeros((12, 12)), model="m"))
    rows = text.splitlines()[:12]
    assert rows[9].split()[1] == "a" and rows[10].split()[1] == "b"  # paths 10 and 11
    assert rows[1].split()[1] == "&" and "& marks a cell on more than one path" in text
    assert "path a from (9, 0)" in text and len(set(LABELS)) == len(LABELS) == 35
    many = [PathResult((r, c), None, None) for r in range(6) for c in range(6)]
    assert "paths past the 35th are all drawn as +" in draw(
        PlanResult(grid=grid, goal=goal, paths=many, prediction=grid, model="m")
    )


def test_the_default_model_is_the_shipped_float32_tflite_of_the_nearest_size(tmp_path):
    from repro.api import default_model

    for name in ["fcn_10.keras", "fcn_10_float32.tflite", "fcn_10_float32_resizable.tflite", "fcn_20.keras"]:
        (tmp_path / name).write_bytes(b"")
    assert default_model((10, 10), tmp_path).name == "fcn_10_float32.tflite"
    assert default_model((9, 12), tmp_path).name == "fcn_10_float32_resizable.tflite"
    assert default_model((19, 21), tmp_path).name == "fcn_20.keras"  # no TFLite shipped for 20


def test_the_default_model_is_the_general_one_where_it_is_shipped_at_every_map_size(tmp_path):
    from repro.api import default_model, paper_model

    for name in ["fcn_10_float32.tflite", "fcn_20_float32_resizable.tflite", "fcn_20_general_float32.tflite"]:
        (tmp_path / name).write_bytes(b"")
    assert default_model((10, 10), tmp_path).name == "fcn_10_float32.tflite"  # no resizable general file
    assert default_model((20, 20), tmp_path).name == "fcn_20_general_float32.tflite"
    (tmp_path / "fcn_20_general_float32_resizable.tflite").write_bytes(b"")
    for shape in ((10, 10), (9, 12), (64, 64)):
        assert default_model(shape, tmp_path).name == "fcn_20_general_float32_resizable.tflite"
    assert paper_model((10, 10), tmp_path).name == "fcn_10_float32.tflite"  # the paper's rule, kept


def test_mode_auto_plans_the_general_model_through_windows_at_every_size_and_a_paper_model_in_one_pass(
    tmp_path,
):
    import shutil

    from repro.core.planner import Planner
    from repro.core.runtime import LiteRTPredictor

    # the 20x20 network with a sidecar that says to plan it as the general model: the sidecar
    # decides, not the name (a copy under the general model's name without one plans as paper)
    general = tmp_path / "user_model.tflite"
    shutil.copyfile(ROOT / "export" / "fcn_20_float32_resizable.tflite", general)
    record = {"planning": {"family": "_general", "trained_size": 20, "window": 20, "default_mode": "windows"}}
    general.with_suffix(".json").write_text(json.dumps(record))
    named = tmp_path / "fcn_20_general_float32_resizable.tflite"
    shutil.copyfile(ROOT / "export" / "fcn_20_float32_resizable.tflite", named)
    assert Planner(LiteRTPredictor(named)).mode_for((12, 12)) == "single"
    grid = np.zeros((12, 12), np.uint8)
    grid[3:9, 6] = 1
    paper = Planner(LiteRTPredictor(ROOT / "export" / "fcn_20_float32_resizable.tflite"))
    user = Planner(LiteRTPredictor(general))
    assert paper.mode_for((12, 12)) == "single" and paper.mode_for((30, 30)) == "windows"
    assert user.mode_for((12, 12)) == user.mode_for((30, 30)) == "windows"
    assert Planner(LiteRTPredictor(general), PlanOptions(mode="single")).mode_for((12, 12)) == "single"
    result = user.plan(grid, [(0, 0)], (11, 11))
    assert result.mode == "windows" and result.paths[0].found
    with pytest.raises(InputError, match="the general model plans through windows at every size"):
        Planner(LiteRTPredictor(general), PlanOptions(repredict=1)).plan(grid, [(0, 0)], (11, 11))


@pytest.mark.parametrize("content", ["{not json", "[1, 2]", '{"planning": 5}'])
def test_a_corrupt_sidecar_is_one_line_not_silently_the_defaults(tmp_path, capsys, content):
    import shutil

    from repro.__main__ import main

    model = tmp_path / "fcn_20_float32_resizable.tflite"
    shutil.copyfile(ROOT / "export" / "fcn_20_float32_resizable.tflite", model)
    model.with_suffix(".json").write_text(content)
    rooms = str(ROOT / "tests" / "maps" / "rooms.txt")
    code = main(["plan", "--map", rooms, "--start", "0,0", "--goal", "5,4", "--model", str(model)])
    err = capsys.readouterr().err
    assert code == 2 and "is not a readable sidecar JSON" in err and len(err.strip().splitlines()) == 1


def test_planning_a_map_with_the_defaults_never_imports_tensorflow():
    import subprocess
    import sys

    script = f"""
import sys
sys.modules["tensorflow"] = None
sys.modules["keras"] = None
from repro.__main__ import main
code = main(["plan", "--map", {str(ROOT_MAPS / "rooms.txt")!r}, "--start", "0,0", "--goal", "5,4"])
assert code in (0, 1), code
"""
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "path * from (0, 0)" in done.stdout and done.stderr == ""


def test_a_map_from_standard_input_and_a_thread_count_plan_like_a_file(tmp_path):
    import subprocess
    import sys

    text = (ROOT_MAPS / "rooms.txt").read_text()
    base = [sys.executable, "-m", "repro", "plan", "--start", "0,0", "--goal", "5,4", "--json"]
    piped = subprocess.run(
        [*base, "--map", "-", "--threads", "2"], input=text, cwd=ROOT, capture_output=True, text=True
    )
    from_file = subprocess.run(
        [*base, "--map", str(ROOT_MAPS / "rooms.txt")], cwd=ROOT, capture_output=True, text=True
    )
    assert piped.returncode == from_file.returncode == 0
    assert json.loads(piped.stdout)["paths"] == json.loads(from_file.stdout)["paths"]
    bad = subprocess.run(
        [*base, "--map", "-", "--threads", "0"], input=text, cwd=ROOT, capture_output=True, text=True
    )
    assert bad.returncode == 2 and bad.stderr.strip() == "error: --threads must be at least 1, got 0"


def test_corner_rule_none_walks_and_measures_without_cutting_a_corner(capsys):
    from oracle import dijkstra_costs

    from repro.api import plan
    from repro.core.grid import Movement
    from repro.core.reconstruct import validate_path

    grid = np.zeros((10, 10), np.uint8)
    grid[1:9, 4] = 1
    grid[4, 1:4] = 1  # corners the paper's rule lets a diagonal graze
    model = ROOT / "export" / "fcn_10_float32.tflite"
    result = plan(grid, [(0, 0), (9, 0)], (5, 9), model=model, compare=True, movement="none")
    costs = dijkstra_costs(grid, (5, 9), corner_cutting="none")
    for p in result.paths:
        assert p.astar_length == pytest.approx(costs[p.start])
        if p.found:
            assert validate_path(grid, p.path, p.start, (5, 9), Movement.NONE)
    paper = plan(grid, [(0, 0)], (5, 9), model=model, compare=True)
    assert paper.paths[0].astar_length < result.paths[0].astar_length  # the corners cost length


def test_the_picture_has_a_legend_and_draws_a_fallback_path_dashed(tmp_path):
    from repro.core.result import PathResult, PlanResult
    from repro.drawing import plan_figure, save_png

    grid = np.zeros((6, 6), np.uint8)
    paths = [
        PathResult((0, 0), [(0, 0), (1, 1), (2, 2)], "fcn"),
        PathResult((5, 0), [(5, 0), (4, 1), (3, 2), (2, 2)], "astar"),
        PathResult((0, 5), None, None),
    ]
    result = PlanResult(
        grid=grid, goal=(2, 2), paths=paths, prediction=np.random.default_rng(0).random((6, 6)) * 6, model="m"
    )
    figure = plan_figure(result)
    legend = [text.get_text() for text in figure.axes[0].get_legend().get_texts()]
    assert "path 1 from (0, 0) (FCN)" in legend and "path 2 from (5, 0) (A* fallback)" in legend
    assert "path 3 from (0, 5): not found" in legend and "start" in legend and "goal" in legend
    styles = {line.get_label(): line.get_linestyle() for line in figure.axes[0].get_lines()}
    assert styles["path 2 from (5, 0) (A* fallback)"] == "--" and styles["path 1 from (0, 0) (FCN)"] == "-"
    save_png(result, tmp_path / "plan.png")
    assert (tmp_path / "plan.png").read_bytes()[:4] == b"\x89PNG"


def test_a_walled_off_goal_is_said_unreachable_without_compare(tmp_path, models, capsys):
    grid = np.zeros((8, 8), np.uint8)
    grid[:, 4] = 1  # a wall from top to bottom
    (tmp_path / "m.txt").write_text("\n".join("".join("#" if v else "." for v in row) for row in grid))
    argv = ["--map", str(tmp_path / "m.txt"), "--model", str(models / "blind.keras"), "--goal", "0,7"]
    code, out, _ = run(capsys, *argv, "--start", "0,0", "--start", "7,5", "--json")
    paths = json.loads(out)["paths"]
    assert (
        code == 1
        and [p["unreachable"] for p in paths] == [True, False]
        and not any(p["found"] for p in paths)
    )
    code, out, _ = run(capsys, *argv, "--start", "0,0", "--start", "7,5")
    assert "(0, 0): not found (the goal is unreachable)" in out
    assert "(7, 5): not found (the goal is reachable: the network missed it)" in out


def test_the_flood_reaches_what_an_independent_dijkstra_reaches(tmp_path):
    from oracle import dijkstra_costs

    from repro.core.astar import reachable
    from repro.data.grids import random_map

    rng = np.random.default_rng(7)
    for rule in ("paper", "none"):
        for _ in range(5):
            grid = random_map(12, rng)
            free = [tuple(int(v) for v in c) for c in np.argwhere(grid == 0)]
            goal = free[0]
            expected = {cell for cell in free if np.isfinite(dijkstra_costs(grid, goal, rule)[cell])}
            assert reachable(grid, goal, movement=rule) == expected


def test_a_large_map_is_not_drawn_unless_asked_and_its_picture_stays_bounded(tmp_path, capsys):
    from PIL import Image

    from repro.core.result import PathResult, PlanResult
    from repro.drawing import draw, save_png

    grid = np.zeros((300, 300), np.uint8)
    path = [(i, i) for i in range(300)]
    paths = [PathResult((0, 0), path, "fcn")]
    result = PlanResult(grid=grid, goal=(299, 299), paths=paths, prediction=np.zeros((300, 300)), model="m")
    text = draw(result)
    assert text.splitlines()[0] == "the 300x300 map is not drawn (over 120 cells a side; --draw draws it)"
    assert "path * from (0, 0): 299 steps" in text and len(text) < 300
    assert len(draw(result, force=True).splitlines()) > 300
    save_png(result, tmp_path / "big.png")
    width, height = Image.open(tmp_path / "big.png").size
    assert max(width, height) <= 12 * 110 * 1.5  # 12 inches at 110 dpi, the legend beside


@pytest.mark.slow  # the shipped model's quality: retraining it must not break make test
def test_the_shipped_general_model_plans_empty_maps_by_default_within_two_percent_of_the_optimum():
    from repro.api import default_model, plan
    from repro.core.windows import WindowsConfig

    ratios, walked = [], []
    for n in (10, 20, 32):  # below, at and past the size it learnt on: windows at every size
        grid = np.zeros((n, n), np.uint8)
        model = default_model(grid.shape)
        assert model.name.startswith("fcn_20_general_float32"), model
        m = n - 1
        for start, goal in [((0, 0), (m, m)), ((0, m), (m, 0)), ((0, 0), (m, 0)), ((n // 2, 0), (n // 3, m))]:
            result = plan(grid, [start], goal, compare=True)  # the network alone: no fallback
            path = result.paths[0]
            assert path.source == "fcn" and result.mode == "windows", (n, start, goal)
            assert path.path[0] == start and path.path[-1] == goal
            ratios.append(path_length(path.path) / path.astar_length)
            if n <= 20:  # one pass: its walk with no second sweep and no straightening is the network's
                no_finishing = WindowsConfig(tighten=False, straighten=False)
                alone = plan(grid, [start], goal, model=model, windows=no_finishing).paths[0]
                walked.append(path_length(alone.path) / path.astar_length if alone.path else np.inf)
    assert np.mean(ratios) <= 1.02 and max(ratios) <= 1.10, np.round(ratios, 3)
    # the paper models fcn_10 and fcn_20 walk these (--mode windows) at 1.9 times the optimum on average
    assert np.mean(walked) <= 1.05, np.round(walked, 3)


@pytest.mark.parametrize("runtime", ["litert", "openvino"])
def test_one_predictor_shared_by_four_threads_gives_the_serial_paths(runtime):
    from concurrent.futures import ThreadPoolExecutor

    from repro.api import open_predictor
    from repro.core.planner import Planner

    if runtime == "openvino":
        pytest.importorskip("openvino", reason="OpenVINO is an optional extra")
    predictor = open_predictor(
        ROOT / "export" / "fcn_20_float32_resizable.tflite",
        runtime=runtime,
        precision="f32" if runtime == "openvino" else "auto",
    )
    planner = Planner(predictor, PlanOptions(mode="single"))
    rng = np.random.default_rng(4)
    tasks = []
    while len(tasks) < 24:
        grid = (rng.random((20, 20)) < 0.25).astype(np.uint8)
        free = np.argwhere(grid == 0)
        start, goal = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2, replace=False))
        tasks.append((grid, start, goal))
    serial = [planner.plan(g, [s], t).paths[0].path for g, s, t in tasks]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda task: planner.plan(task[0], [task[1]], task[2]).paths[0].path, tasks))
    assert threaded == serial
