"""TFLite export and the LiteRT planner, on a small model."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from repro.data import dataset
from tests.conftest import ROOT, snapshot


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A perturbed untrained FCN, shipped through ``python -m repro ship`` like a finished run."""
    from repro.__main__ import main
    from repro.nn.model import build_model
    from repro.nn.train import set_seed

    run = tmp_path_factory.mktemp("run")
    set_seed(0)  # a seeded model: no near tie can flip a path from one run to the next
    model = build_model()
    # Perturb the batch-norm statistics so the output is not a constant map.
    rng = np.random.default_rng(0)
    model.set_weights([w + rng.normal(0, 0.05, w.shape).astype(w.dtype) for w in model.get_weights()])
    model.save(run / "fcn_10.keras")
    state = {"run": 0, "epoch": 2, "best_epoch": 1, "stopped_by": "epoch cap", "seconds": 3.0}
    state["history"] = [{"epoch": 1}, {"epoch": 2, "cpu": "Some CPU (AVX2)"}]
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
        "fcn_10_int8_resizable.tflite",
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
    from repro.core.runtime import LiteRTPredictor
    from repro.nn.model import load_model
    from repro.nn.predict import keras_predictor
    from repro.paper.evaluate import score_paths

    folder, _ = exported
    x = encode_batch(test_maps.maps, test_maps.starts, test_maps.goals)
    keras_out = keras_predictor(load_model(folder / "fcn_10.keras"))(x)
    lite_out = LiteRTPredictor(folder / "fcn_10_float32.tflite")(x)
    assert np.abs(keras_out - lite_out).max() < 1e-4
    a, b = score_paths(test_maps, keras_out, 1), score_paths(test_maps, lite_out, 1)
    assert a["paths"] == b["paths"]


def test_int8_output_stays_close_to_the_float_walk_score(exported, test_maps):
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPredictor
    from repro.nn.integer import integer_ready
    from repro.nn.model import load_model
    from repro.nn.predict import keras_predictor

    folder, _ = exported
    x = encode_batch(test_maps.maps, test_maps.starts, test_maps.goals)
    score = keras_predictor(integer_ready(load_model(folder / "fcn_10.keras"))[0])(x)
    i8 = LiteRTPredictor(folder / "fcn_10_int8.tflite")(x)
    spread = score.max() - score.min()
    # Measured: a mean error of 2% of the spread (0.031 of 1.61), at most 0.15: twice that is the bound.
    assert spread > 0 and np.abs(score - i8).mean() < 0.04 * spread and np.abs(score - i8).max() < 0.3


def test_resizable_variant_runs_other_sizes_and_fixed_one_refuses_them_in_one_pass(exported):
    from repro.core.planner import Planner, PlanOptions
    from repro.core.runtime import LiteRTPredictor

    folder, _ = exported
    grid = np.zeros((14, 17), np.uint8)
    result = Planner(LiteRTPredictor(folder / "fcn_10_float32_resizable.tflite")).plan(
        grid, [(0, 0)], (13, 16)
    )
    assert result.prediction.shape == (14, 17) and result.mode == "single" and result.passes == 1
    fixed = LiteRTPredictor(folder / "fcn_10_float32.tflite")
    with pytest.raises(ValueError, match="takes maps of at most 10x10 cells"):
        Planner(fixed, PlanOptions(mode="single")).plan(grid, [(0, 0)], (13, 16))
    windowed = Planner(fixed).plan(grid, [(0, 0)], (13, 16))  # auto: through windows of the 10 x 10 it takes
    assert windowed.mode == "windows" and windowed.passes > 1


def test_resizable_variant_predicts_a_batch_in_one_call_like_map_by_map(exported, test_maps):
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPredictor

    folder, _ = exported
    x = encode_batch(test_maps.maps, test_maps.starts, test_maps.goals)
    planner = LiteRTPredictor(folder / "fcn_10_float32_resizable.tflite")
    assert planner.batches and not LiteRTPredictor(folder / "fcn_10_float32.tflite").batches
    together = planner(x, chunk=16)
    assert planner._shape == (16 if len(x) % 16 == 0 else len(x) % 16, 10, 10)  # ran in chunks
    one_by_one = np.stack([planner.infer(sample) for sample in x])
    assert np.abs(together - one_by_one).max() < 1e-5


