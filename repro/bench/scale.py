"""Maps of any size (``make bench-scale``; beyond the paper, issue 18).

Per map side and family (``repro.data.worlds``), on the same tasks side by side:

- the paper's model alone: section 2.4's one pass over the whole map;
- windows (``repro.core.windows``): a coarse route, the windows between goals fixed along it
  (one batch), the second sweep and the straightening, every pass 20 x 20; where they find no
  way, the exit search's stations (``repro.core.search``), each leg the network's walk;
- windows, walk only: the same without the second sweep and the straightening (what the
  network's walks alone give), on the family of the targets and on ``arena.map``;
- windows, receding: one window at a time from where the path is (the planner before the
  batches), on the same two;
- pure-Python A*: the whole ``astar()`` call;
- on maps smaller than the window, the nearest paper model in one pass (``repro.api.paper_model``,
  mode auto: ``fcn_10`` on 10 x 10, ``fcn_15`` on 16 x 16), ``plan``'s default where the general
  model is not shipped. From the window up that default is the rows above (the 20 x 20 model,
  one pass at 20, windows past it); where the general model is shipped, ``plan``'s default is
  its windows (``repro.api.default_model``) at every size.

Columns: SR, OP (of the paths found), mean length ratio against the A* optimum (of the paths
found), the share of maps whose path the exit search's stations carried (SR less this is what
the coarse route's windows found alone), network passes and predictor calls (a batch of windows
is one call), milliseconds per plan. The MovingAI ``arena.map`` with its 130
scenarios is scored against the lengths the file lists, with its rule (no corner cutting).
All under LiteRT, one thread; every row but the nearest paper model's on ``fcn_20_float32_resizable.tflite``.
Where the general model (``fcn_20_general``, issue 29) is shipped, its one pass and its windows
on every family beside them. A benchmark: it prints
figures and asserts nothing. Finished rows are kept in a partial file beside ``--out`` so that
an interrupted run resumes.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from repro.api import paper_model
from repro.core.astar import astar, path_length
from repro.core.metrics import summarize
from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import Counted
from repro.core.runtime import LiteRTPredictor
from repro.core.windows import DEFAULT_WINDOW, WindowsConfig
from repro.data import worlds
from repro.data.mapio import read_map, read_scenarios
from repro.files import InputError, atomic_write_json, sha256_file
from repro.paper.tables import markdown_table
from repro.registry import GENERAL, Model, model_name

PAPER_MODEL = model_name(DEFAULT_WINDOW)  # the windows' size: the largest the paper trained on
GENERAL_MODEL = model_name(DEFAULT_WINDOW, GENERAL)
ARENA = Path("../shared/benchmarks/movingai/arena.map")
TARGET_FAMILY = "density 0.2-0.3, opposite corners"  # issue 18's targets are set on this one
# Each row of the 20x20 models by its name: its mode and the windows' settings (None: one pass)
ROWS = {
    "paper model alone (one pass)": None,
    "windows": WindowsConfig(),
    "windows, walk only": WindowsConfig(tighten=False, straighten=False),  # no finishing
    "windows, receding": WindowsConfig(batched=False),  # no stations: the receding window alone
}
PLANNERS = tuple(ROWS)
# the nearest paper model's rows: plan's default where the general model is not shipped
NEAREST_PLANNERS = ("plan's default (nearest model, auto)", "nearest paper model (one pass)")
# the general model's rows: its one pass and its windows, on every family
GENERAL_PLANNERS = (f"{GENERAL_MODEL} alone (one pass)", f"{GENERAL_MODEL}, windows")
SIZES = (10, 16, 20, 32, 64, 128, 256)  # below the window (the nearest paper model's rows), at it, past it
SEED = 18  # the benchmark's maps: draw i of side n uses the seed (18, n, i)
# A robot's map at full size (issue 55's targets: the long wall within 5 s, the 2000 x 2000
# rooms within 10 s, one core, default options): (family, side, maps), every planner of the
# windows beside pure-Python A*.
ROBOT_ROWS = (
    ("one long wall, its gap at one end", 600, 1),
    ("rooms, pairs >= n/2 apart", 2000, 2),
)
# --part: the families at each size, the robot's maps, both, or the street maps (repro.bench.street)
PARTS = ("all", "families", "robot", "street")


def parse_sizes(text: str) -> list[int]:
    try:
        sizes = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"--sizes must be comma-separated map sides, got {text!r}") from None
    if not sizes or min(sizes) < 2:
        raise InputError(f"--sizes must list map sides of at least 2, got {text!r}")
    return sizes


def default_maps(n: int, family: str) -> int:
    """Maps per row: 100 on the targets' family (a 99% success rate is then one miss) and to
    32 x 32; past that 50, on mazes 20, and at 256 x 256 10, where the one-pass baseline and
    A* take seconds a map and a failing window search spends its whole pass budget."""
    if family == TARGET_FAMILY and n <= 128:
        return 100
    if n <= 32:
        return 100
    if n >= 256:
        return 10
    return 20 if family.startswith("mazes") else 50


def _planner(predictors: dict, name: str, movement) -> Planner:
    """The planner of one row: the paper's one pass, windows, windows without the finishing, or
    the receding window; the general model's one pass or windows."""
    if name in NEAREST_PLANNERS:
        return Planner(predictors[NEAREST_PLANNERS[0]], PlanOptions(movement=movement))
    if name in GENERAL_PLANNERS:  # the general model's rows: the paper model's of the same setting
        predictors, name = predictors[GENERAL_MODEL], PLANNERS[GENERAL_PLANNERS.index(name)]
    else:
        predictors = predictors[PAPER_MODEL]
    config = ROWS[name]
    if config is None:
        return Planner(predictors["single"], PlanOptions(mode="single", movement=movement))
    return Planner(predictors["windows"], PlanOptions(mode="windows", movement=movement, windows=config))


