"""3D export, LiteRT parity and planning (issue 56): the API, the CLI and 3D map files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from repro.core.astar import astar
from repro.core.grid import path_length, validate_path
from repro.data.maps3d import column_map
from repro.files import InputError
from tests.plan_cli import run

N = 6


@pytest.fixture(scope="module")
def exported3d(tmp_path_factory):
    """A small 3D network with perturbed weights, saved as fcn3d_6.keras and exported."""
    from repro.config import PaperConfig
    from repro.nn.export import export_model
    from repro.nn.model import build_model
    from repro.nn.train import set_seed

    folder = tmp_path_factory.mktemp("export3d")
    set_seed(0)  # the same network every run: its output's rounding in LiteRT is then the same too
    model = build_model(PaperConfig(conv_layers=3, filters=8), network="fcn3d")
    rng = np.random.default_rng(0)
    model.set_weights([w + rng.normal(0, 0.3, w.shape).astype(w.dtype) for w in model.get_weights()])
    model.save(folder / f"fcn3d_{N}.keras")
    files = export_model(folder / f"fcn3d_{N}.keras", folder)
    return folder, files


def maps(count, size=N, seed=1):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        grid = column_map(size, rng)
        free = [tuple(int(v) for v in c) for c in np.argwhere(grid == 0)]
        if len(free) > 2 and astar(grid, free[0], free[-1], tie_break="authors"):
            out.append((grid, free[0], free[-1]))
    return out


def test_a_3d_model_exports_float32_float16_and_resizable_files_of_builtin_3d_ops(exported3d):
    folder, files = exported3d
    assert sorted(p.name for p in files) == [
        f"fcn3d_{N}_float16.tflite",
        f"fcn3d_{N}_float32.tflite",
        f"fcn3d_{N}_float32_resizable.tflite",
    ]
    record = json.loads((folder / f"fcn3d_{N}_float32.json").read_text())
    assert "CONV_3D" in record["ops"] and record["dims"] == 3
    assert record["input"]["shape"] == [1, N, N, N, 3]
    assert not (folder / f"fcn3d_{N}_int8.tflite").exists()  # CONV_3D has no int8 kernel


def test_litert_plans_3d_maps_as_keras_does(exported3d):
    from repro.api import open_predictor
    from repro.core.planner import Planner

    folder, _ = exported3d
    keras_planner = Planner(open_predictor(folder / f"fcn3d_{N}.keras"))
    for name in ("float32", "float32_resizable"):
        lite = Planner(open_predictor(folder / f"fcn3d_{N}_{name}.tflite"))
        same = 0
        for grid, start, goal in maps(12):
            ours, theirs = lite.plan(grid, [start], goal), keras_planner.plan(grid, [start], goal)
            assert np.abs(ours.prediction - theirs.prediction).max() < 1e-4
            same += ours.paths[0].path == theirs.paths[0].path
        # an untrained network's output is full of near ties, where rounding may pick another
        # step: make parity counts the shipped model's same paths; here most must agree
        assert same >= 8, same


def test_the_resizable_3d_file_plans_a_larger_map_and_the_fixed_one_refuses_it(exported3d):
    from repro.api import open_predictor
    from repro.core.planner import Planner

    folder, _ = exported3d
    grid, start, goal = maps(1, size=N + 2)[0]
    result = Planner(open_predictor(folder / f"fcn3d_{N}_float32_resizable.tflite")).plan(grid, [start], goal)
    assert result.prediction.shape == grid.shape
    with pytest.raises(InputError, match="resizable"):
        Planner(open_predictor(folder / f"fcn3d_{N}_float32.tflite")).plan(grid, [start], goal)


def test_plan_takes_a_3d_grid_and_several_starts_and_falls_back_to_3d_astar(exported3d):
    from repro.api import plan

    folder, _ = exported3d
    grid = np.zeros((N, N, N), np.uint8)
    grid[:3, 2, :] = 1  # a wall three cells high across the rows
    starts, goal = [(0, 0, 0), (0, 0, 5)], (0, 5, 3)
    result = plan(
        grid, starts, goal, model=folder / f"fcn3d_{N}_float32.tflite", compare=True, fallback="astar"
    )
    assert [p.start for p in result.paths] == starts
    for p in result.paths:
        assert validate_path(grid, p.path, p.start, goal)
        assert p.astar_length == pytest.approx(path_length(astar(grid, p.start, goal, tie_break="authors")))
        assert p.length >= p.astar_length - 1e-9
    assert all(len(cell) == 3 for cell in result.to_json()["paths"][0]["path"])


def test_3d_options_without_a_meaning_are_refused(exported3d):
    from repro.api import plan

    folder, _ = exported3d
    grid = np.zeros((N, N, N), np.uint8)
    model = folder / f"fcn3d_{N}_float32.tflite"
    with pytest.raises(InputError, match="windows"):
        plan(grid, [(0, 0, 0)], (5, 5, 5), model=model, mode="windows")
    with pytest.raises(InputError, match="triple"):
        plan(grid, [(0, 0)], (5, 5, 5), model=model)
    with pytest.raises(InputError, match="window 5 does not apply to a 3D map"):  # issue 66: not ignored
        plan(grid, [(0, 0, 0)], (5, 5, 5), model=model, window=5)


def test_a_2d_map_file_with_3d_points_is_one_line(tmp_path):
    from repro.data.mapio import read_map

    (tmp_path / "m.yaml").write_text("image: m.png\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n")
    with pytest.raises(InputError, match=r"is a 2-D map \(.yaml\); Z,ROW,COL points need a 3-D one"):
        read_map(tmp_path / "m.yaml", dims=3)  # not "unknown character 'i'" of a text grid


LAYERS = """\
. . .
. . .
. . .