def test_resizable_int8_takes_views_in_one_batch_within_a_step_of_the_fixed_file(exported, test_maps):
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPredictor
    from repro.core.views import Views
    from repro.nn.export import check_integer_only

    folder, _ = exported
    path = folder / "fcn_10_int8_resizable.tflite"
    check_integer_only(path.read_bytes(), path.name)
    record = json.loads(path.with_suffix(".json").read_text())
    assert record["resizable"] and record["input"]["shape"] == [-1, -1, -1, 3]
    fixed_record = json.loads((folder / "fcn_10_int8.json").read_text())
    assert record["output"]["scale"] == fixed_record["output"]["scale"]  # one calibration for both
    resizable, fixed = LiteRTPredictor(path), LiteRTPredictor(folder / "fcn_10_int8.tflite")
    assert resizable.batches and resizable.map_shape is None and resizable.precision == "int8"
    x = encode_batch(test_maps.maps, test_maps.starts, test_maps.goals)
    together = resizable(x, chunk=8)
    assert np.array_equal(together, np.stack([resizable.infer(sample) for sample in x]))
    # the kernels LiteRT picks for a resizable graph round apart from the fixed one's by a step at most
    step = record["output"]["scale"]
    assert np.abs(together - fixed(x)).max() <= step * 1.001
    calls = []
    counted = Views(resizable, 8)
    original = resizable._run
    resizable._run = lambda batch: calls.append(len(batch)) or original(batch)
    counted(x[:1])
    assert calls == [8]  # eight views, one invocation
    other = encode_batch(np.zeros((1, 7, 9), np.uint8), np.array([[[0, 0]]]), np.array([[6, 8]]))
    assert resizable(other).shape == (1, 7, 9)


def test_bench_int8_compares_each_int8_file_with_float32_view_for_view(exported):
    from repro.bench.int8 import int8_rows, int8_table, within_margin

    folder, _ = exported
    (row,) = int8_rows(folder, maps=6)
    assert row["model"] == "fcn_10" and row["maps"] == 6
    assert all(0 <= row[k] <= 100 for k in ("int8 1 view", "int8 8 chosen", "int8_resizable 8 chosen"))
    assert row["within"] is within_margin(row)
    hand = {"float32 1 view": 95.0, "int8 1 view": 94.85, "float32 8 chosen": 99.0, "int8 8 chosen": 99.0}
    assert within_margin({**hand, "int8_resizable 8 chosen": 98.85})
    assert not within_margin({**hand, "int8_resizable 8 chosen": 98.7})  # the resizable file counts
    assert not within_margin({**hand, "int8 1 view": 94.7, "int8_resizable 8 chosen": 99.0})  # one view too
    assert "| OP % int8 resizable, 8 chosen (one batch) |" in int8_table([row])


def test_bench_int8_scores_the_default_plan_on_the_user_maps_in_both_files(exported):
    from repro.bench.int8 import user_map_rows, user_map_table
    from repro.data import worlds

    rows = user_map_rows(ROOT / "export", maps=2)  # the shipped general model, 2 tasks a family
    assert [r["family"] for r in rows] == list(worlds.FAMILIES)
    for row in rows:
        assert row["model"] == "fcn_20_general" and row["maps"] == 2
        for variant in ("float32", "int8"):
            assert row[variant]["maps"] == 2 and 0 <= row[variant]["SR"] <= 100
    assert "| SR % float32 | SR % int8 |" in user_map_table(rows)
    assert user_map_rows(exported[0]) == []  # no general model shipped there