def _score(predictors: dict, name: str, tasks: list, movement, label: str) -> dict:
    """One row: ``tasks`` are (map, start, goal, optimum length, A* seconds)."""
    return score(_planner(predictors, name, movement), tasks, label)


def score(planner, tasks: list, label: str) -> dict:
    """One row of ``planner`` (a ``Planner``, or what has its ``plan`` and ``predictor``) on
    ``tasks``: (map, start, goal, optimum length, A* seconds)."""
    lengths, passes, calls, seconds, searched = [], [], [], [], []
    for grid, start, goal, _, _ in tqdm(tasks, desc=label, leave=False, mininterval=5):
        before, clock = planner.predictor.calls, time.perf_counter()
        result = planner.plan(grid, [start], goal)
        seconds.append(time.perf_counter() - clock)
        passes.append(result.passes)
        searched.append(result.paths[0].searched)
        calls.append(planner.predictor.calls - before)
        lengths.append(result.paths[0].length if result.paths[0].found else np.inf)
    optima = np.array([t[3] for t in tasks], float)
    summary = summarize(lengths, optima)
    found = np.isfinite(lengths)
    # Unlike summarize's LR (non-optimal paths only), the mean ratio of every path found.
    ratios = np.asarray(lengths)[found] / optima[found]
    return {
        "maps": len(tasks),
        "SR": summary["sr"],
        "OP": summary["op"] if summary["found"] else None,
        "LR": float(np.mean(ratios)) if ratios.size else None,
        "searched": 100.0 * float(np.mean(searched)),
        "passes": float(np.mean(passes)),
        "calls": float(np.mean(calls)),
        "ms": 1000.0 * float(np.mean(seconds)),
        "astar_ms": 1000.0 * float(np.mean([t[4] for t in tasks])),
    }


def family_tasks(family: str, n: int, count: int) -> list:
    """The benchmark's ``count`` tasks of one family and side, as ``score`` takes them: (map,
    start, goal, optimum length, A* seconds)."""
    drawn = worlds.tasks(family, n, count, SEED)
    return [(grid, start, goal, path_length(path), sec) for grid, start, goal, path, sec in drawn]


def arena_tasks(path: Path = ARENA) -> list:
    """The MovingAI ``arena.map`` scenarios as tasks against their listed optima (no corner cutting)."""
    grid = read_map(path)
    out = []
    for scenario in read_scenarios(Path(f"{path}.scen")).tasks:
        clock = time.perf_counter()
        astar(grid, scenario.start, scenario.goal, movement="none")
        out.append(
            (grid, scenario.start, scenario.goal, scenario.optimal_length, time.perf_counter() - clock)
        )
    return out


