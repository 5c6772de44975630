"""``python -m repro plan``: map formats, exit codes, bad input, fallback, MovingAI maps."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from repro.__main__ import main
from repro.core.astar import astar, path_length
from tests.conftest import ROOT

ROOT_MAPS = ROOT / "tests" / "maps"

TEXT = """\
..........
..##......
...#......
...#..#...
......#...
..........
"""


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """A copy of the paper's network, and two degenerate models with the right and wrong input."""
    import keras

    from repro.nn.model import build_model

    folder = tmp_path_factory.mktemp("models")
    rng = np.random.default_rng(0)
    fcn = build_model()
    fcn.set_weights([w + rng.normal(0, 0.05, w.shape).astype(w.dtype) for w in fcn.get_weights()])
    fcn.save(folder / "fcn_10.keras")
    inputs = keras.Input((None, None, 3))
    blind = keras.layers.Conv2D(
        1, 1, kernel_initializer="zeros", bias_initializer=keras.initializers.Constant(-1)
    )
    keras.Model(inputs, blind(inputs)).save(folder / "blind.keras")  # never finds a path
    inputs = keras.Input((None, None, 4))
    keras.Model(inputs, keras.layers.Conv2D(1, 1)(inputs)).save(folder / "four_channels.keras")
    (folder / "junk.keras").write_bytes(b"not a zip")
    (folder / "truncated.keras").write_bytes((folder / "fcn_10.keras").read_bytes()[:100000])
    return folder


