"""How fast is one-shot planning on this CPU? (``make bench``; the run-time study of section 3.)

Per map size, on the shipped files in ``export/`` (an untrained model exported on the spot where
none is shipped, and the table says so), medians over ``repeats`` test maps, the LiteRT backends
timed side by side in one interleaved loop:

- the raw ``invoke`` of each TFLite variant, 1 and 2 threads, and of the float32 integer-ready
  copy (the exact batch-norm folding alone); Keras ``predict`` and a traced call;
- the whole ``Planner.plan`` on LiteRT (encoding, inference, walk, validation), float32 and int8;
- pure-Python A*: the search alone (section 2.5's measure) and the whole ``astar()`` call; a
  compiled grid A* (``tcod.path``, C) a user could pick instead;
- one prediction for 3 starts against 3 ``astar()`` calls;
- batch throughput (maps/s);
- the whole plan with ``--runtime auto`` as a user gets it (the shipped model by name: its int8
  file where ``repro.api.int8_planning`` says so) and with the float32 file under auto;
- OpenVINO (where installed; not in the paper): each precision the CPU runs natively, 1 and 2
  threads, the whole plan on OpenVINO, 1 view against 8 views averaged and 8 chosen (view 0
  alone first, the other seven as one batch where still needed; int8: a pass a view, or the
  resizable file's one batch), batch throughput;
- the share of two peaks that each forward pass reaches (1 thread): LiteRT's own speed on one
  large matrix product, and the core's hardware peak from its units and clock
  (``repro.core.cpu``).

A benchmark: it prints figures and asserts nothing.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import keras
import numpy as np
import tensorflow as tf
from ai_edge_litert.interpreter import Interpreter
from tqdm import tqdm

from repro.config import PAPER
from repro.core.astar import astar, astar_search
from repro.core.cpu import FMA_UNITS, read_cpu
from repro.core.grid import encode_batch
from repro.core.planner import Planner, PlanOptions
from repro.core.runtime import LiteRTPredictor, quantize, silenced
from repro.data import dataset
from repro.nn.export import convert, export_model
from repro.nn.integer import integer_ready
from repro.nn.model import build_model, load_model
from repro.nn.predict import keras_predictor
from repro.paper.tables import markdown_table
from repro.registry import TFLITE_FILES, find, model_name

PROBE = (256, 1024, 1024)  # rows, depth, columns of the peak probe's matrix product


def fcn_flops(n: int, config=PAPER) -> float:
    """Multiply-adds x 2 of one n x n forward pass: 20 convolutions and the head, 3x3 each."""
    k = config.kernel_size**2
    f = config.filters
    return 2.0 * n * n * k * (3 * f + (config.conv_layers - 1) * f * f + f)


def _invoke_timer(planner: LiteRTPredictor, x: np.ndarray):
    """A function timing one raw invoke on map i (input set before the clock starts)."""

    def run(i: int) -> float:
        sample = x[i % len(x)][None]
        planner._prepare(sample.shape[1:3])
        scale, zero = planner.input["quantization"]
        if planner.input["dtype"] != np.float32:
            sample = quantize(sample, scale, zero, planner.input["dtype"])
        planner.interpreter.set_tensor(planner.input["index"], sample.astype(planner.input["dtype"]))
        clock = time.perf_counter()
        planner.interpreter.invoke()
        return time.perf_counter() - clock

    return run


def _call_timer(function):
    def run(i: int) -> float:
        clock = time.perf_counter()
        function(i)
        return time.perf_counter() - clock

    return run


def interleaved(timers: dict, repeats: int, warmup: int = 10) -> dict:
    """Median milliseconds of each timer, run in turn on the same maps, after a warm-up."""
    times = {name: [] for name in timers}
    for i in range(-warmup, repeats):
        for name, timer in timers.items():
            seconds = timer(i % repeats)
            if i >= 0:
                times[name].append(seconds)
    return {name: 1000 * statistics.median(values) for name, values in times.items()}


def peak_gflops() -> dict:
    """LiteRT's 1-thread speed on a float32 and a fully integer int8 matrix product (GFLOP/s)."""
    rows, depth, columns = PROBE
    inputs = keras.Input(shape=(depth,), batch_size=rows)
    model = keras.Model(inputs, keras.layers.Dense(columns, use_bias=False)(inputs))
    rng = np.random.default_rng(0)
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        signature = [tf.TensorSpec([rows, depth], tf.float32)]
        model.export(tmp, format="tf_saved_model", input_signature=signature, verbose=False)
        for variant in ("float32", "int8"):
            converter = tf.lite.TFLiteConverter.from_saved_model(tmp)
            if variant == "int8":
                converter.optimizations = [tf.lite.Optimize.DEFAULT]
                sample = rng.normal(size=(rows, depth)).astype(np.float32)
                converter.representative_dataset = lambda s=sample: iter([[s]])
                converter.target_spec.supported_ops = [tf.lite.OpsSet.TFLITE_BUILTINS_INT8]
                converter.inference_input_type = converter.inference_output_type = tf.int8
            interpreter = Interpreter(model_content=converter.convert(), num_threads=1)
            with silenced(2):
                interpreter.allocate_tensors()
            detail = interpreter.get_input_details()[0]
            if tuple(detail["shape"]) != (rows, depth):
                raise RuntimeError(f"the peak probe's input is {detail['shape']}, not {(rows, depth)}")
            values = rng.normal(size=(rows, depth)) * (30 if variant == "int8" else 1)
            interpreter.set_tensor(detail["index"], values.astype(detail["dtype"]))
            invoke = interpreter.invoke
            ms = interleaved({"probe": _call_timer(lambda i, run=invoke: run())}, 30, warmup=3)["probe"]
            out[variant] = 2.0 * rows * depth * columns / (ms / 1000) / 1e9
    return out