# # #
# . #
# # #

. . .
. . .
. . .
"""


def test_the_cli_plans_a_text_map_of_layers_with_3d_points(exported3d, tmp_path, capsys):
    from repro.data.mapio import read_map

    folder, _ = exported3d
    (tmp_path / "cube.txt").write_text(LAYERS)
    grid = read_map(tmp_path / "cube.txt", dims=3)
    assert grid.shape == (3, 3, 3) and grid[1].sum() == 8 and grid[1, 1, 1] == 0
    model = str(folder / f"fcn3d_{N}_float32_resizable.tflite")
    argv = ["--map", str(tmp_path / "cube.txt"), "--start", "0,0,0", "--goal", "2,2,2", "--model", model]
    code, out, _ = run(capsys, *argv, "--fallback", "astar", "--json")
    record = json.loads(out)
    path = record["paths"][0]["path"]
    assert code == 0 and path[0] == [0, 0, 0] and path[-1] == [2, 2, 2]
    assert [1, 1, 1] in path  # the one hole in the middle layer
    code, out, _ = run(capsys, *argv, "--fallback", "astar", "--png", str(tmp_path / "cube.png"))
    assert code == 0 and "z = 0 (the floor)" in out and (tmp_path / "cube.png").stat().st_size > 1000
    # issue 65: several goals and the corner rule in 3D through the CLI, drawn and pictured
    two = [*argv, "--goal", "0,2,2", "--fallback", "astar", "--corner-rule", "none"]
    code, out, _ = run(capsys, *two, "--png", str(tmp_path / "two.png"))
    assert code == 0 and out.count("G") == 2 and (tmp_path / "two.png").stat().st_size > 1000
    code, out, _ = run(capsys, *two, "--json")
    assert sorted(p["goal"] for p in json.loads(out)["paths"]) == [[0, 2, 2], [2, 2, 2]]


def test_the_cli_refuses_mixed_points_and_a_3d_map_with_2d_points(exported3d, tmp_path, capsys):
    np.save(tmp_path / "cube.npy", np.zeros((3, 3, 3), np.uint8))
    code, _, err = run(capsys, "--map", str(tmp_path / "cube.npy"), "--start", "0,0,0", "--goal", "2,2")
    assert code == 2 and "Z,ROW,COL" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, "--map", str(tmp_path / "cube.npy"), "--start", "0,0", "--goal", "2,2")
    assert code == 2 and "3-D map" in err
    (tmp_path / "ragged.txt").write_text(". .\n. .\n\n. . .\n")
    code, _, err = run(capsys, "--map", str(tmp_path / "ragged.txt"), "--start", "0,0,0", "--goal", "1,0,0")
    assert code == 2 and "layers differ" in err


def test_make_parity_rows_a_shipped_3d_model_against_keras(exported3d):
    from repro.bench.parity import parity_3d, parity_table

    folder, _ = exported3d
    rows = parity_3d(folder, maps=6)
    assert [r["runtime"] for r in rows] == [
        "Keras",
        "LiteRT float32",
        "LiteRT float16",
        "LiteRT float32_resizable",
    ]
    float32 = rows[1]
    assert float32["max_abs_error"] < 1e-4 and rows[0]["model"] == f"fcn3d_{N}"
    assert f"| fcn3d_{N} | test (6) | LiteRT float16 |" in parity_table(rows)


def test_evaluate_scores_a_3d_model_on_a_3d_set_with_its_views_and_refuses_a_2d_model_in_one_line(
    exported3d, tmp_path, capsys
):
    from repro.__main__ import main
    from repro.data import dataset

    folder, _ = exported3d
    data = tmp_path / "single3d_6.npz"
    dataset.save(dataset.build(N, 12, seed=5, workers=1, dims=3), data)
    model = str(folder / f"fcn3d_{N}.keras")
    assert main(["evaluate", "--model", model, "--data", str(data)]) == 0
    scored = json.loads(capsys.readouterr().out)
    assert scored["timed_maps"] == 12 and 0.0 <= scored["sr"] <= 100.0 and "within_10" in scored
    assert main(["evaluate", "--model", model, "--data", str(data), "--symmetries", "4"]) == 0
    chosen = json.loads(capsys.readouterr().out)["views"]
    assert chosen["paths"] == 12 and chosen["symmetries"] == 4 and chosen["reading"] == "best"
    assert chosen["sr"] >= scored["sr"]  # view 0 is a candidate
    assert scored["cleanup"] == "none"
    assert main(["evaluate", "--model", model, "--data", str(data), "--cleanup"]) == 0
    assert json.loads(capsys.readouterr().out)["cleanup"] == "path"  # the walk's clean-up, not ignored
    assert main(["evaluate", "--model", model, "--data", str(data), "--repredict", "2"]) == 2
    assert "--repredict does not apply to evaluating a 3D set" in capsys.readouterr().err
    two_d = tmp_path / "fcn_6.keras"
    from repro.config import PaperConfig
    from repro.nn.model import build_model

    build_model(PaperConfig(conv_layers=2, filters=4)).save(two_d)
    assert main(["evaluate", "--model", str(two_d), "--data", str(data)]) == 2
    err = capsys.readouterr().err
    assert "does not take this set's 3D maps" in err and len(err.strip().splitlines()) == 1