def run(capsys, *argv):
    code = main(["plan", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def run_on_text(capsys, folder, model, *extra):
    """``plan`` on TEXT from (0,0) to (5,9) with ``model``."""
    (folder / "m.txt").write_text(TEXT)
    return run(
        capsys,
        "--map",
        str(folder / "m.txt"),
        "--start",
        "0,0",
        "--goal",
        "5,9",
        "--model",
        str(model),
        *extra,
    )


def write_formats(folder):
    grid = np.array([[1 if ch == "#" else 0 for ch in line] for line in TEXT.split()], np.uint8)
    (folder / "map.txt").write_text(TEXT)
    (folder / "binary.txt").write_text("\n".join(" ".join(str(v) for v in row) for row in grid))
    np.save(folder / "map.npy", grid)
    from PIL import Image

    Image.fromarray(((1 - grid) * 255).astype(np.uint8)).save(folder / "map.png")
    rows = ["".join("@" if v else "." for v in row) for row in grid]
    (folder / "map.map").write_text(
        f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows)
    )
    return grid


@pytest.mark.parametrize("name", ["map.txt", "binary.txt", "map.npy", "map.png", "map.map"])
def test_every_map_format_reads_the_same_grid(tmp_path, name):
    from repro.data.mapio import read_map

    grid = write_formats(tmp_path)
    assert (read_map(tmp_path / name) == grid).all()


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


@pytest.mark.parametrize(
    "content, args, message",
    [
        (None, ["--start", "0,0", "--goal", "1,1"], "does not exist"),
        ("...\n..\n", ["--start", "0,0", "--goal", "1,1"], "ragged"),
        ("..x\n...\n", ["--start", "0,0", "--goal", "1,1"], "unknown character"),
        ("...\n...\n", ["--start", "5,0", "--goal", "1,1"], "outside"),
        ("#..\n...\n", ["--start", "0,0", "--goal", "1,1"], "on an obstacle"),
        ("...\n..#\n", ["--start", "0,0", "--goal", "1,2"], "on an obstacle"),
        ("...\n...\n", ["--start", "0,0", "--goal", "oops"], "ROW,COL"),
        ("...\n...\n", ["--start", "0,0", "--goal", "1,2", "--repredict", "-1"], "--repredict"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, models, capsys, content, args, message):
    path = tmp_path / "bad.txt"
    if content is not None:
        path.write_text(content)
    code, out, err = run(capsys, "--map", str(path), "--model", str(models / "blind.keras"), *args)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    "name, message",
    [
        ("junk.keras", "not a complete .keras archive"),
        ("truncated.keras", "not a complete .keras archive"),
        ("four_channels.keras", "does not take"),
        ("missing.keras", "does not exist"),
    ],
)
def test_a_bad_model_is_one_line_and_exit_2(tmp_path, models, capsys, name, message):
    code, _, err = run_on_text(capsys, tmp_path, models / name)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_a_fixed_size_tflite_model_refuses_a_map_it_does_not_fit(tmp_path, capsys):
    shipped = ROOT / "export"
    code, _, err = run_on_text(capsys, tmp_path, shipped / "fcn_10_float32.tflite")  # TEXT is 6 x 10
    assert code == 2 and "takes 10x10" in err
    code, out, _ = run_on_text(capsys, tmp_path, shipped / "fcn_10_float32_resizable.tflite")
    assert code == 0 and "path * from (0, 0)" in out and "(FCN)" in out


def test_a_directory_or_an_oversized_single_pass_is_refused_in_one_line(tmp_path, models, capsys):
    code, _, err = run(capsys, "--map", str(tmp_path), "--start", "0,0", "--goal", "1,1")
    assert code == 2 and "is a directory" in err
    np.save(tmp_path / "huge.npy", np.zeros((1000, 1000), np.uint8))
    argv = ["--map", str(tmp_path / "huge.npy"), "--start", "0,0", "--goal", "9,9"]
    model = ["--model", str(ROOT / "export" / "fcn_20_float32_resizable.tflite")]
    code, _, err = run(capsys, *argv, *model, "--mode", "single")
    assert code == 2 and "too large for LiteRT" in err and len(err.strip().splitlines()) == 1
    code, out, _ = run(capsys, *argv, *model)  # auto: windows of 20 x 20 need no such memory
    assert code == 0 and "windows mode" in out


def test_the_size_guard_follows_the_backends_memory():
    from repro.core.memory import check_memory
    from repro.files import InputError

    check_memory((500, 500), "keras", available=2**34)  # 1.2 GiB of 16: fine
    with pytest.raises(
        InputError, match=r"needs about 3\.1 GiB for one keras forward pass, more than the 0\.8 GiB"
    ):
        check_memory((800, 800), "keras", available=2**30)  # 800*800*5200 B = 3.10 GiB
    with pytest.raises(InputError, match="keras forward pass"):
        check_memory((2000, 2000), "keras", available=24 * 2**30)  # the case that ran out of memory
    check_memory((900, 1000), "litert", available=2**34)  # just under LiteRT's tensor limit
    with pytest.raises(InputError, match="too large for LiteRT"):
        check_memory((1000, 1000), "litert", available=2**40)


@pytest.mark.parametrize("target", ["plan.png/", "file.txt/plan.png", "/proc/plan.png", "plan.svg", "plan"])
def test_a_png_that_cannot_be_written_is_one_line_and_loses_nothing(tmp_path, models, capsys, target):
    (tmp_path / "file.txt").write_text("keep me")
    (tmp_path / "plan.png").mkdir()
    png = target if target.startswith("/") else str(tmp_path / target)
    code, _, err = run_on_text(capsys, tmp_path, models / "blind.keras", "--png", png)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert (tmp_path / "file.txt").read_text() == "keep me" and not list(tmp_path.glob(".*tmp*"))


def test_a_full_disk_on_standard_output_is_one_line_and_exit_2():
    import os
    import subprocess
    import sys

    if not os.path.exists("/dev/full"):
        pytest.skip("this system has no /dev/full")
    command = [sys.executable, "-m", "repro", "plan", "--map", str(ROOT_MAPS / "rooms.txt"), "--start", "0,0"]
    command += ["--goal", "5,4", "--model", str(ROOT / "export" / "fcn_10_float32_resizable.tflite")]
    with open("/dev/full", "w") as full:
        done = subprocess.run(command, cwd=ROOT, stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    # One line: LiteRT's own "Created TensorFlow Lite XNNPACK delegate" is silenced too.
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["error: cannot write: No space left on device"]


def test_an_unreadable_image_is_refused(tmp_path, capsys):
    (tmp_path / "broken.png").write_bytes(b"\x89PNG broken")
    code, _, err = run(capsys, "--map", str(tmp_path / "broken.png"), "--start", "0,0", "--goal", "1,1")
    assert code == 2 and "not a readable image" in err


def test_the_real_command_prints_one_stderr_line_for_a_broken_model(tmp_path):
    import subprocess
    import sys

    from tests.conftest import ROOT

    (tmp_path / "junk.keras").write_bytes(b"junk")
    command = [
        sys.executable,
        "-m",
        "repro",
        "plan",
        "--map",
        str(ROOT / "tests" / "maps" / "rooms.txt"),
        "--start",
        "0,0",
        "--goal",
        "5,4",
        "--model",
        str(tmp_path / "junk.keras"),
    ]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert len(done.stderr.strip().splitlines()) == 1 and "not a Keras model" in done.stderr


def test_the_shipped_rooms_map_reads_and_has_its_hand_counted_optimum():
    from repro.data.mapio import read_map

    grid = read_map(ROOT_MAPS / "rooms.txt")
    assert grid.shape == (10, 10) and grid[5, 4] == 0
    # (9,0) -> (9,1) -> (9,2) -> (9,3) -> (8,4) -> (7,4)... hand count: 3 straight, then a diagonal
    # to (8,4), up to (7,4), diagonal to (6,5), diagonal to (5,4): 4 + 3 * sqrt(2) = 8.243
    assert path_length(astar(grid, (9, 0), (5, 4))) == pytest.approx(4 + 3 * 2**0.5)


def test_drawing_labels_stay_unique_past_nine_starts_and_mark_shared_cells():
    from repro.core.result import PathResult, PlanResult
    from repro.drawing import LABELS, draw

    grid = np.zeros((12, 12), np.uint8)
    goal = (11, 11)
    paths = [PathResult((r, 0), [(r, 0), (r, 1)], "fcn") for r in range(11)]
    paths.append(PathResult((0, 5), [(0, 5), (1, 1)], "fcn"))  # (1, 1) is on path 2 too
    text = draw(PlanResult(grid, goal, paths, np.zeros((12, 12)), "m"))
    rows = text.splitlines()[:12]
    assert rows[9].split()[1] == "a" and rows[10].split()[1] == "b"  # paths 10 and 11
    assert rows[1].split()[1] == "&" and "& marks a cell on more than one path" in text
    assert "path a from (9, 0)" in text and len(set(LABELS)) == len(LABELS) == 35
    many = [PathResult((r, c), None, None) for r in range(6) for c in range(6)]
    assert "paths past the 35th are all drawn as +" in draw(PlanResult(grid, goal, many, grid, "m"))


def test_the_default_model_is_the_shipped_float32_tflite_of_the_nearest_size(tmp_path):
    from repro.api import default_model

    for name in ["fcn_10.keras", "fcn_10_float32.tflite", "fcn_10_float32_resizable.tflite", "fcn_20.keras"]:
        (tmp_path / name).write_bytes(b"")
    assert default_model((10, 10), tmp_path).name == "fcn_10_float32.tflite"
    assert default_model((9, 12), tmp_path).name == "fcn_10_float32_resizable.tflite"
    assert default_model((19, 21), tmp_path).name == "fcn_20.keras"  # no TFLite shipped for 20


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


def test_a_scenario_file_plans_every_task_against_its_listed_optimum(tmp_path, capsys):
    (tmp_path / "open.map").write_text("type octile\nheight 10\nwidth 10\nmap\n" + "..........\n" * 10)
    # x, y = column, row; the listed optima are the octile distances
    lines = [
        "version 1",
        "0\topen.map\t10\t10\t0\t0\t9\t9\t12.72792206",
        "0\topen.map\t10\t10\t0\t9\t5\t9\t5.00000000",
    ]
    (tmp_path / "open.map.scen").write_text("\n".join(lines) + "\n")
    argv = [
        "--map",
        str(tmp_path / "open.map"),
        "--scen",
        str(tmp_path / "open.map.scen"),
        "--corner-rule",
        "none",
    ]
    code, out, _ = run(capsys, *argv, "--json")
    summary = json.loads(out)
    assert code == 0 and summary["tasks"] == 2 and summary["found_by_network"] == 2
    assert [t["start"] for t in summary["paths"]] == [[0, 0], [9, 0]] and summary["paths"][1]["goal"] == [
        9,
        5,
    ]
    assert all(t["ratio"] >= 1 - 1e-9 for t in summary["paths"])
    code, out, _ = run(capsys, *argv)
    assert "2 tasks" in out and "found by the network: 2 (100.0 %)" in out
    code, _, err = run(capsys, *argv, "--start", "0,0")
    assert code == 2 and "give no --start" in err
    code, _, err = run(capsys, "--map", str(tmp_path / "open.map"))
    assert code == 2 and "give --start and --goal" in err


def test_the_picture_has_a_legend_and_draws_a_fallback_path_dashed(tmp_path):
    from repro.core.result import PathResult, PlanResult
    from repro.drawing import plan_figure, save_png

    grid = np.zeros((6, 6), np.uint8)
    paths = [
        PathResult((0, 0), [(0, 0), (1, 1), (2, 2)], "fcn"),
        PathResult((5, 0), [(5, 0), (4, 1), (3, 2), (2, 2)], "astar"),
        PathResult((0, 5), None, None),
    ]
    result = PlanResult(grid, (2, 2), paths, np.random.default_rng(0).random((6, 6)) * 6, "m")
    figure = plan_figure(result)
    legend = [text.get_text() for text in figure.axes[0].get_legend().get_texts()]
    assert "path 1 from (0, 0) (FCN)" in legend and "path 2 from (5, 0) (A* fallback)" in legend
    assert "path 3 from (0, 5): not found" in legend and "start" in legend and "goal" in legend
    styles = {line.get_label(): line.get_linestyle() for line in figure.axes[0].get_lines()}
    assert styles["path 2 from (5, 0) (A* fallback)"] == "--" and styles["path 1 from (0, 0) (FCN)"] == "-"
    save_png(result, tmp_path / "plan.png")
    assert (tmp_path / "plan.png").read_bytes()[:4] == b"\x89PNG"


def test_a_special_file_as_output_is_refused_and_stays_what_it_was(tmp_path, models, capsys):
    import os
    import stat

    fifo = tmp_path / "plan.png"
    os.mkfifo(fifo)  # a special file made here, never one under /dev
    code, _, err = run_on_text(capsys, tmp_path, models / "blind.keras", "--png", str(fifo))
    assert code == 2 and "not a regular file" in err and stat.S_ISFIFO(os.stat(fifo).st_mode)
    os.mkfifo(tmp_path / "d.npz")
    from repro.__main__ import main

    assert main(["data", "--size", "10", "--samples", "5", "--out", str(tmp_path / "d.npz")]) == 2
    assert stat.S_ISFIFO(os.stat(tmp_path / "d.npz").st_mode)


WALLS = np.array([[0, 0, 0, 0], [1, 1, 1, 0], [0, 0, 0, 0]], np.uint8)  # a wall with a gap on the right


@pytest.mark.parametrize("mode", ["I;16", "P", "LA", "RGBA", "RGB", "1", "CMYK"])
def test_an_image_map_is_read_by_its_real_brightness_in_every_mode(tmp_path, mode):
    from PIL import Image

    from repro.data.mapio import read_map

    light = np.where(WALLS == 1, 0.125, 1.0)  # walls an eighth of white, as a 16-bit 8192 of 65535
    if mode == "I;16":
        image = Image.fromarray((light * 65535).astype(np.uint16))
        assert image.mode == "I;16"
    else:
        image = Image.fromarray((light * 255).astype(np.uint8), "L").convert(mode)
    image.save(tmp_path / "m.png" if mode != "CMYK" else tmp_path / "m.tif")
    assert np.array_equal(read_map(tmp_path / ("m.png" if mode != "CMYK" else "m.tif")), WALLS)


def test_a_transparent_pixel_is_an_obstacle_and_a_float_image_is_refused(tmp_path):
    from PIL import Image

    from repro.data.mapio import read_map
    from repro.files import InputError

    rgba = np.full((3, 4, 4), 255, np.uint8)
    rgba[..., 3][WALLS == 1] = 0  # white but transparent: unknown space
    Image.fromarray(rgba, "RGBA").save(tmp_path / "m.png")
    assert np.array_equal(read_map(tmp_path / "m.png"), WALLS)
    Image.fromarray(np.ones((3, 4), np.float32), "F").save(tmp_path / "f.tif")
    with pytest.raises(InputError, match="floating-point image"):
        read_map(tmp_path / "f.tif")


def test_a_picture_past_pillows_pixel_limit_is_one_line(tmp_path, monkeypatch, capsys):
    from PIL import Image

    Image.fromarray(np.full((20, 20), 255, np.uint8)).save(tmp_path / "big.png")
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 100)  # 400 pixels: past twice the limit
    code, out, err = run(capsys, "--map", str(tmp_path / "big.png"), "--start", "0,0", "--goal", "19,19")
    assert code == 2 and out == "" and "more pixels than Pillow reads safely (100)" in err


@pytest.mark.parametrize(
    "args, message",
    [
        (["--start", "-1,0", "--goal", "1,1"], "start (-1, 0) is outside the 2x3 grid"),
        (["--start", "0,0", "--start", "0,1", "--goal", "1,1", "--goal", "1,2"], "not 2 starts and 2 goals"),
        (["--start", "0,0", "--goal", "1,1", "--png", ""], "--png: expected a file name"),
        (["--start", "0,0", "--goal", "1,1", "--window", "0"], "--window must be at least 2"),
    ],
)
def test_odd_values_are_refused_in_one_line_not_taken_silently(tmp_path, capsys, args, message):
    (tmp_path / "m.txt").write_text("...\n...\n")
    code, out, err = run(capsys, "--map", str(tmp_path / "m.txt"), *args)
    assert code == 2 and out == "" and message in err and len(err.strip().splitlines()) == 1


def test_a_closed_pipe_or_closed_streams_end_quietly(tmp_path):
    import subprocess
    import sys

    command = [sys.executable, "-m", "repro", "plan", "--map", str(ROOT_MAPS / "rooms.txt")]
    command += ["--start", "0,0", "--goal", "5,4"]
    reader = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    reader.stdout.close()  # as `| head -0` leaves
    assert reader.wait(timeout=60) == 141 and reader.stderr.read() == b""
    for closed in ("<&-", ">&-"):
        done = subprocess.run(
            f"{' '.join(command)} --json {closed}", shell=True, capture_output=True, text=True, cwd=ROOT
        )
        assert "Traceback" not in done.stderr and done.returncode in (0, 141), done.stderr


def write_open_scenarios(folder, name="open.map", size=(10, 10), separator="\t", field="9"):
    (folder / "open.map").write_text("type octile\nheight 10\nwidth 10\nmap\n" + "..........\n" * 10)
    line = separator.join(["0", name, str(size[0]), str(size[1]), "0", "0", field, "9", "12.72792206"])
    (folder / "open.map.scen").write_text(f"version 1\n{line}\n")
    return ["--map", str(folder / "open.map"), "--scen", str(folder / "open.map.scen")]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"separator": " "}, "expected 9 (fields are separated by tabs)"),
        ({"field": "9.5"}, "must be integers"),
        ({"name": "other.map"}, "the scenario file is for other.map, not open.map"),
        ({"size": (12, 10)}, "lists maps of 12x10 (width x height), this map is 10x10"),
    ],
)
def test_a_scenario_file_for_another_map_or_with_bad_fields_is_one_line(tmp_path, capsys, kwargs, message):
    code, out, err = run(capsys, *write_open_scenarios(tmp_path, **kwargs))
    assert code == 2 and out == "" and message in err and len(err.strip().splitlines()) == 1