def _files(n: int, models_dir: Path, tmp: str) -> tuple[str, Path, dict]:
    model = find(models_dir, n)
    if model is not None and model.has_tflite():
        return "shipped", model.keras, {v: model.tflite(v) for v in TFLITE_FILES}
    model_path = Path(tmp) / f"{model_name(n)}.keras"
    build_model().save(model_path)
    files = export_model(model_path, tmp, size=n, calibration=50)
    return "untrained", model_path, {p.stem.split("_", 2)[-1]: p for p in files}


def latency_row(n: int, repeats: int, models_dir: Path, peak: dict) -> dict:
    """Every measure of the module docstring for n x n maps."""
    data = dataset.build(n, repeats, seed=123)
    multi = dataset.build(n, repeats, seed=123, multi=True)  # 3 fixed starts, as section 3's test
    single = encode_batch(data.maps, data.starts, data.goals)
    pairs = [(data.maps[i], tuple(data.starts[i, 0]), tuple(data.goals[i])) for i in range(repeats)]
    with tempfile.TemporaryDirectory() as tmp:
        source, model_path, files = _files(n, models_dir, tmp)
        model = load_model(model_path)
        direct = keras_predictor(model)
        files["float32 folded"] = _folded_float(model, n, tmp)  # the exact rewrites alone, measured
        lite = {
            (v, t): LiteRTPredictor(files[v], num_threads=t)
            for v in ("float32", "float32 folded", "float16", "int8")
            for t in (1, 2)
        }
        timers = {
            f"LiteRT {v} invoke, {t} thread{'s' * (t > 1)}": _invoke_timer(p, single)
            for (v, t), p in lite.items()
        }
        for v in ("float32", "int8"):
            planner = Planner(lite[(v, 1)])
            timers[f"Planner.plan LiteRT {v}, 1 thread"] = _call_timer(
                lambda i, p=planner: p.plan(pairs[i][0], [pairs[i][1]], pairs[i][2])
            )
        # auto's two rows side by side, next to the other LiteRT plans: a row timed right after
        # OpenVINO's two threads ran measured 0.1-0.2 ms slower (its pool still held the cores)
        for name, planner in _auto_planners(files, n).items():
            timers[name] = _call_timer(lambda i, p=planner: p.plan(pairs[i][0], [pairs[i][1]], pairs[i][2]))
        timers["pure-Python A*, search only"] = lambda i: astar_search(*pairs[i]).search_seconds
        timers["pure-Python A*, whole astar() call"] = _call_timer(lambda i: astar(*pairs[i]))
        timers["compiled grid A* (tcod), whole call"] = _call_timer(lambda i: _tcod(*pairs[i]))
        planner = Planner(lite[("int8", 1)])
        starts = [[tuple(s) for s in multi.starts[i]] for i in range(repeats)]
        timers["3 starts: one Planner.plan, LiteRT int8"] = _call_timer(
            lambda i: planner.plan(multi.maps[i], starts[i], tuple(multi.goals[i]))
        )
        timers["3 starts: three astar() calls"] = _call_timer(
            lambda i: [astar(multi.maps[i], s, tuple(multi.goals[i])) for s in starts[i]]
        )
        timers.update(_openvino_timers(files, single, pairs))
        timers["Keras traced call, 1 map"] = _call_timer(lambda i: direct(single[i][None]))
        row = {"n": n, "model": source, **interleaved(timers, repeats)}
        row["Keras model.predict, 1 map"] = interleaved(
            {"predict": _call_timer(lambda i: model.predict(single[i][None], verbose=0))}, min(repeats, 50)
        )["predict"]
        row.update(_throughput(model, files, single))
        row["multiply-adds per forward pass (millions)"] = fcn_flops(n) / 2e6
        hardware = read_cpu().peak_gops()
        for v in ("float32", "int8"):
            achieved = fcn_flops(n) / (row[f"LiteRT {v} invoke, 1 thread"] / 1000) / 1e9
            row[f"LiteRT {v}: share of LiteRT's matrix product (1 thread), %"] = 100 * achieved / peak[v]
            row[f"LiteRT {v}: share of the core's peak (1 thread), %"] = 100 * achieved / hardware[v]
        for precision, kind in (("f32", "float32"), ("bf16", "bfloat16"), ("int8", "int8")):
            key = f"OpenVINO {precision} infer, 1 thread"
            if key in row and kind in hardware:
                achieved = fcn_flops(n) / (row[key] / 1000) / 1e9
                row[f"OpenVINO {precision}: share of the core's peak (1 thread), %"] = (
                    100 * achieved / hardware[kind]
                )
        for v in ("float32", "float16", "int8"):
            row[f"file size {v}, MB"] = files[v].stat().st_size / 1e6
        keras.backend.clear_session()
    return row


