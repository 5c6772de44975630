"""The 3D table (issue 56; the journal version's 3D mazes, section 4's "straightforward"
extension): the shipped ``fcn3d_10`` on 2,000 test maps each of 10^3, 15^3 and 20^3, as the 2D
figures test across sizes.

Each size's test maps are the test split (positions 28000-29999 of 30000) of the set
``repro data --dims 3 --size n`` would draw (sample i depends on (seed, i) alone). Measures:
section 2.5's SR, OP and LR, and the journal's claim, the share of found paths within 10% of the
optimum. Time a map: A* (pure Python, the search alone) on the first ``TIMED_MAPS`` maps, and the
network (the float32 resizable TFLite file on LiteRT, one map a call) with its walk.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from repro.config import PAPER
from repro.core.astar3d import astar3d_search
from repro.core.grid import encode_batch
from repro.core.grid3d import path_length3
from repro.core.metrics import summarize
from repro.core.walk3d import reconstruct_path3
from repro.data.dataset import build, default_seed, split_bounds
from repro.registry import model_name_3d

SIZES_PAPER, SIZES_BEYOND = (10,), (15, 20)  # make paper's column, make beyond's
TIMED_MAPS = 200
WITHIN = 1.10  # the journal's abstract: "in most cases under 10% longer"


def test_split_3d(size: int, limit: int | None = None):
    low, high = split_bounds(PAPER.samples)["test"]
    high = low + limit if limit else high
    seed = default_seed(size, dims=3)
    return build(size, PAPER.samples, seed, indices=range(low, high), dims=3)


def shipped_3d(models_dir) -> Path | None:
    path = Path(models_dir) / f"{model_name_3d(PAPER.size_3d)}_float32_resizable.tflite"
    return path if path.is_file() else None


def evaluate_size(predictor, data) -> dict:
    """The model's paths on one set of 3D maps against its A* optima."""
    x = encode_batch(data.maps, data.starts, data.goals)
    fcn, seconds = np.full(len(data), math.inf), []
    for i in tqdm(range(len(data)), desc=f"3D {data.maps.shape[1]}^3", unit="map", mininterval=2.0):
        clock = time.perf_counter()
        output = predictor(x[i : i + 1])[0]
        path = reconstruct_path3(output, data.maps[i], tuple(data.starts[i, 0]), tuple(data.goals[i]))
        seconds.append(time.perf_counter() - clock)
        if path is not None:
            fcn[i] = path_length3(path)
    best = data.lengths[:, 0]
    summary = summarize(fcn, best)
    found = np.isfinite(fcn)
    summary["within_10"] = (
        100.0 * float((fcn[found] <= WITHIN * best[found] + 1e-9).mean()) if found.any() else math.nan
    )
    timed = min(TIMED_MAPS, len(data))
    astar = [
        astar3d_search(data.maps[i], tuple(data.starts[i, 0]), tuple(data.goals[i])).search_seconds
        for i in range(timed)
    ]
    summary["astar_ms"] = 1000 * float(np.mean(astar))
    summary["fcn_ms"] = 1000 * float(np.median(seconds))
    summary["timed_maps"] = timed
    return summary


def evaluate_3d(models_dir, sizes, limit: int | None = None) -> dict:
    """The 3D table's columns for ``sizes``, or why there are none (no shipped 3D model)."""
    path = shipped_3d(models_dir)
    if path is None:
        name = model_name_3d(PAPER.size_3d)
        return {"missing": f"{name} is not shipped yet (REPRODUCTION.md: its training run)"}
    from repro.core.runtime import LiteRTPredictor

    predictor = LiteRTPredictor(path)
    columns = {str(n): evaluate_size(predictor, test_split_3d(n, limit)) for n in sizes}
    return {"model": path.name, "columns": columns}


def table_3d(results: dict) -> str:
    """The 3D table in markdown: one column per map size."""
    from repro.paper.tables import markdown_table

    if "missing" in results:
        return f"No 3D table: {results['missing']}."
    columns = results["columns"]
    sizes = sorted(columns, key=int)
    rows = [
        ["maps", *[str(columns[n]["paths"]) for n in sizes]],
        ["SR %", *[f"{columns[n]['sr']:.1f}" for n in sizes]],
        ["OP %", *[f"{columns[n]['op']:.1f}" for n in sizes]],
        ["LR (non-optimal)", *[f"{columns[n]['lr']:.3f}" for n in sizes]],
        ["within 10% of the optimum, % of found", *[f"{columns[n]['within_10']:.1f}" for n in sizes]],
        ["A* ms a map", *[f"{columns[n]['astar_ms']:.1f}" for n in sizes]],
        ["FCN ms a map (LiteRT, walk included)", *[f"{columns[n]['fcn_ms']:.1f}" for n in sizes]],
    ]
    return markdown_table(["", *[f"{n}x{n}x{n}" for n in sizes]], rows)