def test_a_scenario_file_plans_by_movingais_rule_and_names_it(tmp_path, capsys):
    argv = write_open_scenarios(tmp_path)
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "corner rule none (as MovingAI's listed optima)" in out and "fallback" not in out
    code, out, _ = run(capsys, *argv, "--corner-rule", "paper", "--fallback", "astar")
    assert "corner rule paper (MovingAI's optima assume none)" in out and "with the astar fallback" in out


@pytest.mark.parametrize(
    "name, make, message",
    [
        ("fifo.txt", lambda p: os.mkfifo(p), "is not a regular file"),
        ("empty.txt", lambda p: p.write_bytes(b""), "is empty"),
        ("map.npz", lambda p: np.savez(p, grid=np.zeros((3, 3))), "an .npz archive is a dataset"),
        ("map.webp", lambda p: p.write_bytes(b"RIFF"), "WebP is not read"),
        ("renamed.npy", lambda p: p.write_bytes(_npz_bytes()), "is an .npz archive, not one .npy array"),
        ("complex.npy", lambda p: np.save(p, np.zeros((3, 3), complex)), "dtype complex128 is not a grid"),
        ("records.npy", lambda p: np.save(p, np.zeros((3, 3), [("a", "i4")])), "is not a grid of 0 and 1"),
    ],
)
def test_a_map_file_that_is_no_map_says_what_it_is(tmp_path, capsys, name, make, message):
    make(tmp_path / name)
    code, out, err = run(capsys, "--map", str(tmp_path / name), "--start", "0,0", "--goal", "2,2")
    assert code == 2 and out == "" and message in err and len(err.strip().splitlines()) == 1


def _npz_bytes() -> bytes:
    import io

    buffer = io.BytesIO()
    np.savez(buffer, grid=np.zeros((3, 3)))
    return buffer.getvalue()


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
    result = PlanResult(grid, (299, 299), [PathResult((0, 0), path, "fcn")], np.zeros((300, 300)), "m")
    text = draw(result)
    assert text.splitlines()[0] == "the 300x300 map is not drawn (over 120 cells a side; --draw draws it)"
    assert "path * from (0, 0): 299 steps" in text and len(text) < 300
    assert len(draw(result, force=True).splitlines()) > 300
    save_png(result, tmp_path / "big.png")
    width, height = Image.open(tmp_path / "big.png").size
    assert max(width, height) <= 12 * 110 * 1.5  # 12 inches at 110 dpi, the legend beside


def test_a_small_map_does_not_read_the_free_memory_and_a_large_one_does(monkeypatch):
    from repro.core import memory

    reads = []
    monkeypatch.setattr(memory, "available_memory", lambda: reads.append(1) or 2**40)
    memory.check_memory((20, 20), "litert")  # 1 MB: below OURS.memory_check_floor
    assert reads == []
    memory.check_memory((400, 400), "litert")  # 384 MB
    assert reads == [1]
