"""Edges a new user meets (issue 43): inputs that lost data, crashed or said the wrong thing.

Each test is named after the behaviour it checks; every one failed on cd887d4. They plan with
the shipped float32 files on LiteRT (named: ``--runtime auto`` depends on the CPU).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from plan_cli import ROOT_MAPS, run

from repro.__main__ import main
from repro.data.mapio import parse_text_grid, read_map, read_scenarios
from repro.files import InputError
from tests.conftest import ROOT

EXPORT = ROOT / "export"
LITERT = ("--runtime", "litert")


def empty(path, n: int = 10):
    np.save(path, np.zeros((n, n), np.uint8))
    return str(path)


def one_line(err: str) -> bool:
    return len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_a_picture_that_is_the_input_map_is_refused_before_any_work(tmp_path, capsys):
    from PIL import Image

    victim = tmp_path / "victim.png"
    Image.fromarray(np.full((10, 10), 255, np.uint8)).save(victim)
    before = victim.read_bytes()
    code, out, err = run(
        capsys, "--map", str(victim), "--start", "0,0", "--goal", "9,9", "--png", str(victim)
    )
    assert code == 2 and out == "" and one_line(err) and "is the --map file" in err
    assert victim.read_bytes() == before
    link = tmp_path / "link.png"  # another name for the same file
    link.symlink_to(victim)
    code, _, err = run(capsys, "--map", str(victim), "--start", "0,0", "--goal", "9,9", "--png", str(link))
    assert code == 2 and "is the --map file" in err and victim.read_bytes() == before


@pytest.mark.parametrize("window", ["2", "4"])
def test_a_window_below_what_a_pass_needs_is_one_line(tmp_path, capsys, window):
    argv = ["--map", empty(tmp_path / "m.npy", 30), "--start", "0,0", "--goal", "29,29", *LITERT]
    code, _, err = run(capsys, *argv, "--mode", "windows", "--window", window)
    assert code == 2 and one_line(err) and "--window must be at least 5 cells" in err


def test_a_window_larger_than_the_map_needs_is_cut_to_it(tmp_path, capsys):
    from repro.core.planner import Planner, PlanOptions
    from repro.core.runtime import LiteRTPredictor

    predictor = LiteRTPredictor(EXPORT / "fcn_20_float32_resizable.tflite")
    planner = Planner(predictor, PlanOptions(window=100000))
    assert planner.window_for((10, 10)) == 20  # the model's own window: no wider
    assert planner.window_for((64, 30)) == 64  # the map's larger side
    argv = ["--map", empty(tmp_path / "m.npy"), "--start", "0,0", "--goal", "9,9", *LITERT, "--json"]
    code, out, _ = run(capsys, *argv, "--mode", "windows", "--window", "100000")
    assert code == 0 and json.loads(out)["complete"]


def test_windows_mode_checks_the_memory_of_its_batch():
    from repro.core.memory import check_memory

    with pytest.raises(InputError, match="12 maps x 8 views of 20x20 in one batch needs about"):
        check_memory((20, 20), "keras", available=2**24, maps=12, views=8)
    check_memory((20, 20), "keras", available=2**34, maps=12, views=8)


def test_eight_views_too_large_for_litert_name_the_views_not_the_map(tmp_path, capsys):
    argv = ["--map", empty(tmp_path / "m.npy", 400), "--start", "0,0", "--goal", "9,9", *LITERT]
    code, _, err = run(capsys, *argv, "--mode", "single", "--symmetries", "8")
    assert code == 2 and one_line(err) and "8 views of 400x400 in one batch" in err
    assert "fewer --symmetries" in err


@pytest.mark.parametrize(
    "optimum, message",
    [
        ("0", "positive number"),
        ("inf", "positive number"),
        ("nan", "positive number"),
        ("-3", "positive number"),
    ],
)
def test_a_scenario_optimum_that_is_no_positive_length_is_refused(tmp_path, optimum, message):
    scen = tmp_path / "t.scen"
    scen.write_text(f"version 1\n0\tm.map\t10\t10\t0\t0\t9\t9\t{optimum}\n")
    with pytest.raises(InputError, match=message):
        read_scenarios(scen)


def test_an_unknown_scenario_version_is_refused(tmp_path):
    scen = tmp_path / "t.scen"
    scen.write_text("version 2\n0\tm.map\t10\t10\t0\t0\t9\t9\t12.7\n")
    with pytest.raises(InputError, match="only MovingAI's version 1"):
        read_scenarios(scen)


def test_a_scenario_task_on_its_own_goal_counts_as_found_and_optimal(tmp_path, capsys):
    grid = tmp_path / "m.map"
    grid.write_text("type octile\nheight 10\nwidth 10\nmap\n" + "..........\n" * 10)
    scen = tmp_path / "m.map.scen"
    scen.write_text("version 1\n0\tm.map\t10\t10\t3\t3\t3\t3\t0\n0\tm.map\t10\t10\t0\t0\t9\t0\t9\n")
    code = main(["plan", "--map", str(grid), "--scen", str(scen), *LITERT, "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["found_by_network"] == 2 and summary["paths"][0]["ratio"] == 1.0
    for key in ("runtime", "precision", "model_sha256"):
        assert summary[key], key


def test_every_json_the_plan_prints_is_strict(tmp_path, capsys):
    from repro.files import json_text

    strict = json_text({"ratio": float("inf"), "mean": np.float64("nan"), "length": np.float32(1.5)})
    assert json.loads(strict) == {"ratio": None, "mean": None, "length": 1.5}
    argv = ["--map", empty(tmp_path / "m.npy"), "--goal", "9,9", *LITERT, "--json", "--compare"]
    (tmp_path / "wall.txt").write_text("..#..\n..#..\n..#..\n..#..\n..#..\n")
    for extra in (["--start", "0,0"], ["--start", "9,9"]):
        code, out, _ = run(capsys, *argv, *extra)
        json.loads(out, parse_constant=lambda name: pytest.fail(f"{name} in the JSON"))
    code, out, _ = run(
        capsys, "--map", str(tmp_path / "wall.txt"), "--start", "0,0", "--goal", "0,4", "--json"
    )
    assert code == 1
    json.loads(out, parse_constant=lambda name: pytest.fail(f"{name} in the JSON"))


def test_a_32_bit_integer_picture_of_8_bit_values_reads_by_its_brightness(tmp_path):
    from PIL import Image

    pixels = np.full((4, 4), 255, np.int32)
    pixels[1, 2] = 0
    path = tmp_path / "i32.tif"
    Image.fromarray(pixels, "I").save(path)
    assert Image.open(path).mode == "I"
    expected = np.zeros((4, 4), np.uint8)
    expected[1, 2] = 1
    assert np.array_equal(read_map(path), expected)


def test_threads_past_the_cpus_are_one_line_not_a_crash(tmp_path):
    argv = [sys.executable, "-m", "repro", "plan", "--map", empty(tmp_path / "m.npy"), "--start", "0,0"]
    done = subprocess.run(
        [*argv, "--goal", "9,9", "--threads", "100000", *LITERT], capture_output=True, text=True, cwd=ROOT
    )
    assert done.returncode == 2 and one_line(done.stderr) and "--threads must be at most" in done.stderr


def test_a_dataset_too_large_for_memory_is_one_line_before_any_map(tmp_path, capsys):
    code = main(["data", "--size", "100000", "--samples", "10", "--out", str(tmp_path / "x.npz")])
    err = capsys.readouterr().err
    assert code == 2 and one_line(err) and "GiB to build" in err and not list(tmp_path.iterdir())


@pytest.mark.parametrize("separator", ["\v", "\f", "\x85", "\u2028"])
def test_only_a_newline_ends_a_row_of_a_text_map(separator):
    with pytest.raises(InputError, match="unknown character"):
        parse_text_grid(f"....{separator}....\n....\n")


def test_text_map_errors_name_the_line_and_column_of_the_file():
    with pytest.raises(InputError, match="line 4 has 3 cells, line 1 has 4"):
        parse_text_grid("....\n\n\n...\n")
    with pytest.raises(InputError, match="'x' at line 2, column 5"):
        parse_text_grid("....\n. . x.\n")


def test_a_start_on_its_goal_says_so(tmp_path, capsys):
    argv = ["--map", empty(tmp_path / "m.npy"), "--start", "4,4", "--goal", "4,4", *LITERT]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "0 steps, length 0.000 (the start is the goal)" in out and "(FCN)" not in out


def test_a_fixed_size_file_plans_a_smaller_map_padded_as_the_windows_do(tmp_path, capsys):
    small = tmp_path / "five.txt"
    small.write_text(".....\n.....\n..#..\n.....\n.....\n")
    code, out, _ = run(capsys, "--map", str(small), "--start", "0,0", "--goal", "4,4", *LITERT, "--model",
                       str(EXPORT / "fcn_10_float32.tflite"), "--json", "--compare")  # fmt: skip
    record = json.loads(out)
    assert code == 0 and record["paths"][0]["found"] and record["paths"][0]["ratio"] == pytest.approx(1.0)
    big = tmp_path / "big.npy"
    np.save(big, np.zeros((12, 12), np.uint8))
    code, _, err = run(capsys, "--map", str(big), "--start", "0,0", "--goal", "9,9", "--mode", "single",
                       "--model", str(EXPORT / "fcn_10_float32.tflite"), *LITERT)  # fmt: skip
    assert code == 2 and one_line(err) and "takes maps of at most 10x10 cells" in err
    assert "got a 12x12 map" in err and "np." not in err


def test_a_shipped_model_is_named_from_any_folder(tmp_path):
    argv = [sys.executable, "-m", "repro", "plan", "--map", empty(tmp_path / "m.npy"), "--start", "0,0"]
    for model in ("fcn_10", "export/fcn_10_float32.tflite"):
        done = subprocess.run(
            [*argv, "--goal", "9,9", "--model", model, "--json", *LITERT],
            capture_output=True,
            text=True,
            cwd=tmp_path,
        )
        assert done.returncode in (0, 1), done.stderr
        assert json.loads(done.stdout)["model"].endswith("fcn_10_float32.tflite")
    done = subprocess.run([*argv, "--goal", "9,9", "--model", "fcn_99"], capture_output=True, text=True)
    assert done.returncode == 2 and "the shipped models are in" in done.stderr and "fcn_10" in done.stderr
    assert "fcn3d_10" in done.stderr  # the 3D model is listed too (issue 66)


def test_the_api_takes_integer_points_and_arrays_and_refuses_the_rest():
    from repro.api import plan

    grid = np.zeros((10, 10), np.uint8)
    model = EXPORT / "fcn_10_float32.tflite"
    result = plan(grid, np.array([[0, 0]]), np.array([9, 9]), model=model, runtime="litert")
    assert result.paths[0].start == (0, 0) and result.goal == (9, 9)
    assert plan(grid, [(np.int64(0), np.int32(0))], (9, 9), model=model, runtime="litert").complete
    with pytest.raises(InputError, match=r"start must be a \(row, col\) pair of integers, got \(2.9, 3.9\)"):
        plan(grid, [(2.9, 3.9)], (9, 9), model=model, runtime="litert")
    with pytest.raises(InputError, match="grid rows must all have the same length"):
        plan([[0, 0], [0]], [(0, 0)], (1, 1), model=model)
    with pytest.raises(InputError, match=r"shape \(k, 2\)"):
        plan(grid, np.array([0, 0, 1]), (9, 9), model=model)


def test_a_point_on_the_command_line_is_digits_only(tmp_path, capsys):
    code, _, err = run(capsys, "--map", empty(tmp_path / "m.npy"), "--start", "0,0", "--goal", "9_0,9")
    assert (
        code == 2
        and one_line(err)
        and "expected ROW,COL in digits (Z,ROW,COL on a 3-D map; X,Y in metres with --world), got '9_0,9'"
        in err
    )


def test_stage_messages_name_what_the_user_gave(tmp_path, capsys):
    assert main(["bench", "training", "--samples", "-5"]) == 2
    assert "--samples must be at least 1, got -5" in capsys.readouterr().err
    assert main(["bench", "latency", "--repeats", "0"]) == 2
    assert "--repeats must be at least 1, got 0" in capsys.readouterr().err
    file = tmp_path / "paper-data"
    file.write_text("not a folder")
    assert main(["authors", "--paper-data", str(file), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "is a file" in err and "does not exist" not in err
    (tmp_path / "binary.bin").write_bytes(bytes(range(256)))
    assert main(["plan", "--map", str(ROOT_MAPS / "rooms.txt"), "--scen", str(tmp_path / "binary.bin")]) == 2
    assert "scenario file" in capsys.readouterr().err


def test_a_ctrl_c_while_the_command_line_loads_is_one_line_and_exit_130():
    code = (
        "import builtins, sys\n"
        "real = builtins.__import__\n"
        "def interrupted(name, *a, **k):\n"
        "    if name == 'repro.cli':\n"
        "        raise KeyboardInterrupt\n"
        "    return real(name, *a, **k)\n"
        "builtins.__import__ = interrupted\n"
        "from repro.__main__ import console\n"
        "sys.argv = ['repro', 'plan', '--help']\n"
        "console()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 130 and done.stderr.strip() == "interrupted"


@pytest.mark.parametrize("suffix", [".pbm", ".ppm"])
def test_netpbm_pictures_are_read_as_pictures(tmp_path, suffix):
    from PIL import Image

    pixels = np.full((3, 5), 255, np.uint8)
    pixels[2, 1] = 0
    image = Image.fromarray(pixels).convert("1" if suffix == ".pbm" else "RGB")
    image.save(tmp_path / f"m{suffix}")
    expected = (pixels == 0).astype(np.uint8)
    assert np.array_equal(read_map(tmp_path / f"m{suffix}"), expected)


def test_an_animated_picture_is_refused_not_read_by_its_first_frame(tmp_path):
    from PIL import Image

    frames = [Image.fromarray(np.full((4, 4), v, np.uint8)) for v in (0, 255)]
    frames[0].save(tmp_path / "a.gif", save_all=True, append_images=frames[1:])
    with pytest.raises(InputError, match="holds 2 pictures"):
        read_map(tmp_path / "a.gif")


@pytest.mark.parametrize("name", ["e.map", "e.npy"])
def test_an_empty_map_file_is_named_in_its_error(tmp_path, name):
    path = tmp_path / name
    if name.endswith(".map"):
        path.write_text("type octile\nheight 0\nwidth 0\nmap\n")
    else:
        np.save(path, np.zeros((0, 0), np.uint8))
    with pytest.raises(InputError, match=f"map file {path}: the map has no cells"):
        read_map(path)