def test_not_a_model_is_refused(tmp_path):
    from repro.core.runtime import LiteRTPredictor

    bogus = tmp_path / "bogus.tflite"
    bogus.write_bytes(b"not a flatbuffer at all")
    with pytest.raises(ValueError, match="not a TFLite model"):
        LiteRTPredictor(bogus)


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
from repro.core.planner import Planner
from repro.core.runtime import LiteRTPredictor
result = Planner(LiteRTPredictor({str(folder / "fcn_10_int8.tflite")!r})).plan(
    np.zeros((10, 10), np.uint8), [(0, 0), (9, 0)], (9, 9)
)
assert result.prediction.shape == (10, 10) and len(result.paths) == 2
from repro.core.micro import MicroPredictor
micro = MicroPredictor({str(folder / "fcn_10_int8.tflite")!r})  # TFLite Micro, no TensorFlow either
assert micro(np.zeros((1, 10, 10, 3), np.float32)).shape == (1, 10, 10)
assert Planner(micro).plan(np.zeros((10, 10), np.uint8), [(0, 0)], (9, 9)).paths[0].start == (0, 0)
assert "tensorflow" not in [m.split(".")[0] for m in sys.modules if sys.modules[m] is not None]
print("ok")
"""
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), done.stderr


def test_ship_records_the_run_and_every_file_in_the_manifest(exported):
    from repro.nn.ship import verify

    folder, files = exported
    record = json.loads((folder / "MANIFEST.json").read_text())["models"]["fcn_10"]
    assert (
        record["best_epochs"] == {"0": 1} and record["epochs"] == {"0": 2} and record["wall_seconds"] == 3.0
    )
    assert record["trained_on"] == {"0": [[1, None], [2, "Some CPU (AVX2)"]]}
    assert len(files) == 5 and "fcn_10.keras" in record["files"] and verify(folder) == []


def test_bench_parity_runs_through_the_command_line(exported, capsys, tmp_path):
    from repro.__main__ import main

    folder, _ = exported
    argv = ["bench", "parity", "--models", str(folder), "--samples", "3", "--micro-maps", "2"]
    assert main([*argv, "--out", str(tmp_path / "parity.md")]) == 0
    table = capsys.readouterr().out
    assert (tmp_path / "parity.md").read_text().startswith("# repro bench parity\n")
    assert table.strip() in (tmp_path / "parity.md").read_text()
    from repro.core.openvino_runtime import measurable_precisions

    assert (  # Keras, LiteRT's three files, and OpenVINO's precisions where installed
        table.count("| fcn_10 | test (3) |") == 4 + len(measurable_precisions())
        and "| fcn_10 | test (first 2) | TFLite Micro int8 |" in table
    )
    assert "RAM (tensor arena bytes)" in table
    assert main(["bench", "parity", "--models", str(folder), "--micro-maps", "-1"]) == 2


def test_parity_covers_every_shipped_model_and_skips_one_without_tflite(exported, tmp_path):
    import shutil

    from repro.bench.parity import parity

    folder, _ = exported
    for path in folder.glob("fcn_10*"):
        shutil.copy(path, tmp_path / path.name)
        shutil.copy(path, tmp_path / path.name.replace("fcn_10", "fcn_10_multi"))
    shutil.copy(folder / "fcn_10.keras", tmp_path / "fcn_10_released.keras")  # no TFLite files
    rows = parity(tmp_path, maps=4, micro_maps=3)
    from repro.core.openvino_runtime import measurable_precisions

    runtimes = ["Keras", "LiteRT float32", "LiteRT float16", "LiteRT int8"]
    runtimes += [f"OpenVINO {p}" for p in measurable_precisions()] + ["TFLite Micro int8"]
    assert [(r["model"], r["runtime"]) for r in rows] == [
        (model, runtime) for model in ("fcn_10", "fcn_10_multi") for runtime in runtimes
    ]
    for row in rows:
        assert row["n"] == 10
        if row["runtime"] == "LiteRT float32":
            assert row["max_abs_error"] < 1e-4 and row["same_paths"] == 1.0
        if row["runtime"] == "LiteRT int8":
            # walk-score units on [0, 6]; measured 0.14 on these maps, twice that is the bound
            assert "target_met" in row and row["max_abs_error"] < 0.3
        if row["runtime"] == "OpenVINO f32":
            assert row["max_abs_error"] < 1e-4 and row["same_paths"] == 1.0 and "target_met" in row
        if row["runtime"] == "TFLite Micro int8":
            # TFLM's reference kernels are LiteRT's built-in ones: the same int8 outputs.
            assert row["steps_vs_builtin"] == 0 and row["arena_bytes"] > 10 * 10 * 64
            assert row["flash_bytes"] == (folder / "fcn_10_int8.tflite").stat().st_size


def test_int8_is_fully_integer_and_the_check_refuses_a_float_model(exported):
    from ai_edge_litert.interpreter import Interpreter

    from repro.nn.export import check_integer_only

    folder, _ = exported
    content = (folder / "fcn_10_int8.tflite").read_bytes()
    interpreter = Interpreter(model_content=content)
    dtypes = {t["index"]: np.dtype(t["dtype"]).name for t in interpreter.get_tensor_details()}
    ops = interpreter._get_ops_details()
    assert [op["op_name"] for op in ops].count("CONV_2D") == 20
    assert {dtypes[op["outputs"][0]] for op in ops} == {"int8"}
    assert not {"LOGISTIC", "QUANTIZE", "DEQUANTIZE"} & {op["op_name"] for op in ops}
    check_integer_only(content, "int8")
    with pytest.raises(RuntimeError, match="not fully integer"):
        check_integer_only((folder / "fcn_10_float32.tflite").read_bytes(), "float32")
    record = json.loads((folder / "fcn_10_int8.json").read_text())
    assert record["output_meaning"].startswith("walk score") and record["calibration"]["maps"] == 50


@pytest.mark.slow  # two full exports with int8 calibration: 40-90 s on 2 cores
def test_reexport_of_a_shipped_model_keeps_the_manifest_true(exported, tmp_path):
    from repro.files import atomic_write_json, sha256_file
    from repro.nn.ship import reexport, verify

    shipped, files = exported
    folder = tmp_path / "export"  # a copy: the module's other tests read the shipped folder as made
    shutil.copytree(shipped, folder)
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


@pytest.mark.slow  # two full exports with int8 calibration: 40-90 s on 2 cores
def test_reexport_reproduces_int8_byte_for_byte_or_refuses_other_calibration_maps(exported, tmp_path):
    from repro.files import atomic_write_json, read_json, sha256_file
    from repro.nn.ship import reexport

    folder, _ = exported
    work = tmp_path / "export"
    shutil.copytree(folder, work)
    data = tmp_path / "single_10.npz"
    dataset.save(dataset.build(10, 40, seed=3, workers=1), data)
    manifest = read_json(work / "MANIFEST.json", "manifest")
    manifest["models"]["fcn_10"]["calibration"] = {"dataset": None}
    atomic_write_json(work / "MANIFEST.json", manifest)
    # calibrate anew, recorded: all of the train split, which is shorter than the 100 maps asked for
    reexport(work / "fcn_10.keras", work, data=data, calibration=100)
    record = read_json(work / "MANIFEST.json", "manifest")["models"]["fcn_10"]
    used = len(dataset.load(data).split("train"))
    assert used < 100
    assert record["calibration"] == {"dataset": str(data), "dataset_sha256": sha256_file(data), "maps": used}
    first = sha256_file(work / "fcn_10_int8.tflite")
    reexport(work / "fcn_10.keras", work, calibration=100)  # the recorded dataset again
    assert sha256_file(work / "fcn_10_int8.tflite") == first == record["files"]["fcn_10_int8.tflite"]
    dataset.save(dataset.build(10, 40, seed=4, workers=1), data)  # same name, other maps
    with pytest.raises(ValueError, match="is not the dataset fcn_10.keras was calibrated on"):
        reexport(work / "fcn_10.keras", work, calibration=20)
    assert sha256_file(work / "fcn_10_int8.tflite") == first


def test_fcn_flops_counts_twenty_convolutions_and_the_head():
    from repro.bench.latency import fcn_flops

    # 2 x 10 x 10 cells x 9 taps x (3x64 + 19 x 64x64 + 64x1) multiply-adds, by hand
    assert fcn_flops(10) == 2 * 100 * 9 * (192 + 19 * 4096 + 64) == 140_544_000


def test_latency_row_times_the_shipped_files_with_every_measure(exported):
    import math

    from repro.bench.latency import fcn_flops, latency_row, latency_table

    folder, _ = exported
    row = latency_row(10, 4, folder, peak={"float32": 1000.0, "int8": 1000.0})
    assert row["model"] == "shipped" and row["n"] == 10
    for key in (
        "LiteRT int8 invoke, 1 thread",
        "Planner.plan LiteRT int8, 1 thread",
        "pure-Python A*, whole astar() call",
        "compiled grid A* (tcod), whole call",
        "3 starts: one Planner.plan, LiteRT int8",
        "LiteRT float32 resizable, batch 64, 2 threads (maps/s)",
    ):
        assert isinstance(row[key], float) and math.isfinite(row[key]), key
    # The derived figures follow from the measured ones and the files themselves.
    achieved = fcn_flops(10) / (row["LiteRT int8 invoke, 1 thread"] / 1000) / 1e9
    assert row["LiteRT int8: share of LiteRT's matrix product (1 thread), %"] == pytest.approx(
        100 * achieved / 1000.0
    )
    from repro.core.cpu import read_cpu

    peak = read_cpu().peak_gops()["int8"]
    assert row["LiteRT int8: share of the core's peak (1 thread), %"] == pytest.approx(100 * achieved / peak)
    from repro.api import choose_runtime

    # the auto row names the runtime the rule picks on the CPU it reads (OpenVINO bf16 where it has
    # bfloat16 units); tests/test_openvino.py checks the rule itself on both kinds of CPU
    chosen = choose_runtime("auto", folder / "fcn_10_float32.tflite")
    auto = [key for key in row if key.startswith("Planner.plan --runtime auto")]
    assert len(auto) == 2 and auto[1].startswith(f"Planner.plan --runtime auto ({chosen} ")
    assert auto[1].endswith("), float32 file, 1 thread")
    # by name, as a user plans: the int8 file on a VNNI CPU, else the float32 one under auto's
    # runtime (the suite's CPU, tests/conftest.py, has no VNNI); the label names the variant, so
    # that each size's row has the same measures (one table)
    from repro.api import int8_planning

    picked = (
        "litert int8, int8 file"
        if int8_planning()
        else f"{auto[1].split('(')[1].split(')')[0]}, float32 file"
    )
    assert auto[0] == f"Planner.plan --runtime auto, by name ({picked}), 1 thread"
    for key in ("Planner.plan 8 views chosen, LiteRT int8 resizable (one batch), 1 thread", *auto):
        assert math.isfinite(row[key]), key
    from repro.core.openvino_runtime import cpu_has_bf16

    best = "bf16" if cpu_has_bf16() else "f32"  # the 8 views run at the fastest native precision
    for key in (
        "OpenVINO f32 infer, 2 threads",
        *(["OpenVINO bf16 infer, 2 threads"] if cpu_has_bf16() else []),
        f"Planner.plan 8 views chosen, OpenVINO {best} resizable, 1 thread",
    ):
        assert math.isfinite(row[key]), key
    assert row["multiply-adds per forward pass (millions)"] == fcn_flops(10) / 2e6 == 70.272
    assert row["file size int8, MB"] == (folder / "fcn_10_int8.tflite").stat().st_size / 1e6
    assert "| LiteRT float32 invoke, 1 thread |" in latency_table([row], {"float32": 1.0, "int8": 1.0})


@pytest.mark.parametrize("out", ["file.txt", "file.txt/sub"])
def test_export_refuses_an_output_folder_on_a_file_before_any_work(
    exported, tmp_path, capsys, monkeypatch, out
):
    from repro.__main__ import main
    from repro.nn import export

    folder, _ = exported
    (tmp_path / "file.txt").write_text("keep me")
    monkeypatch.setattr(export, "load_model", lambda path: pytest.fail("work started"))
    assert main(["export", "--model", str(folder / "fcn_10.keras"), "--out", str(tmp_path / out)]) == 2
    assert "is a file" in capsys.readouterr().err and (tmp_path / "file.txt").read_text() == "keep me"


@pytest.mark.parametrize("flags", [["--missing"], ["--all", "--missing", "--check"]])
def test_export_missing_is_refused_without_all_or_with_check(exported, capsys, flags):
    from repro.__main__ import main

    folder, _ = exported
    model = ["--model", str(folder / "fcn_10.keras")] if "--all" not in flags else []
    assert main(["export", *model, *flags, "--out", str(folder)]) == 2
    assert "--missing adds what the shipped models lack" in capsys.readouterr().err


@pytest.mark.slow  # a full export with int8 calibration: 40-90 s on 2 cores
def test_export_missing_adds_a_new_variant_and_keeps_every_shipped_files_bytes(exported, tmp_path):
    from repro.files import atomic_write_json, read_json, sha256_file
    from repro.nn.ship import reexport_all, verify

    folder = tmp_path / "export"
    shutil.copytree(exported[0], folder)
    manifest = read_json(folder / "MANIFEST.json", "manifest")
    files = manifest["models"]["fcn_10"]["files"]
    for name in ("fcn_10_int8_resizable.tflite", "fcn_10_int8_resizable.json"):
        (folder / name).unlink()
        del files[name]
    atomic_write_json(folder / "MANIFEST.json", manifest)
    before = {name: sha256_file(folder / name) for name in files}
    # 10 calibration maps, not the 50 shipped: an int8 file rewritten would change its bytes
    written = reexport_all(folder, calibration=10, missing=True)
    assert [p.name for p in written] == ["fcn_10_int8_resizable.tflite"]
    assert {name: sha256_file(folder / name) for name in before} == before and verify(folder) == []
    record = read_json(folder / "MANIFEST.json", "manifest")["models"]["fcn_10"]
    assert "fcn_10_int8_resizable.json" in record["files"]


@pytest.mark.slow  # a full export with int8 calibration: 40-90 s on 2 cores
def test_export_check_finds_a_fresh_export_within_tolerance_and_touches_nothing(exported):
    from repro.nn.ship import check_exports

    folder, _ = exported
    before = snapshot(folder)
    rows = check_exports(folder, maps=20, calibration=50)
    assert {r["file"] for r in rows} >= {"fcn_10_int8.tflite", "fcn_10_float32_resizable.tflite"}
    assert all(r["within"] for r in rows) and snapshot(folder) == before


def test_a_best_of_more_whose_best_is_the_shipped_network_keeps_its_files(exported, tmp_path, capsys):
    from repro.nn.model import build_model
    from repro.nn.ship import same_weights, ship, verify_record

    shipped, _ = exported
    folder = tmp_path / "export"
    shutil.copytree(shipped, folder)
    before = snapshot(folder)
    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(folder / "fcn_10.keras", run / "fcn_10.keras")  # run 0, adopted: the same network
    runs = [
        {"run": r, "epoch": 9 + r, "best_epoch": 5 + r, "stopped_by": "early stopping", "seconds": 60.0}
        for r in range(5)
    ]
    for state in runs:
        state.update(precision=[[1, "float32"]], history=[{"epoch": 1, "cpu": "Some CPU (AVX2)"}])
    summary = {"size": 10, "model": "fcn_10.keras", "best_run": 0, "best_val_accuracy": 0.5, "best_of": 5}
    summary.update(runs=runs, dataset=None, hardware="test")
    (run / "summary.json").write_text(json.dumps(summary))
    old = json.loads((folder / "MANIFEST.json").read_text())["models"]["fcn_10"]

    record = ship(run, folder, name="fcn_10")
    assert "its files are kept" in capsys.readouterr().out
    after = snapshot(folder)
    assert {k: v for k, v in after.items() if k != "MANIFEST.json"} == {
        k: v for k, v in before.items() if k != "MANIFEST.json"
    }
    assert record["best_of_runs"] == 5 and record["epochs"] == {str(r): 9 + r for r in range(5)}
    assert record["files"] == old["files"] and record["exported_on"] == old["exported_on"]
    assert verify_record(folder, record) == []
    # another network, or a shipped file that no longer matches its sha256, is exported anew
    other = tmp_path / "other.keras"
    build_model().save(other)
    shipped_model = folder / "fcn_10.keras"
    assert not same_weights(other, shipped_model) and same_weights(run / "fcn_10.keras", shipped_model)
    (folder / "fcn_10_int8.json").write_text("{}")
    assert verify_record(folder, record) == ["fcn_10_int8.json"]
