"""An installed ``repro``: its metadata, the shipped models it carries, and the one-line errors of
a base install (numpy and LiteRT only) for what needs an extra."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib

import pytest

from tests.conftest import ROOT

PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_the_base_install_is_numpy_and_litert_and_installs_the_default_models():
    assert sorted(d.split(">")[0] for d in PROJECT["project"]["dependencies"]) == ["ai-edge-litert", "numpy"]
    assert PROJECT["project"]["scripts"]["repro"] == "repro.__main__:console"
    files = PROJECT["tool"]["setuptools"]["data-files"]["share/repro/export"]
    assert all((ROOT / name).is_file() for name in files)
    from repro.api import default_model

    for shape in ((10, 10), (15, 15), (20, 20), (12, 17)):  # every file the default can pick is installed
        assert f"export/{default_model(shape).name}" in files
    from repro.api import model_3d

    for shape in ((10, 10, 10), (6, 7, 8)):  # and the 3D model's, for a (z, row, col) map (issue 66)
        assert f"export/{model_3d(shape).name}" in files


def run_blocked(*argv: str, cwd=None) -> subprocess.CompletedProcess:
    """``repro ARGV`` with every optional module blocked, as in a base install."""
    blocked = [
        "tensorflow",
        "keras",
        "scipy",
        "matplotlib",
        "PIL",
        "tqdm",
        "tflite_micro",
        "tcod",
        "yaml",
        "rclpy",
    ]
    script = (
        "import sys\n"
        f"for name in {blocked!r}:\n"
        "    sys.modules[name] = None\n"
        "from repro.__main__ import main\n"
        f"sys.exit(main({list(argv)!r}))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}  # this checkout's package, from any folder
    return subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=cwd or ROOT, timeout=120, env=env
    )


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["plan", "--map", "tests/maps/rooms.txt", "--start", "0,0", "--goal", "5,4", "--png", "x.png"],
            "--png needs matplotlib",
        ),
        (
            [
                "plan",
                "--map",
                "tests/maps/rooms.txt",
                "--start",
                "0,0",
                "--goal",
                "5,4",
                "--model",
                "export/fcn_10.keras",
            ],
            "a .keras model needs tensorflow",
        ),
        (["train", "--data", "d.npz", "--out", "runs/x"], "the train stage needs tensorflow"),
        (["data", "--size", "10", "--out", "d.npz"], "the data stage needs"),
        (
            ["evaluate", "--model", "export/fcn_10_float32.tflite", "--data", "d.npz"],
            "the evaluate stage needs scipy",
        ),
    ],
)
def test_a_feature_without_its_extra_says_which_to_install_in_one_line(tmp_path, argv, message):
    done = run_blocked(*argv)
    assert done.returncode == 2 and done.stdout == "", done.stderr
    assert done.stderr.strip().splitlines() == [done.stderr.strip()] and message in done.stderr
    assert 'pip install "repro[pipeline]"' in done.stderr
    assert not (ROOT / "x.png").exists()


@pytest.mark.parametrize(
    "argv, message, extra",
    [
        (["ros", "--ros-args", "-p", "model:=fcn_20"], "repro ros needs rclpy", "ros"),
        (["plan", "--map", "m.yaml", "--start", "0,0", "--goal", "1,1"], "a ROS YAML map needs yaml", "maps"),
        # issue 55: Pillow alone is enough, the maps extra brings it (not the whole pipeline)
        (["plan", "--map", "m.png", "--start", "0,0", "--goal", "5,4"], "a picture map needs PIL", "maps"),
    ],
)
def test_the_robot_features_without_their_extra_say_which_to_install(argv, message, extra):
    done = run_blocked(*argv)
    assert done.returncode == 2 and done.stdout == "" and len(done.stderr.strip().splitlines()) == 1
    assert message in done.stderr and f'pip install "repro[{extra}]"' in done.stderr


def test_the_base_install_plans_from_any_folder_with_the_shipped_models(tmp_path):
    (tmp_path / "m.txt").write_text((ROOT / "tests" / "maps" / "rooms.txt").read_text())
    done = run_blocked("plan", "--map", "m.txt", "--start", "0,0", "--goal", "5,4", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert '"complete": true' in done.stdout and "fcn_20_general_float32_resizable.tflite" in done.stdout


def test_the_command_calls_itself_repro():
    from repro.cli import parser

    assert parser().format_usage().startswith("usage: repro ")


def test_evaluate_scores_a_tflite_file_without_tensorflow_or_matplotlib():
    script = (
        "import sys, json, io, contextlib\n"
        "for name in ('tensorflow', 'keras', 'matplotlib'):\n"
        "    sys.modules[name] = None\n"
        "from repro.__main__ import main\n"
        "argv = ['evaluate', '--model', 'export/fcn_10_float32.tflite', '--data',\n"
        "        'data/authors/maze_10x10_figures.npz', '--limit', '20', '--symmetries', '4']\n"
        "sys.exit(main(argv))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert done.returncode == 0, done.stderr
    import json

    summary = json.loads(done.stdout)
    assert summary["paths"] == 20 and summary["found"] == 20