def scale(
    sizes=SIZES, maps=None, models_dir="export", arena=ARENA, partial=None, part="families", robot=ROBOT_ROWS
) -> list:
    """Every row of the table (``part``: of ``PARTS``); ``partial`` (a .json path) keeps finished
    rows across runs."""
    folder = Path(models_dir)
    files = {
        PAPER_MODEL: Model(PAPER_MODEL, DEFAULT_WINDOW, "", folder).tflite("float32_resizable"),
        GENERAL_MODEL: Model(GENERAL_MODEL, DEFAULT_WINDOW, GENERAL, folder).tflite("float32_resizable"),
    }
    if not files[PAPER_MODEL].is_file():
        raise InputError(
            f"{files[PAPER_MODEL]} is absent: the scale benchmark runs on the shipped {PAPER_MODEL}"
        )
    files = {name: path for name, path in files.items() if path.is_file()}
    # the nearest paper model for each side below the window (repro.api.paper_model)
    defaults = {n: paper_model((n, n), folder) for n in sizes if n < DEFAULT_WINDOW}
    general = GENERAL_PLANNERS if GENERAL_MODEL in files else ()
    nearest = NEAREST_PLANNERS[bool(general)]  # plan's default no more where the general model is
    # One interpreter per tensor shape in use: resizing one back and forth would time reallocation.
    predictors = {
        name: {"single": Counted(LiteRTPredictor(path)), "windows": Counted(LiteRTPredictor(path))}
        for name, path in files.items()
    }
    key = {
        "models_sha256": {str(path): sha256_file(path) for path in {*files.values(), *defaults.values()}},
        "seed": SEED,
        "version": 8,
    }
    done = {}
    if partial and Path(partial).is_file():
        saved = json.loads(Path(partial).read_text())
        done = saved["rows"] if saved.get("key") == key else {}
    rows = []

    def row(name: str, family: str, n, count: int, movement, tasks_of) -> None:
        ident = f"{n}|{family}|{name}|{count}"
        if ident not in done:
            label = f"{n} {family}: {name}"
            done[ident] = {
                "size": n,
                "family": family,
                "planner": name,
                **_score(predictors, name, tasks_of(), movement, label),
            }
            if partial:
                atomic_write_json(partial, {"key": key, "rows": done})
        rows.append(done[ident])

    drawn = {}  # (family, n, count) -> its tasks, drawn once for all its rows

    def tasks_of(family: str, n: int, count: int):
        def draw():
            if (family, n, count) not in drawn:
                drawn[family, n, count] = family_tasks(family, n, count)
            return drawn[family, n, count]

        return draw

    for n in sizes if part != "robot" else ():
        if n in defaults:  # opened once for the side
            predictors[NEAREST_PLANNERS[0]] = Counted(LiteRTPredictor(defaults[n]))
        for family in worlds.FAMILIES:
            count = maps or default_maps(n, family)
            names = PLANNERS if family == TARGET_FAMILY else PLANNERS[:2]
            default = (nearest,) if n in defaults else ()
            for name in (*names, *default, *general):
                row(name, family, n, count, "paper", tasks_of(family, n, count))
    for family, n, count in robot if part != "families" else ():
        for name in ("windows", *general[1:]):  # plan's default is the general model's windows
            row(name, family, n, count, "paper", tasks_of(family, n, count))
    if arena and Path(arena).is_file() and part != "robot":
        cache = {}

        def arena_of():
            cache.setdefault("tasks", arena_tasks(Path(arena)))
            return cache["tasks"]

        for name in (*PLANNERS, *general):
            row(name, "MovingAI arena.map, its scenarios", 49, 0, "none", arena_of)
    return rows


def _cell(value, digits=1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def scale_table(rows: list) -> str:
    header = ["map", "n", "planner", "maps", "SR %", "OP %", "mean LR", "by search %", "passes", "calls"]
    header.append("ms / plan")
    header.append("A* ms / plan")
    body = [
        [
            r["family"],
            r["size"],
            r["planner"],
            r["maps"],
            _cell(r["SR"]),
            _cell(r["OP"]),
            _cell(r["LR"], 3),
            _cell(r.get("searched")),
            _cell(r["passes"]),
            _cell(r.get("calls")),
            _cell(r["ms"]),
            _cell(r["astar_ms"], 2),
        ]
        for r in rows
    ]
    return markdown_table(header, body)


def _partial(args) -> Path | None:
    """Finished rows are kept beside ``--out`` until the table is written."""
    return Path(f"{args.out}.partial.json") if args.out else None


def run(args) -> str:
    if args.part == "street":
        from repro.bench.street import street, street_table

        text = street_table(street(args.models, _partial(args)))
        if not (Path("../shared/benchmarks/movingai/Boston_0_256.map")).is_file():
            text += "\n\n../shared/benchmarks/movingai/Boston_0_256.map is absent here: no MovingAI rows."
        return text
    sizes = parse_sizes(args.sizes) if args.sizes else SIZES
    if args.maps is not None and args.maps < 1:
        raise InputError(f"--maps must be at least 1, got {args.maps}")
    rows = scale(sizes=sizes, maps=args.maps, models_dir=args.models, partial=_partial(args), part=args.part)
    text = scale_table(rows)
    if args.part != "robot" and not any(r["size"] == 49 for r in rows):
        text += f"\n\n{ARENA} is absent here: no MovingAI rows."
    return text


def written(args) -> None:
    partial = _partial(args)
    if partial is not None:
        partial.unlink(missing_ok=True)  # the table is written: its rows need no keeping
