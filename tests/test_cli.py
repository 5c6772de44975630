"""``python -m repro``: its stages through ``main``, the authors' sets in evaluate, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from repro.__main__ import main
from repro.data import dataset


@pytest.fixture(scope="module")
def blind_model(tmp_path_factory):
    """A model whose output is below 0.5 everywhere: the walk never leaves the start."""
    import keras

    inputs = keras.Input((None, None, 3))
    layer = keras.layers.Conv2D(
        1, 1, kernel_initializer="zeros", bias_initializer=keras.initializers.Constant(-1)
    )
    path = tmp_path_factory.mktemp("models") / "blind.keras"
    keras.Model(inputs, layer(inputs)).save(path)
    return path


@pytest.fixture(scope="module")
def tiny_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "tiny.npz"
    dataset.save(dataset.build(10, 60, seed=1, workers=1), path)
    return path


def evaluate(capsys, *argv):
    code = main(["evaluate", *argv])
    captured = capsys.readouterr()
    return code, captured


def test_evaluate_scores_the_authors_multi_path_set_with_a_limit(blind_model, capsys):
    from repro.data.authors import AUTHORS_DIR, MULTI_FILE

    code, captured = evaluate(
        capsys, "--model", str(blind_model), "--data", str(AUTHORS_DIR / MULTI_FILE), "--limit", "4"
    )
    assert code == 0
    rows = json.loads(captured.out)
    assert set(rows) == {"1", "2", "3"}
    assert rows["3"]["paths"] == 12 and rows["3"]["found_at_least_1"] == 0.0
    assert rows["1"]["sr"] == 0.0 and rows["1"]["found"] == 0


def test_evaluate_limits_a_split_of_a_dataset_file(tiny_file, blind_model, capsys):
    code, captured = evaluate(
        capsys, "--model", str(blind_model), "--data", str(tiny_file), "--split", "test", "--limit", "3"
    )
    assert code == 0 and json.loads(captured.out)["paths"] == 3
    code, captured = evaluate(
        capsys, "--model", str(blind_model), "--data", str(tiny_file), "--split", "test", "--limit", "50"
    )
    test_maps = len(dataset.load(tiny_file).split("test"))
    assert code == 0 and json.loads(captured.out)["paths"] == test_maps < 50
    assert f"test set holds {test_maps} maps, fewer than --limit 50" in captured.err


@pytest.mark.parametrize(
    "argv, reading",
    [([], "mean"), (["--symmetries", "8"], "best"), (["--symmetries", "8", "--views", "mean"], "mean")],
)
def test_evaluate_reads_the_views_as_asked(tiny_file, blind_model, capsys, monkeypatch, argv, reading):
    from repro.paper import evaluate as scoring

    seen = []
    real = scoring.evaluate_single

    def spy(*args, **kwargs):
        seen.append(kwargs["reading"])
        return real(*args, **kwargs)

    monkeypatch.setattr(scoring, "evaluate_single", spy)
    code, _ = evaluate(capsys, "--model", str(blind_model), "--data", str(tiny_file), "--limit", "2", *argv)
    assert code == 0 and seen == [reading]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--data", "no_such.npz"], "no_such.npz"),
        (["--limit", "0"], "--limit must be at least 1"),
        (["--cleanup", "--join-cleanup"], "not allowed with argument"),
        (["--join-cleanup", "--repredict", "2"], "not with --repredict"),
    ],
)
def test_bad_evaluate_input_is_one_line_and_exit_2(tiny_file, blind_model, capsys, args, message):
    argv = ["--model", str(blind_model), "--data", str(tiny_file), *args]
    code, captured = evaluate(capsys, *argv)
    lines = captured.err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and message in lines[0]


def test_evaluate_with_the_join_cleanup_walks_as_the_planner_does(tiny_file, capsys):
    # The shipped 10x10 model finds paths here, so the clean-up really runs on them.
    from repro.core.metrics import is_optimal
    from repro.core.planner import Planner, PlanOptions
    from repro.core.runtime import LiteRTPredictor

    model = Path(__file__).resolve().parents[1] / "export" / "fcn_10_float32.tflite"
    scores = {}
    for flag in ([], ["--join-cleanup"]):
        code, captured = evaluate(capsys, "--model", str(model), "--data", str(tiny_file), *flag)
        assert code == 0
        scores[bool(flag)] = json.loads(captured.out)
    data = dataset.load(tiny_file)
    planner = Planner(LiteRTPredictor(model), PlanOptions(cleanup="join", mode="single"))
    optimal = 0
    for i in range(len(data)):
        path = planner.plan(data.maps[i], [tuple(data.starts[i, 0])], tuple(data.goals[i])).paths[0]
        optimal += path.found and bool(is_optimal(path.length, data.lengths[i, 0]))
    joined, walked = scores[True], scores[False]
    assert joined["paths"] == walked["paths"] == 60 and joined["found"] == walked["found"]
    assert joined["optimal"] == optimal >= walked["optimal"]


def test_every_sub_command_has_its_handler_beside_its_options():
    import inspect

    from repro.cli import GROUPS, stages

    handlers = stages()
    assert len(handlers) == 13 and all(callable(h) for h in handlers.values())
    for name, handler in handlers.items():  # each handler lives in the module that adds its parser
        module = inspect.getmodule(handler)
        assert module.__name__.rsplit(".", 1)[-1] in GROUPS and f'"{name}"' in inspect.getsource(module.add)


def test_unknown_stage_and_bad_point_exit_2_with_one_line(capsys):
    assert main(["fly"]) == 2
    assert main(["plan", "--map", "m.txt", "--start", "1;2", "--goal", "3,4"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and "expected ROW,COL" in lines[1]


def test_every_stage_help_has_a_description_an_example_and_its_defaults(capsys):
    from repro.cli import stages

    for stage in stages():
        assert main([stage, "--help"]) == 0
        text = capsys.readouterr().out
        assert f"Example: repro {stage}" in text.replace("\n", " "), stage
        assert text.split("\n\n")[1].strip().endswith("."), stage  # the one-line description
    main(["plan", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "from 0 at the top left" in text and "Exit codes: 0" in text and "brightness below half" in text
    main(["data", "--help"])
    assert "(default: 30000)" in " ".join(capsys.readouterr().out.split())


def test_evaluate_scores_a_tflite_file_like_its_keras_model(tiny_file, capsys):
    from tests.conftest import ROOT

    small = dataset.build(10, 12, seed=2, workers=1)
    path = tiny_file.parent / "twelve.npz"
    dataset.save(small, path)
    scores = []
    for model in ("fcn_10.keras", "fcn_10_float32.tflite"):
        code, captured = evaluate(capsys, "--model", str(ROOT / "export" / model), "--data", str(path))
        assert code == 0
        scores.append(json.loads(captured.out))
    assert (
        scores[0]["sr"] == scores[1]["sr"] and scores[0]["op"] == scores[1]["op"] and scores[0]["paths"] == 12
    )


def test_a_model_with_two_output_channels_is_refused(tmp_path, capsys):
    import keras

    inputs = keras.Input((None, None, 3))
    path = tmp_path / "two.keras"
    keras.Model(inputs, keras.layers.Conv2D(2, 1)(inputs)).save(path)
    rooms = str(Path(__file__).parent / "maps" / "rooms.txt")
    code = main(["plan", "--map", rooms, "--start", "0,0", "--goal", "5,4", "--model", str(path)])
    err = capsys.readouterr().err
    assert code == 2 and "is not one (n, m, 1) map" in err


def test_every_stage_answers_a_missing_input_with_one_line_and_exit_2(tmp_path, capsys):
    """README's exit-code table: bad input is 2 and one line, in every stage, before any work."""
    from repro.cli import stages

    missing = str(tmp_path / "missing")
    argv = {
        "data": ["--size", "0", "--out", f"{missing}.npz"],
        "mapstats": [f"{missing}.npz"],
        "fit-released": ["--authors", missing, "--out", str(tmp_path / "fit.json")],
        "authors": ["--paper-data", missing, "--out", str(tmp_path / "authors")],
        "train": ["--data", f"{missing}.npz", "--out", str(tmp_path / "run")],
        "ship": ["--run", missing],
        "export": ["--model", f"{missing}.keras", "--out", str(tmp_path / "out")],
        "evaluate": ["--model", f"{missing}.tflite", "--data", f"{missing}.npz"],
        "paper": ["--models", missing, "--out", str(tmp_path / "results")],
        "runs": ["--run", missing, "--out", str(tmp_path / "results")],
        "plan": ["--map", f"{missing}.txt", "--start", "0,0", "--goal", "1,1"],
        "bench": ["parity", "--models", str(tmp_path), "--micro-maps", "-1"],
        "ros": ["--ros-args", "-p", f"model:={missing}.tflite"],
    }
    assert set(argv) == set(stages())  # a new stage joins this table
    for stage, args in argv.items():
        code = main([stage, *args])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and err[0].startswith("error: "), (stage, err)
    assert not any(tmp_path.iterdir())  # nothing half-written


def test_views_without_several_views_is_refused_not_ignored(tmp_path, capsys):
    from repro.__main__ import main

    (tmp_path / "m.txt").write_text("....\n....\n")
    code = main(
        ["plan", "--map", str(tmp_path / "m.txt"), "--start", "0,0", "--goal", "1,3", "--views", "mean"]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and err == ["error: --views mean reads several views: give --symmetries 4 or 8 with it"]
