"""``repro bench steps`` (``make bench-steps``): seconds a training batch, variant by variant.

Section 2.3's learning step (MSE, Adam, batch 64) on one network and map size, timed batch by
batch after a warm-up, for each way this CPU could run it: float32, mixed bfloat16 (our choice
where the CPU has bfloat16 units), float32 under XLA. The 3D run's choice is taken from these
figures on the CPU at hand (issue 68: an epoch of 10^3 maps takes over an hour on 2 cores, so a
few dozen batches stand in for an epoch). A figure, never a timed assertion.
"""

from __future__ import annotations

import statistics
import time

import keras
import numpy as np

from repro.config import PAPER
from repro.nn.model import build_model

VARIANTS = {  # name: (precision, jit_compile)
    "float32": ("float32", False),
    "mixed_bfloat16": ("mixed_bfloat16", False),
    "float32 XLA": ("float32", True),
}


def batch_seconds(
    x: np.ndarray, y: np.ndarray, network: str, precision: str, jit: bool, batches: int, warmup: int
) -> list[float]:
    """Seconds of each of ``batches`` training steps after ``warmup`` untimed ones."""
    from repro.nn.train import set_seed

    set_seed(0)
    model = build_model(precision=precision, network=network)
    model.compile(optimizer=keras.optimizers.Adam(), loss="mse", jit_compile=jit)
    seconds = []
    for step in range(warmup + batches):
        first = (step * PAPER.batch_size) % len(x)
        rows = slice(first, first + PAPER.batch_size)
        clock = time.perf_counter()
        model.train_on_batch(x[rows], y[rows])
        if step >= warmup:
            seconds.append(time.perf_counter() - clock)
    return seconds


def steps(size: int, dims: int, batches: int, warmup: int = 3, variants=tuple(VARIANTS)) -> list[dict]:
    """One row per variant: median and spread of its batch seconds on generated maps."""
    from repro.data import dataset
    from repro.nn.train import arrays

    maps = PAPER.batch_size * 4
    data = dataset.build(size, maps, seed=1, dims=dims)
    x, y = arrays(data)
    network = "fcn3d" if dims == 3 else "fcn"
    rows = []
    for name in variants:
        precision, jit = VARIANTS[name]
        seconds = batch_seconds(x, y, network, precision, jit, batches, warmup)
        rows.append(
            {
                "variant": name,
                "median": statistics.median(seconds),
                "low": min(seconds),
                "high": max(seconds),
                "batches": len(seconds),
            }
        )
    base = rows[0]["median"]
    for row in rows:
        row["speedup"] = base / row["median"]
    return rows


def run(args) -> str:
    dims = args.dims
    shape = "x".join([str(args.size)] * dims)
    rows = steps(args.size, dims, args.batches)
    lines = [
        f"Training steps of the {'3D ' if dims == 3 else ''}network on {shape} maps, batch "
        f"{PAPER.batch_size}, {rows[0]['batches']} timed batches each after 3 untimed:",
        "",
        "| variant | s a batch (median) | fastest | slowest | speed against float32 |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['variant']} | {r['median']:.3f} | {r['low']:.3f} | {r['high']:.3f} | {r['speedup']:.2f}x |"
        )
    return "\n".join(lines)
