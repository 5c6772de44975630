"""The 3D table (issue 56; the journal version's 3D mazes, section 4's "straightforward"
extension): the shipped ``fcn3d_10`` on 2,000 test maps each of 10^3 and 15^3 and the first 500 of
20^3's (``MAPS``), as the 2D figures test across sizes.

Each size's test maps are the test split (positions 28000-29999 of 30000) of the set
``repro data --dims 3 --size n`` would draw (sample i depends on (seed, i) alone). Measures:
section 2.5's SR, OP and LR, and the journal's claim, the share of found paths within 10% of the
optimum. Time a map: A* (pure Python, the search alone) on the first ``TIMED_MAPS`` maps, and the
network (the float32 resizable TFLite file on LiteRT, ``THREADS`` threads, one map a call) with
its walk. Beside the paper's one view, the chosen reading of 8 symmetric views (not in the paper:
issue 54's reading, the planner's 3D branch) on each size's first ``CHOSEN_MAPS`` maps; both
readings again with the authors' loop and zig-zag removal after each walk (their release's 2D
prediction script always applies it; issue 47 reads the paper's 97.5 both ways).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from repro.config import OURS, PAPER
from repro.core.astar import astar_search
from repro.core.choose import DEFAULT_READING
from repro.core.grid import encode_batch, path_length
from repro.core.metrics import scored
from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import Kept
from repro.core.reconstruct import Cleanup, reconstruct_path
from repro.data.dataset import build, default_seed, split_bounds
from repro.registry import model_name_3d

# make paper's column (10^3), make beyond's (15^3 and 20^3: together they would take make
# paper past 15 minutes on 2 cores; issue 56)
SIZES_PAPER, SIZES_BEYOND = (10,), (15, 20)
TIMED_MAPS = 200
VIEWS = 8  # the chosen reading's views (issue 54's reading; not in the paper)
# Maps the chosen reading scores, per size: its first maps of the 2000, as the time allows
# (a 20^3 pass takes about 0.6 s on 2 cores, and a plan takes up to 8; not in the paper: our choice).
CHOSEN_MAPS = {10: 500, 15: 500, 20: 200}
# Test maps a size scores at most (the others: all 2000): a 20^3 pass takes about 0.6 s on 2
# cores, so its 2000 would add 20 minutes to make beyond (not in the paper: our choice).
MAPS = {20: 500}
THREADS = OURS.paper_threads  # LiteRT's threads (repro.config)


def test_split_3d(size: int, limit: int | None = None):
    low, high = split_bounds(PAPER.samples)["test"]
    high = low + limit if limit else high
    seed = default_seed(size, dims=3)
    return build(size, PAPER.samples, seed, indices=range(low, high), dims=3)


def shipped_3d(models_dir) -> Path | None:
    path = Path(models_dir) / f"{model_name_3d(PAPER.size_3d)}_float32_resizable.tflite"
    return path if path.is_file() else None


def evaluate_size(
    predictor,
    data,
    chosen_maps: int = 0,
    symmetries: int = VIEWS,
    views: str = DEFAULT_READING,
    cleanup: Cleanup = Cleanup.NONE,
    also_cleaned: bool = False,
) -> dict:
    """The model's paths on one set of 3D maps against its A* optima: one view on every map, and
    ``symmetries`` views read by ``views`` (the planner's 3D branch) on the first ``chosen_maps``;
    ``cleanup`` (the authors' loop and zig-zag removal) after every walk of both. ``also_cleaned``:
    both readings once more with the clean-up, from the same passes (``"cleaned"``)."""
    cleanup = Cleanup.parse(cleanup)
    x = encode_batch(data.maps, data.starts, data.goals)
    # the chosen reading's view 0 is the map as it is, the pass the one-view reading has just
    # made, and the cleaned reading asks for the same two passes again: each is made once
    shared = Kept(predictor, entries=2)
    options = PlanOptions(symmetries=symmetries, views=views, fallback=None, cleanup=cleanup)
    planner = Planner(shared, options)
    cleaned_options = PlanOptions(symmetries=symmetries, views=views, fallback=None, cleanup=Cleanup.PATH)
    cleaner = Planner(shared, cleaned_options)
    many = min(chosen_maps, len(data))
    fcn, seconds = np.full(len(data), math.inf), []
    read, read_seconds, passes = np.full(many, math.inf), [], []
    fcn_cleaned, read_cleaned = np.full(len(data), math.inf), np.full(many, math.inf)
    for i in tqdm(range(len(data)), desc=f"3D {data.maps.shape[1]}^3", unit="map", mininterval=2.0):
        start, goal = tuple(data.starts[i, 0]), tuple(data.goals[i])
        clock = time.perf_counter()
        output = shared(x[i : i + 1])[0]
        predicted = time.perf_counter() - clock
        path = reconstruct_path(output, data.maps[i], start, goal, cleanup=cleanup)
        seconds.append(time.perf_counter() - clock)
        fcn[i] = length_of(path)
        if also_cleaned:
            fcn_cleaned[i] = length_of(
                reconstruct_path(output, data.maps[i], start, goal, cleanup=Cleanup.PATH)
            )
        if i < many:  # view 0 comes from the pass above: its seconds count here too
            planned = planner.plan(data.maps[i], [start], goal)
            read_seconds.append(predicted + planned.seconds["total"])
            passes.append(planned.passes)  # view 0 alone, then the rest as one batch
            read[i] = length_of(planned.paths[0].path)
            if also_cleaned:
                read_cleaned[i] = length_of(cleaner.plan(data.maps[i], [start], goal).paths[0].path)
    best = data.lengths[:, 0]
    summary = scored(fcn, best)
    timed = min(TIMED_MAPS, len(data))
    astar = [
        astar_search(data.maps[i], tuple(data.starts[i, 0]), tuple(data.goals[i])).search_seconds
        for i in range(timed)
    ]
    summary["astar_ms"] = 1000 * float(np.mean(astar))
    summary["fcn_ms"] = 1000 * float(np.median(seconds))
    summary["timed_maps"] = timed
    summary["cleanup"] = cleanup.value
    if many:
        summary["views"] = {
            **scored(read, best[:many]),
            "symmetries": symmetries,
            "reading": views,
            "fcn_ms": 1000 * float(np.median(read_seconds)),
            "passes": float(np.mean(passes)),
        }
    if also_cleaned:
        summary["cleaned"] = scored(fcn_cleaned, best)
        if many:
            summary["cleaned"]["views"] = scored(read_cleaned, best[:many])
    return summary


def length_of(path) -> float:
    return math.inf if path is None else path_length(path)


def evaluate_3d(models_dir, sizes, limit: int | None = None, cells=None) -> dict:
    """The 3D table's columns for ``sizes``, or why there are none (no shipped 3D model). Each
    column is a cell of ``cells`` (a ``repro.paper.cells.CellStore``): an interrupted job
    resumes at the size it was scoring."""
    path = shipped_3d(models_dir)
    if path is None:
        name = model_name_3d(PAPER.size_3d)
        return {"missing": f"{name} is not shipped yet (REPRODUCTION.md: its training run)"}
    from repro.core.runtime import LiteRTPredictor

    predictor = LiteRTPredictor(path, num_threads=THREADS)
    columns = {}
    for n in sizes:
        bounds = [v for v in (limit, MAPS.get(n)) if v is not None]
        maps = min(bounds) if bounds else None  # None: every test map
        data, variant = test_split_3d(n, maps), ("3d", CHOSEN_MAPS.get(n, 0), VIEWS, "cleaned")
        kept = cells.get(path, data, variant) if cells is not None else None
        if kept is None:
            kept = {"summary": evaluate_size(predictor, data, chosen_maps=variant[1], also_cleaned=True)}
            if cells is not None:
                cells.put(path, data, variant, kept)
        columns[str(n)] = kept["summary"]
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
    chosen = {n: columns[n]["views"] for n in sizes if "views" in columns[n]}
    if chosen:
        label = f"{VIEWS} views chosen"

        def row(name, field, form):
            return [
                f"{label}: {name}",
                *[format(chosen[n][field], form) if n in chosen else "-" for n in sizes],
            ]

        rows += [
            row("maps (the first of the above)", "paths", "d"),
            row("SR %", "sr", ".1f"),
            row("OP %", "op", ".1f"),
            row("LR (non-optimal)", "lr", ".3f"),
            row("within 10% of the optimum, % of found", "within_10", ".1f"),
            row("FCN ms a map", "fcn_ms", ".1f"),
            row("passes a map", "passes", ".2f"),
        ]
    rows += cleaned_rows(columns, sizes)
    return markdown_table(["", *[f"{n}x{n}x{n}" for n in sizes]], rows)


def cleaned_rows(columns: dict, sizes) -> list[list[str]]:
    """Both readings again with the authors' loop and zig-zag removal after each walk, where a
    column was scored with it ("-" where not)."""

    def row(name, reading, field, form):
        cells = []
        for n in sizes:
            s = columns[n].get("cleaned") or {}
            s = s.get("views") if reading == "chosen" else s
            cells.append(format(s[field], form) if s else "-")
        return [name, *cells]

    if not any("cleaned" in columns[n] for n in sizes):
        return []
    one, chosen = "the authors' clean-up, one view", f"the authors' clean-up, {VIEWS} views chosen"
    return [
        row(f"{one}: OP %", "one", "op", ".1f"),
        row(f"{one}: within 10% of the optimum, % of found", "one", "within_10", ".1f"),
        row(f"{chosen}: OP %", "chosen", "op", ".1f"),
        row(f"{chosen}: within 10% of the optimum, % of found", "chosen", "within_10", ".1f"),
    ]
