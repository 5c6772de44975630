"""``make bench-scale PART=street`` (issue 64; beyond the paper): the route by true distances
on street maps, beside the maps of the other parts.

On each map, tasks at least half the map apart (Chebyshev) in its largest region, their lengths
against an independent Dijkstra (scipy's, on the grid graph of the paper's corner rule): the
MovingAI ``Boston_0_256`` city map (50 tasks), city blocks of our own making
(``repro.data.city``, 5 maps of 10 tasks), random 64 x 64 maps (density 0.2-0.3, one task a
map) and a robot's maps (``one long wall`` 600 x 600, ``rooms`` 2000 x 2000). Each map gets a
planner of its own, so its route graph is built on its first task and kept for the others.
Rows: ``plan``'s default (the general model's windows, the graph route) and the network's
pooled route it replaced (street maps and random maps only). Columns: found %, by the network %,
mean and worst length ratio, share within 2%, the graph's build ms (mean over maps), plan ms
after the build (median over tasks), pure-Python A* ms (median, the whole ``astar()`` call).
``plan``'s default runtime (``--runtime auto``: OpenVINO where it is installed and the CPU
suits it, else LiteRT) on one thread, named in the table's heading. A benchmark: it prints
figures and asserts nothing; finished rows are kept beside ``--out`` so an interrupted run
resumes.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from repro.api import default_model, open_predictor
from repro.core.astar import astar
from repro.core.planner import Planner, PlanOptions
from repro.core.windows import WindowsConfig
from repro.data import worlds
from repro.data.city import city_blocks
from repro.data.mapio import read_map
from repro.files import atomic_write_json
from repro.paper.tables import markdown_table

BOSTON = Path("../shared/benchmarks/movingai/Boston_0_256.map")
SEED = 64  # the benchmark's draws: map i of a family uses (SEED, n, i), its tasks (SEED, n, i, 1)
PLANNERS = {
    "default (graph route)": WindowsConfig(),
    "pooled route (before issue 64)": WindowsConfig(route="pooled"),
}
WITHIN = 1.02  # issue 64's share: paths within 2% of the optimum


def grid_graph(grid: np.ndarray):
    """The map's cells joined by king moves under the paper's corner rule (scipy's sparse graph)."""
    from scipy.sparse import coo_matrix

    rows, cols = grid.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    free = grid == 0
    sources, targets, weights = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = (slice(0, rows - dr), slice(max(0, -dc), cols - max(0, dc)))
        b = (slice(dr, rows), slice(max(0, dc), cols - max(0, -dc)))
        legal = free[a] & free[b]
        if dr and dc:  # refused only in the squeeze between two diagonal obstacles (section 2.2)
            legal &= ~(grid[a[0], b[1]].astype(bool) & grid[b[0], a[1]].astype(bool))
        sources.append(index[a][legal])
        targets.append(index[b][legal])
        weights.append(np.full(int(legal.sum()), math.sqrt(2) if dr and dc else 1.0))
    size = rows * cols
    return coo_matrix(
        (np.concatenate(weights), (np.concatenate(sources), np.concatenate(targets))), shape=(size, size)
    ).tocsr()


def far_tasks(grid: np.ndarray, count: int, rng: np.random.Generator) -> list:
    """``count`` (start, goal, optimum) pairs at least half the map apart in its largest region."""
    from scipy.sparse.csgraph import connected_components, dijkstra

    graph = grid_graph(grid)
    _, labels = connected_components(graph, directed=False)
    labels = np.where(grid.reshape(-1) == 0, labels, -1)
    largest = np.bincount(labels[labels >= 0]).argmax()
    cells = np.flatnonzero(labels == largest)
    cols, half = grid.shape[1], max(grid.shape) / 2
    pairs = []
    while len(pairs) < count:
        a, b = (divmod(int(v), cols) for v in rng.choice(cells, 2))
        if max(abs(a[0] - b[0]), abs(a[1] - b[1])) >= half:
            pairs.append((a, b))
    costs = dijkstra(graph, directed=False, indices=[a[0] * cols + a[1] for a, _ in pairs])
    return [(a, b, float(costs[i, b[0] * cols + b[1]])) for i, (a, b) in enumerate(pairs)]


def maps_of(family: str) -> list:
    """(map, [(start, goal, optimum), ...]) of one family of the street part."""
    if family.startswith("MovingAI"):
        grid = read_map(BOSTON)
        return [(grid, far_tasks(grid, 50, np.random.default_rng(SEED)))]
    if family.startswith("city blocks"):
        out = []
        for i in range(5):
            grid = city_blocks(256, np.random.default_rng((SEED, 256, i)))
            out.append((grid, far_tasks(grid, 10, np.random.default_rng((SEED, 256, i, 1)))))
        return out
    name, n, count = ROBOT[family] if family in ROBOT else (family, 64, 20)
    return [(g, [(s, t, far_length(g, s, t))]) for g, s, t, _, _ in worlds.tasks(name, n, count, SEED)]


FAMILIES = ("MovingAI Boston_0_256", "city blocks 256 x 256", "density 0.2-0.3, opposite corners")
ROBOT = {  # family: (worlds family, side, maps)
    "one long wall 600 x 600": ("one long wall, its gap at one end", 600, 1),
    "rooms 2000 x 2000": ("rooms, pairs >= n/2 apart", 2000, 2),
}


def row(predictor, config: WindowsConfig, maps: list, label: str) -> dict:
    """One row: every task of ``maps`` planned with default options but ``config``."""
    ratios, by_network, builds, plan_ms, astar_ms = [], 0, [], [], []
    tasks = sum(len(t) for _, t in maps)
    with tqdm(total=tasks, desc=label, leave=False, mininterval=5) as bar:
        for grid, pairs in maps:
            planner = Planner(predictor, PlanOptions(windows=config))  # a graph of its own per map
            for start, goal, optimum in pairs:
                clock = time.perf_counter()
                astar(grid, start, goal)
                astar_ms.append(1000 * (time.perf_counter() - clock))
                result = planner.plan(grid, [start], goal)
                path = result.paths[0]
                by_network += path.source == "fcn"
                ratios.append(path.length / optimum if path.found else math.inf)
                if result.seconds["graph"] > 0:
                    builds.append(1000 * result.seconds["graph"])
                plan_ms.append(1000 * (result.seconds["total"] - result.seconds["graph"]))
                bar.update()
    ratios = np.asarray(ratios)
    found = np.isfinite(ratios)
    return {
        "tasks": tasks,
        "found": 100.0 * float(found.mean()),
        "by_network": 100.0 * by_network / tasks,
        "mean": float(ratios[found].mean()) if found.any() else None,
        "worst": float(ratios[found].max()) if found.any() else None,
        "within_2": 100.0 * float((ratios <= WITHIN + 1e-12).mean()),
        "build_ms": float(np.mean(builds)) if builds else None,
        "plan_ms": float(np.median(plan_ms)),
        "astar_ms": float(np.median(astar_ms)),
    }


def far_length(grid, start, goal) -> float:
    """The optimum from ``start`` to ``goal`` by the independent Dijkstra."""
    from scipy.sparse.csgraph import dijkstra

    cols = grid.shape[1]
    return float(
        dijkstra(grid_graph(grid), directed=False, indices=start[0] * cols + start[1])[
            goal[0] * cols + goal[1]
        ]
    )


def street(models_dir="export", partial: Path | None = None) -> list:
    """Every row of the street part (``partial``: a .json keeping finished rows across runs)."""
    # plan's default: the general model, its resizable file, from models_dir
    predictor = open_predictor(default_model((0, 0), Path(models_dir)))
    key = {"model_sha256": predictor.sha256, "seed": SEED, "version": 1}
    saved = json.loads(partial.read_text()) if partial and partial.is_file() else {}
    done = saved.get("rows", {}) if saved.get("key") == key else {}
    rows = []
    families = [f for f in FAMILIES if not f.startswith("MovingAI") or BOSTON.is_file()] + list(ROBOT)
    for family in families:
        maps = None
        names = list(PLANNERS) if family in FAMILIES else list(PLANNERS)[:1]
        for name in names:
            key = f"{family}|{name}"
            if key not in done:
                maps = maps or maps_of(family)
                done[key] = {
                    "family": family,
                    "planner": name,
                    "runtime": f"{predictor.backend} {predictor.precision}",
                    **row(predictor, PLANNERS[name], maps, key),
                }
                if partial:
                    atomic_write_json(partial, {"key": key, "rows": done})
            rows.append(done[key])
    return rows


def _cell(value, form=".1f") -> str:
    return "-" if value is None else format(value, form)


def street_table(rows: list) -> str:
    """The rows as Markdown, after a line naming the runtime they ran on."""
    runtimes = sorted({r.get("runtime", "?") for r in rows})
    said = f"fcn_20_general on {', '.join(runtimes)}, one thread.\n\n"
    return said + _table(rows)


def _table(rows: list) -> str:
    header = [
        "map",
        "planner",
        "tasks",
        "found %",
        "by the network %",
        "mean ratio",
        "worst ratio",
        "within 2% %",
        "graph build ms",
        "plan ms after the build",
        "A* ms",
    ]
    body = [
        [
            r["family"],
            r["planner"],
            r["tasks"],
            _cell(r["found"]),
            _cell(r["by_network"]),
            _cell(r["mean"], ".3f"),
            _cell(r["worst"], ".3f"),
            _cell(r["within_2"]),
            _cell(r["build_ms"], ".0f"),
            _cell(r["plan_ms"], ".0f"),
            _cell(r["astar_ms"], ".0f"),
        ]
        for r in rows
    ]
    return markdown_table(header, body)
