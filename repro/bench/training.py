"""``repro bench training`` (``make bench-train``): a figure, never a timed assertion.

Our ``train`` path (section 2.3's protocol) against a bare ``model.fit`` on the same in-memory
arrays, as samples per second, and our path with ``--precision mixed_bfloat16``.
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import keras

from repro.config import PAPER
from repro.data import dataset
from repro.nn import train
from repro.nn.model import build_model, compile_model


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


def run(args) -> str:
    r = training(args.size, args.samples)
    return (
        f"{r['size']}x{r['size']}, {r['samples']} samples: bare model.fit {r['bare_fit']:.1f} samples/s, "
        f"repro train {r['ours']:.1f} samples/s, ratio {r['ratio']:.3f} "
        f"(whole runs with fixed costs: {r['bare_wall']:.1f} vs {r['ours_wall']:.1f}, "
        f"ratio {r['wall_ratio']:.3f}); repro train --precision mixed_bfloat16 "
        f"{r['ours_mixed_bfloat16']:.1f} samples/s, {r['bfloat16_speedup']:.2f}x float32"
    )