def _openvino_timers(files: dict, single: np.ndarray, pairs: list) -> dict:
    """OpenVINO beside LiteRT (where installed): each precision this CPU runs natively, 1 and 2
    threads; the whole plan on OpenVINO; 1 view, 8 averaged, 8 chosen (int8 on LiteRT beside)."""
    from repro.core.openvino_runtime import OpenVINOPredictor, measurable_precisions

    timers = {}
    for precision in measurable_precisions():
        file = files["int8" if precision == "int8" else "float32"]
        for t in (1, 2):
            predictor = OpenVINOPredictor(file, num_threads=t, precision=precision)
            timers[f"OpenVINO {precision} infer, {t} thread{'s' * (t > 1)}"] = _call_timer(
                lambda i, p=predictor: p(single[i][None])
            )
    planners = {}
    views = PlanOptions(symmetries=8)
    resizable = LiteRTPredictor(files["float32_resizable"])
    # one view, 8 averaged and 8 chosen (issue 54) on the same file, interleaved with the rest
    planners["Planner.plan 1 view, LiteRT float32 resizable, 1 thread"] = Planner(resizable)
    planners["Planner.plan 8 views averaged (--views mean), LiteRT float32 resizable, 1 thread"] = Planner(
        resizable, PlanOptions(symmetries=8, views="mean")
    )
    planners["Planner.plan 8 views chosen (--views best), LiteRT float32 resizable, 1 thread"] = Planner(
        resizable, views
    )
    for name, file in (("(a pass a view)", "int8"), ("resizable (one batch)", "int8_resizable")):
        planners[f"Planner.plan 8 views chosen, LiteRT int8 {name}, 1 thread"] = Planner(
            LiteRTPredictor(files[file]), views
        )
    if measurable_precisions():
        best = "bf16" if "bf16" in measurable_precisions() else "f32"
        planners[f"Planner.plan 8 views chosen, OpenVINO {best} resizable, 1 thread"] = Planner(
            OpenVINOPredictor(files["float32_resizable"], precision=best), views
        )
    for name, planner in planners.items():
        timers[name] = _call_timer(lambda i, p=planner: p.plan(pairs[i][0], [pairs[i][1]], pairs[i][2]))
    return timers


