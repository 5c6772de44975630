"""Symmetric views past the window (``make bench-views``; issue 54, not in the paper).

Windows mode (``repro.core.windows``) on maps past the network's reach, plan's default model
(the general model where shipped, else ``fcn_20``) under LiteRT, one thread, three readings side
by side on the same tasks:

- one view (the paper's);
- 8 views averaged (``--views mean``), every window's output the average of its eight views;
- 8 views chosen (``--views best``): the whole one-view plan on each of the map's eight turns
  and mirrors, turned back, then the averaged plan, the shortest path kept
  (``repro.core.choose.chosen_plans``: up to nine plans a task).

Choosing leg by leg instead (each window's leg walked on each view's output and the average)
was measured at commit c1dd709 and dropped: no shorter than one view (REPRODUCTION.md).

Maps: the paper's 20x20 test maps in one pass (``fcn_20``, 200 maps: what choosing costs
where it stops at view 0, whose walk at the octile distance no view can beat), the families'
target one (density 0.2-0.3, opposite corners) at 64 x 64, and the MovingAI city map
``Boston_0_256.map`` (no scenario file: far-apart tasks, at least half the map apart, drawn in
its largest region, judged against pure-Python A*, its rule: no corner cutting).
Columns as ``make bench-scale``'s. A benchmark: it prints figures and asserts nothing.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from repro.api import default_model
from repro.bench.scale import TARGET_FAMILY, scale_table, score
from repro.core.astar import astar, path_length, reachable
from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import Counted
from repro.core.runtime import LiteRTPredictor
from repro.data import worlds
from repro.data.dataset import test_split
from repro.data.grids import sample_pair
from repro.data.mapio import read_map
from repro.files import InputError
from repro.registry import find

BOSTON = Path("../shared/benchmarks/movingai/Boston_0_256.map")
SEED = 54  # the tasks: the family's draws and Boston's pairs
VIEWS = 8
READINGS = ("1 view", "8 views averaged", "8 views chosen")


def largest_region(grid: np.ndarray, movement: str) -> np.ndarray:
    """The map with every free cell outside its largest connected region blocked."""
    unseen = {tuple(int(v) for v in cell) for cell in np.argwhere(grid == 0)}
    best: set = set()
    while unseen:
        region = reachable(grid, next(iter(unseen)), movement=movement)
        unseen -= region
        best = max(best, region, key=len)
    out = np.ones_like(grid)
    for cell in best:
        out[cell] = 0
    return out


def map_tasks(grid: np.ndarray, count: int, rng: np.random.Generator, movement: str) -> list:
    """``count`` tasks (map, start, goal, A* length, A* seconds) at least half the map apart in
    its largest region."""
    region = largest_region(grid, movement)
    out = []
    while len(out) < count:
        pair = sample_pair(region, rng, max(grid.shape) / 2)
        if pair is None:
            continue
        clock = time.perf_counter()
        optimum = astar(grid, *pair, movement=movement)
        out.append((grid, *pair, path_length(optimum), time.perf_counter() - clock))
    return out


def planner_of(predictor: Counted, reading: str, movement: str, mode: str = "windows") -> Planner:
    symmetries, views = {
        READINGS[0]: (1, "best"),
        READINGS[1]: (VIEWS, "mean"),
        READINGS[2]: (VIEWS, "best"),
    }[reading]
    return Planner(predictor, PlanOptions(mode=mode, movement=movement, symmetries=symmetries, views=views))


def paper_map_tasks(n: int, count: int) -> list:
    """The first ``count`` of the paper's n x n test maps as tasks, each timed by pure-Python A*."""
    data = test_split(n, limit=count)
    out = []
    for grid, starts, goal, lengths in zip(data.maps, data.starts, data.goals, data.lengths):
        clock = time.perf_counter()
        astar(grid, tuple(starts[0]), tuple(goal))
        out.append((grid, tuple(starts[0]), tuple(goal), float(lengths[0]), time.perf_counter() - clock))
    return out


def one_pass_rows(models_dir, n: int = 20, count: int = 200) -> list:
    """The single pass at the paper's largest size (fcn_{n}'s own test maps, its resizable file):
    the readings' quality and cost where choosing stops at view 0 when its walk cannot be beaten."""
    model = find(models_dir, n)
    if model is None or not model.tflite("float32_resizable").is_file():
        return []
    predictor, tasks = Counted(LiteRTPredictor(model.tflite("float32_resizable"))), paper_map_tasks(n, count)
    return [
        {
            "size": n,
            "family": f"the paper's {n}x{n} test maps, one pass",
            "planner": f"{model.name}_float32_resizable, {reading}",
            **score(planner_of(predictor, reading, "paper", "single"), tasks, f"{n} one pass: {reading}"),
        }
        for reading in READINGS
    ]


def views_rows(models_dir="export", boston=BOSTON, family_maps: int = 20, boston_tasks: int = 6) -> list:
    """Every row: the target family at 64 x 64, then Boston (where ``boston`` is a file)."""
    model = default_model((256, 256), Path(models_dir))  # past the window: its resizable file
    if not Path(model).is_file():
        raise InputError(f"{model} is absent: the views benchmark runs on plan's default model")
    predictor = Counted(LiteRTPredictor(model))
    sets = [
        (
            TARGET_FAMILY,
            64,
            "paper",
            lambda: [
                (g, s, t, path_length(p), sec)
                for g, s, t, p, sec in worlds.tasks(TARGET_FAMILY, 64, family_maps, SEED)
            ],
        )
    ]
    if Path(boston).is_file():
        sets.append(
            (
                f"MovingAI {Path(boston).name}, far-apart pairs",
                256,
                "none",
                lambda: map_tasks(read_map(boston), boston_tasks, np.random.default_rng(SEED), "none"),
            )
        )
    rows = one_pass_rows(Path(models_dir))
    for family, n, movement, draw in sets:
        tasks = draw()
        for reading in READINGS:
            planner = planner_of(predictor, reading, movement)
            rows.append(
                {
                    "size": n,
                    "family": family,
                    "planner": f"{Path(model).stem}, {reading}",
                    **score(planner, tasks, f"{n} {family}: {reading}"),
                }
            )
    return rows


def run(args) -> str:
    rows = views_rows(models_dir=args.models)
    text = scale_table(rows)
    if not Path(BOSTON).is_file():
        text += f"\n\n{BOSTON} is absent here: no Boston rows."
    return text
