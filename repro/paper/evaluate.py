"""Evaluation procedure of section 2.5 and the results of section 3.

Single paths: each trained model on each test size (SR, OP, LR). Multiple paths: 1, 2 and 3
searched paths on 15x15, on our generated set and on the authors' released one. Run time: A*
search against FCN prediction on the 20x20 test maps. A predictor follows the one convention
(``repro.core.reconstruct.Predictor``), so Keras and LiteRT models are scored by the same code.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np
from tqdm import tqdm

from repro.config import OURS
from repro.core.astar import astar_search, path_length
from repro.core.choose import DEFAULT_READING, chosen_path
from repro.core.grid import encode_batch
from repro.core.metrics import at_least_found, path_steps, summarize
from repro.core.predictor import Predictor
from repro.core.reconstruct import reconstruct_path
from repro.data.dataset import Dataset
from repro.data.goals import GoalSet


def predict_in_batches(predict: Predictor, x: np.ndarray, batch: int = 500, desc: str = "") -> np.ndarray:
    """``predict`` over ``x`` in batches of ``batch`` maps, fewer for a predictor that sees each map
    in several views at once (``repro.core.views.Views``: its batch holds every view)."""
    batch = max(1, batch // getattr(predict, "count", 1))
    parts = []
    for i in tqdm(range(0, len(x), batch), desc=desc or "predict", unit="batch", leave=False):
        parts.append(predict(x[i : i + batch]))
    return np.concatenate(parts)


def predicted(predict: Predictor, x: np.ndarray, reading: str, desc: str = ""):
    """The averaged output of every map, and each view's apart where the chosen reading walks
    them (``repro.core.choose``; (views, M, n, m)), else None: one prediction serves both."""
    if reading == "best" and getattr(predict, "count", 1) > 1:
        step = max(1, 500 // predict.count)  # as predict_in_batches: a batch holds every view
        views = np.concatenate([predict.each_view(x[i : i + step]) for i in range(0, len(x), step)], axis=1)
        return np.mean(views, axis=0, dtype=np.float64).astype(np.float32), views
    return predict_in_batches(predict, x, desc=desc), None


def score_paths(
    data: Dataset,
    predictions: np.ndarray,
    k: int,
    cleanup: bool = False,
    repredict: int = 0,
    predict=None,
    views=None,
) -> dict:
    """Reconstruct the first ``k`` starts' paths of every map; lengths are inf when not found.

    ``repredict`` rounds use ``predict`` (a batch predictor) on the stuck ends (section 4);
    ``views`` (each view's output apart) walks the chosen reading.
    """
    tasks = [[(s, goal) for s in starts[:k]] for starts, goal in zip(data.starts, data.goals)]
    fcn, paths = walk_tasks(predictions, data.maps, tasks, cleanup, repredict, predict, views)
    return {"fcn_lengths": fcn, "astar_lengths": data.lengths[:, :k], "paths": paths}


def walk_tasks(predictions, maps, tasks, cleanup=False, repredict=0, predict=None, views=None):
    """Section 2.4's walk for each (start, goal) of ``tasks[i]`` on map i's one prediction:
    the lengths (M, k; inf where not found) and the paths. With ``views`` (V, M, n, m), each
    task's path is the chosen reading's (``repro.core.choose``), the average one more candidate."""
    fcn = np.full((len(maps), len(tasks[0]) if tasks else 0), math.inf)
    paths = []
    options = {"cleanup": cleanup, "repredict": repredict, "predictor": predict}
    for i, pairs in enumerate(tasks):
        if views is not None:
            found = [chosen_path(views[:, i], predictions[i], maps[i], s, g, **options)[0] for s, g in pairs]
        else:
            found = [reconstruct_path(predictions[i], maps[i], s, g, **options) for s, g in pairs]
        paths.append(found)
        for j, path in enumerate(found):
            if path is not None:
                fcn[i, j] = path_length(path)
    return fcn, paths


def evaluate_single(
    predict: Predictor,
    data: Dataset,
    cleanup: bool = False,
    desc: str = "",
    repredict: int = 0,
    reading=DEFAULT_READING,
) -> dict:
    """SR / OP / LR of one model on one single-path test set (``reading``: how views are read)."""
    x = encode_batch(data.maps, data.starts[:, :1], data.goals)
    predictions, views = predicted(predict, x, reading, desc)
    scored = score_paths(data, predictions, 1, cleanup, repredict, predict, views)
    summary = summarize(scored["fcn_lengths"][:, 0], scored["astar_lengths"][:, 0])
    return {"summary": summary, "predictions": predictions, **scored}


def evaluate_multi(
    predict: Predictor,
    data: Dataset,
    cleanup: bool = False,
    desc: str = "",
    repredict: int = 0,
    reading=DEFAULT_READING,
) -> dict:
    """For 1, 2, 3 searched paths: >=1 / >=2 / 3 found, and OP / LR over every searched path."""
    rows, details = {}, {}
    for k in range(1, data.starts.shape[1] + 1):
        x = encode_batch(data.maps, data.starts[:, :k], data.goals)
        predictions, views = predicted(predict, x, reading, f"{desc} {k} path(s)")
        scored = score_paths(data, predictions, k, cleanup, repredict, predict, views)
        found = np.isfinite(scored["fcn_lengths"])
        summary = summarize(scored["fcn_lengths"].ravel(), scored["astar_lengths"].ravel())
        summary.update({f"found_at_least_{j}": at_least_found(found, j) for j in range(1, k + 1)})
        rows[k] = summary
        details[k] = {"predictions": predictions, **scored}
    return {"rows": rows, "details": details}


def evaluate_goals(
    predict: Predictor,
    data: GoalSet,
    cleanup: bool = False,
    desc: str = "",
    repredict: int = 0,
    reading=DEFAULT_READING,
) -> dict:
    """The journal's one-to-many direction: for 1, 2, 3 goals in one pass, >=j found, OP / LR
    over every searched path, the share of maps with every path optimal or near it (the
    journal's "< 22% longer", ``OURS.near_optimal_ratio``), and how often the shortest path
    the network finds leads to the nearest goal."""
    rows, details = {}, {}
    for k in range(1, data.goals.shape[1] + 1):
        x = encode_batch(data.maps, data.starts[:, None], data.goals[:, :k])
        predictions, views = predicted(predict, x, reading, f"{desc} {k} goal(s)")
        tasks = [[(tuple(s), tuple(g)) for g in goals[:k]] for s, goals in zip(data.starts, data.goals)]
        fcn, paths = walk_tasks(predictions, data.maps, tasks, cleanup, repredict, predict, views)
        best = data.lengths[:, :k]
        found = np.isfinite(fcn)
        summary = summarize(fcn.ravel(), best.ravel())
        summary.update({f"found_at_least_{j}": at_least_found(found, j) for j in range(1, k + 1)})
        near = found & (fcn < OURS.near_optimal_ratio * best)
        summary["near_optimal_all"] = 100.0 * float(near.all(axis=1).mean())
        summary["nearest_right"] = 100.0 * float(np.mean(nearest_right(fcn, best)))
        rows[k] = summary
        details[k] = {"predictions": predictions, "fcn_lengths": fcn, "astar_lengths": best, "paths": paths}
    return {"rows": rows, "details": details}


def nearest_right(fcn: np.ndarray, best: np.ndarray) -> np.ndarray:
    """Per map: some path found, and the goal of the shortest one is a nearest goal by A*."""
    chosen = np.argmin(fcn, axis=1)
    picked = best[np.arange(len(best)), chosen]
    return np.isfinite(fcn).any(axis=1) & (picked <= best.min(axis=1) + OURS.length_tolerance)


def time_astar(data: Dataset) -> dict:
    """A* search time (reconstruction excluded) and path steps on every map (section 2.5)."""
    seconds, steps, expanded = [], [], []
    for i in tqdm(range(len(data)), desc="A* timing", unit="map", leave=False):
        result = astar_search(data.maps[i], tuple(data.starts[i, 0]), tuple(data.goals[i]))
        seconds.append(result.search_seconds)
        steps.append(path_steps(result.path))
        expanded.append(result.expanded)
    return {"seconds": np.array(seconds), "steps": np.array(steps), "expanded": np.array(expanded)}


def time_single_maps(predict: Predictor, data: Dataset, warmup: int = 20) -> np.ndarray:
    """Seconds per single-map prediction (batch of one), after ``warmup`` calls."""
    x = encode_batch(data.maps, data.starts[:, :1], data.goals)
    for i in range(min(warmup, len(x))):
        predict(x[i : i + 1])
    seconds = np.empty(len(x))
    for i in tqdm(range(len(x)), desc="FCN timing", unit="map", leave=False):
        clock = time.perf_counter()
        predict(x[i : i + 1])
        seconds[i] = time.perf_counter() - clock
    return seconds


def runtime_study(astar_timing: dict, fcn_seconds: np.ndarray, device: str) -> dict:
    """2nd-order fit for A*, 1st-order for the FCN (section 3), and where they cross."""
    steps = astar_timing["steps"]
    a_fit = np.polyfit(steps, astar_timing["seconds"], 2)
    f_fit = np.polyfit(steps, fcn_seconds, 1)
    return {
        "device": device,
        "threads": os.cpu_count(),
        "astar_fit": a_fit.tolist(),
        "fcn_fit": f_fit.tolist(),
        # Only where it is measured: a root of the fits past the longest test path is extrapolation.
        "crossing_steps": measured_crossing(a_fit, f_fit, steps),
        "steps_range": [int(steps.min()), int(steps.max())],
        "astar_median_ms": 1000 * float(np.median(astar_timing["seconds"])),
        "fcn_median_ms": 1000 * float(np.median(fcn_seconds)),
        "maps": len(steps),
    }


def measured_crossing(quadratic, linear, steps) -> float | None:
    """``crossing`` where it lies within the measured path lengths, else None."""
    point = crossing(quadratic, linear)
    return point if point is not None and min(steps) <= point <= max(steps) else None


def crossing(quadratic, linear) -> float | None:
    """Smallest positive path length (steps) where the quadratic fit overtakes the linear one."""
    difference = np.polysub(quadratic, linear)
    roots = [r.real for r in np.roots(difference) if abs(r.imag) < 1e-12 and r.real > 0]
    rising = [r for r in sorted(roots) if np.polyval(np.polyder(difference), r) > 0]
    return float(rising[0]) if rising else None
