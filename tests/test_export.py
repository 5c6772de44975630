"""TFLite export and the LiteRT planner, on a small model."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from repro.data import dataset
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A perturbed untrained FCN, shipped through ``python -m repro ship`` like a finished run."""
    from repro.__main__ import main
    from repro.nn.model import build_model

    run = tmp_path_factory.mktemp("run")
    model = build_model()
    # Perturb the batch-norm statistics so the output is not a constant map.
    rng = np.random.default_rng(0)
    model.set_weights([w + rng.normal(0, 0.05, w.shape).astype(w.dtype) for w in model.get_weights()])
    model.save(run / "fcn_10.keras")
    state = {"run": 0, "epoch": 2, "best_epoch": 1, "stopped_by": "epoch cap", "seconds": 3.0}
    summary = {"size": 10, "model": "fcn_10.keras", "best_run": 0, "best_val_accuracy": 0.5, "best_of": 1}
    summary["runs"] = [{**state, "precision": [[1, "float32"]]}]
    (run / "summary.json").write_text(json.dumps({**summary, "dataset": None, "hardware": "test"}))
    folder = tmp_path_factory.mktemp("export")
    assert main(["ship", "--run", str(run), "--out", str(folder), "--calibration", "50"]) == 0
    manifest = json.loads((folder / "MANIFEST.json").read_text())["models"]["fcn_10"]
    files = sorted(folder / name for name in manifest["files"] if name.endswith(".tflite"))
    return folder, files


@pytest.fixture(scope="module")
def test_maps():
    return dataset.build(10, 40, seed=11, workers=1)


def test_export_writes_every_variant_with_a_sidecar(exported):
    folder, files = exported
    names = sorted(p.name for p in files)
    assert names == [
        "fcn_10_float16.tflite",
        "fcn_10_float32.tflite",
        "fcn_10_float32_resizable.tflite",
        "fcn_10_int8.tflite",
    ]
    for path in files:
        record = json.loads(path.with_suffix(".json").read_text())
        assert record["n"] == 10 and record["channel_order"] == ["obstacles", "start", "goal"]
        assert record["source"] == "fcn_10.keras" and len(record["sha256"]) == 64
        assert not any(op.startswith("Flex") for op in record["ops"])
    int8 = json.loads((folder / "fcn_10_int8.json").read_text())
    assert int8["input"]["dtype"] == "int8" and int8["output"]["dtype"] == "int8"
    assert int8["input"]["scale"] > 0 and int8["input"]["shape"] == [1, 10, 10, 3]


def test_float32_litert_matches_keras_and_gives_the_same_paths(exported, test_maps):
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPlanner
    from repro.nn.model import load_model
    from repro.nn.predict import keras_predictor
    from repro.paper.evaluate import score_paths

    folder, _ = exported
    x = encode_batch(test_maps.maps, test_maps.starts, test_maps.goals)
    keras_out = keras_predictor(load_model(folder / "fcn_10.keras"))(x)
    lite_out = LiteRTPlanner(folder / "fcn_10_float32.tflite").predict_batch(x)
    assert np.abs(keras_out - lite_out).max() < 1e-4
    a, b = score_paths(test_maps, keras_out, 1), score_paths(test_maps, lite_out, 1)
    assert a["paths"] == b["paths"]


def test_int8_output_stays_close_to_float32(exported, test_maps):
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPlanner

    folder, _ = exported
    x = encode_batch(test_maps.maps, test_maps.starts, test_maps.goals)
    f32 = LiteRTPlanner(folder / "fcn_10_float32.tflite").predict_batch(x)
    i8 = LiteRTPlanner(folder / "fcn_10_int8.tflite").predict_batch(x)
    spread = f32.max() - f32.min()
    assert np.abs(f32 - i8).mean() < 0.1 * spread


def test_resizable_variant_runs_other_sizes_and_fixed_one_refuses(exported):
    from repro.core.runtime import LiteRTPlanner

    folder, _ = exported
    grid = np.zeros((14, 17), np.uint8)
    paths, prediction = LiteRTPlanner(folder / "fcn_10_float32_resizable.tflite").plan(
        grid, [(0, 0)], (13, 16)
    )
    assert prediction.shape == (14, 17) and len(paths) == 1
    with pytest.raises(ValueError, match="takes 10x10"):
        LiteRTPlanner(folder / "fcn_10_float32.tflite").plan(grid, [(0, 0)], (13, 16))


def test_not_a_model_is_refused(tmp_path):
    from repro.core.runtime import LiteRTPlanner

    bogus = tmp_path / "bogus.tflite"
    bogus.write_bytes(b"not a flatbuffer at all")
    with pytest.raises(ValueError, match="not a TFLite model"):
        LiteRTPlanner(bogus)


