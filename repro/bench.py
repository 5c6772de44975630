"""Benchmarks that print figures (never timed assertions): training input pipeline and latency.

``training``: our ``train`` path against a bare ``model.fit`` on the same in-memory arrays
(section 2.3's protocol), as samples per second, and our path with ``--precision
mixed_bfloat16``. ``latency``: single-map latency of Keras, LiteRT float32 / float16 / int8 with
1 and 2 threads, and pure-Python A*, at 10, 15 and 20, plus batch throughput and file sizes (the
deployment path of the export stage).
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

import keras
import numpy as np

from repro.config import PAPER, VARIANTS
from repro.core.astar import astar_search
from repro.core.grid import encode_batch
from repro.core.metrics import summarize
from repro.core.runtime import LiteRTPlanner
from repro.data import dataset
from repro.data.dataset import test_split
from repro.nn import train
from repro.nn.export import export_model, model_size
from repro.nn.model import build_model, compile_model, load_model
from repro.nn.predict import keras_predictor
from repro.paper.evaluate import score_paths
from repro.paper.report import markdown_table


def training(size: int = 10, samples: int = 4096, epochs: int = 4) -> dict:
    """Samples/s of a bare ``model.fit`` and of ``repro.nn.train`` on the same data.

    Steady state: the epochs after the first (which traces the graph), each timed from the end
    of the previous epoch, so ours includes its per-epoch checkpoint. ``*_wall`` are whole runs,
    ours with its fixed costs (loading and checking the file, the final save).
    """

    data = dataset.build(size, samples + samples // 13, seed=1)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.npz"
        dataset.save(data, path)
        loaded = dataset.load(path)
        x, y = train.arrays(loaded.split("train"))
        xv, yv = train.arrays(loaded.split("validation"))
        train.set_seed(0)
        ends = []
        clock = time.perf_counter()
        model = compile_model(build_model())
        mark = keras.callbacks.LambdaCallback(
            on_epoch_end=lambda epoch, logs: ends.append(time.perf_counter())
        )
        model.fit(
            x,
            y,
            batch_size=PAPER.batch_size,
            epochs=epochs,
            validation_data=(xv, yv),
            verbose=0,
            callbacks=[mark],
        )
        bare_wall = len(x) * epochs / (time.perf_counter() - clock)
        bare = len(x) * (epochs - 1) / (ends[-1] - ends[0])
        clock = time.perf_counter()
        train.train(path, Path(tmp) / "run", train.TrainOptions(runs=1, epochs=epochs, verbose=0))
        ours_wall = len(x) * epochs / (time.perf_counter() - clock)
        ours = steady_rate(Path(tmp) / "run", len(x), epochs)
        options = train.TrainOptions(runs=1, epochs=epochs, verbose=0, precision="mixed_bfloat16")
        train.train(path, Path(tmp) / "bf16", options)
        bfloat16 = steady_rate(Path(tmp) / "bf16", len(x), epochs)
    return {
        "size": size,
        "samples": len(x),
        "bare_fit": bare,
        "ours": ours,
        "ratio": ours / bare,
        "bare_wall": bare_wall,
        "ours_wall": ours_wall,
        "wall_ratio": ours_wall / bare_wall,
        "ours_mixed_bfloat16": bfloat16,
        "bfloat16_speedup": bfloat16 / ours,
    }


def steady_rate(run_dir: Path, samples: int, epochs: int) -> float:
    """Samples/s over the epochs after the first, from a run's history."""
    rows = json.loads((run_dir / "run_0" / "state.json").read_text())["history"][1:]
    return samples * (epochs - 1) / sum(row["seconds"] for row in rows)


def _median_ms(function, repeats: int, warmup: int = 20) -> float:
    for _ in range(warmup):
        function()
    times = []
    for _ in range(repeats):
        clock = time.perf_counter()
        function()
        times.append(time.perf_counter() - clock)
    return 1000 * statistics.median(times)


def latency(sizes=PAPER.sizes, repeats: int = 200, models_dir="export") -> list[dict]:
    """One row per size: median single-map latency (ms) of every backend."""
    return [_latency_row(n, repeats, Path(models_dir)) for n in sizes]