def _auto_planners(files: dict, n: int) -> dict:
    """``--runtime auto`` as a user gets it (the shipped model by name, its own-size map: the
    int8 file where ``repro.api.int8_planning`` says so) beside the float32 file under auto (the
    choice before issue 67), each row naming what it ran."""
    from repro.api import int8_planning, open_predictor, resolve_model

    model = model_name(n)
    picked = resolve_model(model, (n, n), files["float32"].parent, int8=int8_planning())
    planners = {}
    for label, path in ((", by name", picked), ("", files["float32"])):
        predictor = open_predictor(path, 1, "auto")
        # the same label at every size: the variant, not the file's name
        variant = Path(path).stem.removeprefix(f"{model}_")
        what = f"{predictor.backend} {predictor.precision}" + (f", {variant} file" if label else "")
        suffix = "" if label else ", float32 file"
        planners[f"Planner.plan --runtime auto{label} ({what}){suffix}, 1 thread"] = Planner(predictor)
    return planners


def _folded_float(model, n: int, tmp: str) -> Path:
    """float32 TFLite of the integer-ready copy: batch norms folded, the head's walk score."""
    folded, _ = integer_ready(model)
    saved = str(Path(tmp) / "folded")
    signature = [tf.TensorSpec([1, n, n, 3], tf.float32)]
    folded.export(saved, format="tf_saved_model", input_signature=signature, verbose=False)
    path = Path(tmp) / "folded_float32.tflite"
    path.write_bytes(convert(saved, "float32", None))
    return path


def _tcod(grid, start, goal):
    import tcod.path  # bench-only dependency

    return tcod.path.AStar((1 - grid).astype(np.int8), diagonal=2**0.5).get_path(*start, *goal)


def _throughput(model, files: dict, x: np.ndarray) -> dict:
    model.predict(x, batch_size=len(x), verbose=0)  # trace the batch shape first
    resizable = LiteRTPredictor(files["float32_resizable"], num_threads=2)
    int8 = LiteRTPredictor(files["int8"], num_threads=2)
    runs = {
        "Keras predict, batch (maps/s)": lambda: model.predict(x, batch_size=len(x), verbose=0),
        "LiteRT float32 resizable, batch 64, 2 threads (maps/s)": lambda: resizable(x, chunk=64),
        "LiteRT int8, map by map, 2 threads (maps/s)": lambda: int8(x),
    }
    from repro.core.openvino_runtime import OpenVINOPredictor, measurable_precisions

    for precision in [p for p in measurable_precisions() if p != "int8"]:
        batch = OpenVINOPredictor(files["float32_resizable"], num_threads=2, precision=precision)
        runs[f"OpenVINO {precision} resizable, batch 64, 2 threads (maps/s)"] = lambda b=batch: b(x, chunk=64)
    out = {}
    for name, run in runs.items():
        run()
        clock = time.perf_counter()
        run()
        out[name] = len(x) / (time.perf_counter() - clock)
    return out


def latency(sizes=PAPER.sizes, repeats: int = 200, models_dir="export") -> tuple[list[dict], dict]:
    """(one row per size, the peak probe in GFLOP/s)."""
    peak = peak_gflops()
    rows = [latency_row(n, repeats, Path(models_dir), peak) for n in tqdm(sizes, desc="latency", unit="size")]
    return rows, peak


def latency_table(rows: list[dict], peak: dict) -> str:
    header = ["measure (ms, median, unless stated)", *(f"{r['n']}x{r['n']} ({r['model']})" for r in rows)]
    keys = [k for k in rows[0] if k not in ("n", "model")]
    lines = [[key, *(f"{r[key]:.3f}" if r[key] < 100 else f"{r[key]:.0f}" for r in rows)] for key in keys]
    note = f"\n\nPeak probe (LiteRT, 1 thread, {PROBE[0]}x{PROBE[1]} by {PROBE[1]}x{PROBE[2]}): "
    note += ", ".join(f"{v} {g:.1f} GFLOP/s" for v, g in peak.items())
    cpu = read_cpu()
    note += (
        f". Hardware peak of one core (repro.core.cpu: lanes x 2 x {FMA_UNITS} FMA units x clock, "
        f"{cpu.ghz:.2f} GHz {cpu.clock_source}; {cpu.units()}): "
        + ", ".join(f"{v} {g:.0f} G{'OP' if v == 'int8' else 'FLOP'}/s" for v, g in cpu.peak_gops().items())
        + "."
    )
    return markdown_table(header, lines) + note


def run(args) -> str:
    rows, peak = latency(repeats=args.repeats, models_dir=args.models)
    return latency_table(rows, peak)