def test_the_device_layer_plans_where_tensorflow_cannot_be_imported(exported):
    folder, _ = exported
    script = f"""
import sys
sys.modules["tensorflow"] = None  # any import of tensorflow or keras now fails
sys.modules["keras"] = None
import importlib, pkgutil
import numpy as np
import repro.core
for module in pkgutil.iter_modules(repro.core.__path__):
    importlib.import_module(f"repro.core.{{module.name}}")  # the whole device layer
from repro.core.runtime import LiteRTPlanner
planner = LiteRTPlanner({str(folder / "fcn_10_int8.tflite")!r})
paths, prediction = planner.plan(np.zeros((10, 10), np.uint8), [(0, 0), (9, 0)], (9, 9))
assert prediction.shape == (10, 10)
assert "tensorflow" not in [m.split(".")[0] for m in sys.modules if sys.modules[m] is not None]
print("ok")
"""
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), done.stderr


def test_map_size_comes_from_flag_then_training_record_then_name(tmp_path):
    from repro.nn.export import model_size

    model = tmp_path / "best.keras"
    model.write_bytes(b"")
    assert model_size(model, 12) == 12
    (tmp_path / "summary.json").write_text(json.dumps({"model": "best.keras", "size": 15}))
    assert model_size(model) == 15
    assert model_size(tmp_path / "fcn_20_released.keras") == 20
    with pytest.raises(ValueError, match="--size"):
        model_size(tmp_path / "mystery.keras")


def test_ship_records_the_run_and_every_file_in_the_manifest(exported):
    from repro.nn.ship import verify

    folder, files = exported
    record = json.loads((folder / "MANIFEST.json").read_text())["models"]["fcn_10"]
    assert (
        record["best_epochs"] == {"0": 1} and record["epochs"] == {"0": 2} and record["wall_seconds"] == 3.0
    )
    assert len(files) == 4 and "fcn_10.keras" in record["files"] and verify(folder) == []


def test_bench_parity_runs_through_the_command_line(exported, capsys):
    from repro.__main__ import main

    folder, _ = exported
    assert main(["bench", "parity", "--models", str(folder), "--samples", "3"]) == 0
    table = capsys.readouterr().out
    assert table.count("| fcn_10 | 10 |") == 3 and "same path as Keras" in table


def test_parity_covers_every_shipped_model_and_skips_one_without_tflite(exported, tmp_path):
    import shutil

    from repro.bench import parity

    folder, _ = exported
    for path in folder.glob("fcn_10*"):
        shutil.copy(path, tmp_path / path.name)
        shutil.copy(path, tmp_path / path.name.replace("fcn_10", "fcn_10_multi"))
    shutil.copy(folder / "fcn_10.keras", tmp_path / "fcn_10_released.keras")  # no TFLite files
    rows = parity(tmp_path, maps=4)
    assert [(r["model"], r["variant"]) for r in rows] == [
        (model, variant) for model in ("fcn_10", "fcn_10_multi") for variant in ("float32", "float16", "int8")
    ]
    for row in rows:
        assert row["n"] == 10
        if row["variant"] == "float32":
            assert row["max_abs_error"] < 1e-4 and row["same_paths"] == 1.0


def test_int8_body_is_integer_and_the_last_block_and_head_stay_float(exported):
    from ai_edge_litert.interpreter import Interpreter

    folder, _ = exported
    interpreter = Interpreter(model_path=str(folder / "fcn_10_int8.tflite"))
    dtypes = {t["index"]: t["dtype"] for t in interpreter.get_tensor_details()}
    ops = [op for op in interpreter._get_ops_details() if op["op_name"] != "DELEGATE"]
    kinds = {(op["op_name"], np.dtype(dtypes[op["outputs"][0]]).name) for op in ops}
    convs = [np.dtype(dtypes[op["outputs"][0]]).name for op in ops if op["op_name"] == "CONV_2D"]
    assert convs == ["int8"] * 19 + ["float32"]  # the last block stays float (export.float_head)
    assert ("LOGISTIC", "float32") in kinds and ("TRANSPOSE_CONV", "float32") in kinds
    assert interpreter.get_input_details()[0]["dtype"] == np.int8
    assert interpreter.get_output_details()[0]["dtype"] == np.int8


def test_reexport_of_a_shipped_model_keeps_the_manifest_true(exported):
    from repro.files import atomic_write_json, sha256_file
    from repro.nn.ship import reexport, verify

    folder, files = exported
    names = ["fcn_10.keras", *(p.name for p in files), *(p.with_suffix(".json").name for p in files)]
    record = {"size": 10, "dataset": None, "files": {name: sha256_file(folder / name) for name in names}}
    record["files"]["fcn_10_int8.tflite"] = "0" * 64  # as if an older exporter had written it
    atomic_write_json(folder / "MANIFEST.json", {"models": {"fcn_10": record}})
    assert verify(folder) == ["fcn_10_int8.tflite"]
    reexport(folder / "fcn_10.keras", folder, calibration=10)
    assert verify(folder) == []
    record["dataset"] = "data/absent_10.npz"  # a fresh clone has no generated datasets
    atomic_write_json(folder / "MANIFEST.json", {"models": {"fcn_10": record}})
    with pytest.raises(ValueError, match="absent_10.npz, which is missing"):
        reexport(folder / "fcn_10.keras", folder, calibration=10)