def _latency_row(n: int, repeats: int, models_dir: Path) -> dict:

    data = dataset.build(n, repeats, seed=123)
    x = encode_batch(data.maps, data.starts, data.goals)
    cursor = iter(range(10**9))

    def one():
        return x[next(cursor) % len(x)][None]

    with tempfile.TemporaryDirectory() as tmp:
        shipped = models_dir / f"fcn_{n}.keras"
        source = "shipped" if shipped.is_file() else "untrained"
        if not shipped.is_file():
            shipped = Path(tmp) / f"fcn_{n}.keras"
            build_model().save(shipped)
        model = load_model(shipped)
        files = {p.stem.split("_", 2)[-1]: p for p in export_model(shipped, tmp, size=n, calibration=100)}
        direct = keras_predictor(model)
        row = {
            "n": n,
            "model": source,
            "keras_predict": _median_ms(lambda: model.predict(one(), verbose=0), repeats),
            "keras_call": _median_ms(lambda: direct(one()), repeats),
        }
        for variant in ("float32", "float16", "int8"):
            for threads in (1, 2):
                planner = LiteRTPlanner(files[variant], num_threads=threads)
                row[f"litert_{variant}_{threads}t"] = _median_ms(lambda p=planner: p.infer(one()[0]), repeats)
            row[f"size_{variant}_mb"] = files[variant].stat().st_size / 1e6
        row["size_keras_mb"] = shipped.stat().st_size / 1e6
        pairs = [(data.maps[i], tuple(data.starts[i, 0]), tuple(data.goals[i])) for i in range(len(data))]
        row["astar"] = 1000 * statistics.median(astar_search(*p).search_seconds for p in pairs)
        model.predict(x, batch_size=len(x), verbose=0)  # trace the batch shape first
        clock = time.perf_counter()
        model.predict(x, batch_size=len(x), verbose=0)
        row["keras_batch_maps_per_s"] = len(x) / (time.perf_counter() - clock)
        planner = LiteRTPlanner(files["int8"], num_threads=2)
        clock = time.perf_counter()
        planner.predict_batch(x)
        row["litert_int8_2t_maps_per_s"] = len(x) / (time.perf_counter() - clock)
        keras.backend.clear_session()
    return row


def latency_table(rows: list[dict]) -> str:
    keys = [k for k in rows[0] if k not in ("n", "model")]
    header = ["measure", *(f"{r['n']}x{r['n']} ({r['model']})" for r in rows)]
    lines = []
    for key in keys:
        unit = "" if key.endswith(("_mb", "_per_s")) else " (ms, median)"
        lines.append([f"{key}{unit}", *(f"{r[key]:.3f}" for r in rows)])
    return markdown_table(header, lines)


def parity(models_dir="export", maps: int = 500) -> list[dict]:
    """LiteRT float32 / float16 / int8 against Keras on ``maps`` test maps, per shipped model.

    Every ``fcn_*.keras`` with its TFLite variants counts, the models beyond the paper too: a
    robot runs whichever it was given. Each is scored on the text generator's test maps of its
    size, since the question is whether LiteRT reproduces Keras, not how good the model is.
    """

    rows, tests = [], {}  # tests: n -> (test maps, their encoding), shared by the models of one size
    for source in sorted(Path(models_dir).glob("fcn_*.keras")):
        lite = {v: source.with_name(f"{source.stem}_{v}.tflite") for v in VARIANTS}
        if not all(path.is_file() for path in lite.values()):
            continue
        n = model_size(source)
        if n not in tests:
            data = test_split(n, limit=maps)
            tests[n] = data, encode_batch(data.maps, data.starts, data.goals)
        data, x = tests[n]
        reference = keras_predictor(load_model(source))(x)
        keras_paths = score_paths(data, reference, 1)
        for variant, path in lite.items():
            output = LiteRTPlanner(path).predict_batch(x)
            scored = score_paths(data, output, 1)
            summary = summarize(scored["fcn_lengths"][:, 0], scored["astar_lengths"][:, 0])
            rows.append(
                {
                    "model": source.stem,
                    "n": n,
                    "variant": variant,
                    "max_abs_error": float(np.abs(output - reference).max()),
                    "mean_abs_error": float(np.abs(output - reference).mean()),
                    "same_paths": float(
                        np.mean([a == b for a, b in zip(scored["paths"], keras_paths["paths"])])
                    ),
                    "sr": summary["sr"],
                    "op": summary["op"],
                }
            )
    return rows


def parity_table(rows: list[dict]) -> str:
    header = ["model", "n", "variant", "max abs error vs Keras", "mean abs error", "same path as Keras %"]
    lines = [
        [
            r["model"],
            r["n"],
            r["variant"],
            f"{r['max_abs_error']:.2e}",
            f"{r['mean_abs_error']:.2e}",
            f"{100 * r['same_paths']:.1f}",
            f"{r['sr']:.2f}",
            f"{r['op']:.2f}",
        ]
        for r in rows
    ]
    return markdown_table(header + ["SR %", "OP %"], lines)
