"""The main job (``make paper``): every table and figure of section 3 from the shipped models.

It regenerates the test splits from their seeds (sample i depends on (seed, i) alone, so the
2000 test maps are drawn without the 28000 before them), evaluates each shipped ``fcn_{n}.keras``,
and writes ``results/results.json``, ``results/tables.md`` and the figures.
"""

from __future__ import annotations

import json
import math
import platform
from pathlib import Path

import numpy as np

from repro import beyond, evaluate, plots
from repro.config import PAPER
from repro.dataset import build, split_bounds
from repro.files import atomic_write_bytes
from repro.mapstats import map_statistics
from repro.released_set import read_released
from repro.report import tables_markdown, update_reproduction

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
RELEASED_DIR = SHARED / "paper-data" / "maze_15x15_multi"


def test_split(size: int, limit: int | None = None):
    """The test split of the paper dataset of side ``size``, regenerated from its seed."""
    low, high = split_bounds(PAPER.samples)["test"]
    high = low + limit if limit else high
    return build(size, PAPER.samples, PAPER.seed_for(size), indices=range(low, high))


def multi_set(limit: int | None = None):
    count = limit or PAPER.multi_samples
    return build(PAPER.multi_size, PAPER.multi_samples, PAPER.multi_seed, multi=True, indices=range(count))


def shipped_models(models_dir: Path) -> dict[int, Path]:
    return {n: models_dir / f"fcn_{n}.keras" for n in PAPER.sizes if (models_dir / f"fcn_{n}.keras").exists()}


def run_paper(
    models_dir="export",
    out_dir="results",
    limit: int | None = None,
    released_dir=RELEASED_DIR,
    reproduction=None,
) -> dict:
    """Evaluate every shipped model and write tables and figures; ``limit`` maps per set (tests)."""
    from repro.model import load_model
    from repro.train import hardware

    models_dir, out_dir = Path(models_dir), Path(out_dir)
    found = shipped_models(models_dir)
    if not found:
        raise ValueError(
            f"no shipped model fcn_{{10,15,20}}.keras in {models_dir}/: train one with `make train`"
        )
    tests = {n: test_split(n, limit) for n in PAPER.sizes}
    models = {n: load_model(path) for n, path in found.items()}
    results = {"models": {n: str(p) for n, p in found.items()}, "limit": limit, "single": {}, "multi": {}}
    manifest = models_dir / "MANIFEST.json"
    if manifest.is_file():
        results["manifest"] = json.loads(manifest.read_text())["models"]
    details = {}
    for trained, model in models.items():
        predict = evaluate.keras_predictor(model)
        for tested, data in tests.items():
            outcome = evaluate.evaluate_single(predict, data, desc=f"fcn_{trained} on {tested}x{tested}")
            results["single"].setdefault(trained, {})[tested] = outcome["summary"]
            details[(trained, tested)] = outcome
    multi_model = models.get(PAPER.multi_size) or models[min(models, key=lambda n: abs(n - PAPER.multi_size))]
    results["multi_model"] = next(n for n, m in models.items() if m is multi_model)
    multi_sets = {"generated": multi_set(limit)}
    if Path(released_dir).is_dir():
        released = read_released(released_dir)
        multi_sets["released"] = released.subset(slice(0, limit)) if limit else released
    multi_details = {}
    for name, data in multi_sets.items():
        outcome = evaluate.evaluate_multi(evaluate.keras_predictor(multi_model), data, desc=name)
        results["multi"][name] = outcome["rows"]
        multi_details[name] = (outcome, data)
    if "released" in multi_sets:
        results["released_astar"] = compare_released_astar(multi_sets["released"])
        families = {
            "authors' released": multi_sets["released"],
            "ours, text generator (15x15 test)": tests[15],
            "ours, fitted generator (15x15 test)": beyond.released_test_split(15, limit),
        }
        results["map_statistics"] = {name: map_statistics(d.maps, d.lengths) for name, d in families.items()}
        plots.map_families(
            {name.split(" (")[0]: d.maps for name, d in families.items()}, out_dir / "maps.png"
        )
    results["released_comparison"] = beyond.released_comparison(models_dir, tests, multi_sets, limit)
    results["beyond"] = beyond.beyond_the_paper(models_dir, multi_sets, tests[PAPER.multi_size], limit)
    largest = max(PAPER.sizes)
    timing_model = models.get(largest, multi_model)
    astar_timing = evaluate.time_astar(tests[largest])
    fcn_seconds = evaluate.time_single_maps(evaluate.keras_single_predictor(timing_model), tests[largest])
    device = f"{hardware()} ({platform.machine()}), Keras single-map call"
    results["runtime"] = evaluate.runtime_study(astar_timing, fcn_seconds, device)
    write_figures(out_dir, tests, details, multi_details, results, astar_timing, fcn_seconds)
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out_dir / "results.json", (json.dumps(clean(results), indent=2) + "\n").encode())
    atomic_write_bytes(out_dir / "tables.md", tables_markdown(clean(results)).encode())
    if reproduction:
        update_reproduction(reproduction, clean(results), out_dir.name)
    return results


def compare_released_astar(released) -> dict:
    """Our A* against the authors' paths on their released maps (NOTES.md: theirs is not always optimal)."""
    from repro.astar import astar, path_length

    ours = np.array(
        [
            [
                path_length(astar(released.maps[i], tuple(s), tuple(released.goals[i])))
                for s in released.starts[i]
            ]
            for i in range(len(released))
        ]
    )
    excess = released.lengths - ours
    return {
        "paths": int(excess.size),
        "ours_longer": int((excess < -1e-9).sum()),
        "theirs_longer": int((excess > 1e-9).sum()),
        "maps_affected": int((excess > 1e-9).any(axis=1).sum()),
        "max_excess": float(excess.max()),
    }


def write_figures(out_dir: Path, tests, details, multi_details, results, astar_timing, fcn_seconds) -> None:
    rows = [(f"{n}x{n}", details[(n, n)], tests[n], 1) for n in PAPER.sizes if (n, n) in details]
    plots.example_figure(rows, out_dir / "examples_single.png")
    trained = sorted(results["single"])
    series = {f"trained {t}x{t}": [results["single"][t][n] for n in PAPER.sizes] for t in trained}
    plots.bar_chart(
        [f"test {n}x{n}" for n in PAPER.sizes], series, out_dir / "bars_single.png", "Single paths"
    )
    multi_series = {
        name: [results["multi"][name][k] for k in sorted(results["multi"][name])] for name in results["multi"]
    }
    plots.bar_chart(
        ["1 path", "2 paths", "3 paths"], multi_series, out_dir / "bars_multi.png", "Multiple paths"
    )
    for name, (outcome, data) in multi_details.items():
        rows = [(f"{k} path(s)", outcome["details"][k], data, k) for k in sorted(outcome["details"])]
        plots.example_figure(rows, out_dir / f"examples_multi_{name}.png")
    plots.runtime_figure(
        astar_timing["steps"],
        astar_timing["seconds"],
        fcn_seconds,
        results["runtime"],
        out_dir / "runtime.png",
    )


def clean(value):
    """JSON-ready: numpy scalars to Python, tuples to lists, NaN to None, int keys to strings."""
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
