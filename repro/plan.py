"""Plan on your own map: the trained FCN (sections 2.3-2.4) on any occupancy grid.

``plan(grid, starts, goal, model=...)`` predicts every start's path in one forward pass,
reconstructs and validates each, and optionally compares with A* or falls back to it. Maps past
the network's reach go through windows of the size it learnt on (``repro.core.windows``, not in
the paper): ``mode="auto"`` does so where the map's larger side passes the window. The CLI
(``python -m repro plan``) is a thin shell over it.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from repro.config import OURS, PAPER
from repro.core.astar import astar, path_length
from repro.core.grid import Movement, check_grid, check_point, encode
from repro.core.reconstruct import Predictor, reconstruct_paths
from repro.core.windows import choose_mode, plan_windows
from repro.files import InputError, sha256_file

# The shipped models: export/ in a checkout; for an installed package, export/ in the working folder.
EXPORT_DIR = next(
    (d for d in (Path(__file__).resolve().parents[1] / "export", Path("export")) if d.is_dir()),
    Path("export"),
)


@dataclass
class PathResult:
    start: tuple[int, int]
    path: list | None  # the returned path, None when not found
    source: str | None  # "fcn", "astar" (fallback) or None
    astar_length: float | None = None  # the optimum, when compared or needed for the fallback

    @property
    def found(self) -> bool:
        return self.path is not None

    @property
    def length(self) -> float | None:
        return path_length(self.path) if self.path else None

    @property
    def ratio(self) -> float | None:
        if self.path is None or not self.astar_length:
            return None
        return self.length / self.astar_length


@dataclass
class PlanResult:
    grid: np.ndarray
    goal: tuple[int, int]
    paths: list[PathResult]
    prediction: np.ndarray
    model: str
    unreachable: list = field(default_factory=list)
    seconds: dict = field(default_factory=dict)  # "predict" and "reconstruct", or "windows"
    mode: str = "single"  # "single" (section 2.4's one pass) or "windows"
    passes: int = 1  # network forward passes

    @property
    def complete(self) -> bool:
        return all(p.found for p in self.paths)

    def to_json(self) -> dict:
        return {
            "model": self.model,
            "model_sha256": sha256_file(self.model),
            "mode": self.mode,
            "passes": self.passes,
            "seconds": self.seconds,
            "shape": list(self.grid.shape),
            "goal": list(self.goal),
            "complete": self.complete,
            "paths": [
                {
                    "start": list(p.start),
                    "found": p.found,
                    "source": p.source,
                    "length": p.length,
                    "steps": len(p.path) - 1 if p.path else None,
                    "astar_length": None
                    if p.astar_length is None or math.isinf(p.astar_length)
                    else p.astar_length,
                    "ratio": p.ratio,
                    # True / False where A* ran (--compare or the fallback), None where unknown
                    "unreachable": None if p.astar_length is None else p.start in self.unreachable,
                    "path": [list(c) for c in p.path] if p.path else None,
                }
                for p in self.paths
            ],
        }


def _relative(path: Path) -> Path:
    """``path`` relative to the working folder where it lies below it (shorter in the output)."""
    try:
        return path.resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        return path


def default_model(shape, export_dir=EXPORT_DIR) -> Path:
    """The shipped model trained on the size nearest the map's larger side, as float32 TFLite.

    LiteRT starts in a fraction of a second where TensorFlow takes seconds, and float32 TFLite
    gives Keras's paths (``make parity``): the fixed-size file when the map is n x n, else the
    resizable one; the ``.keras`` file only where neither is shipped.
    """
    side = max(shape)
    export_dir = Path(export_dir)
    for n in sorted(PAPER.sizes, key=lambda n: (abs(n - side), -n)):
        names = [f"fcn_{n}_float32.tflite"] if tuple(shape) == (n, n) else []
        names += [f"fcn_{n}_float32_resizable.tflite", f"fcn_{n}.keras"]
        for name in names:
            if (export_dir / name).is_file():
                return _relative(export_dir / name)
    raise InputError(f"no shipped model fcn_{{10,15,20}} in {export_dir}; pass --model FILE")


def load_predictor(model_path, threads: int = 1) -> Predictor:
    """A ``Predictor`` for a ``.tflite`` file (LiteRT, no TensorFlow) or a ``.keras`` model."""
    model_path = Path(model_path)
    if not model_path.is_file():
        raise InputError(f"model file {model_path} does not exist")
    if model_path.suffix == ".tflite":
        from repro.core.runtime import LiteRTPlanner

        return LiteRTPlanner(model_path, num_threads=threads).predict_batch
    if model_path.suffix != ".keras":
        raise InputError(f"model file {model_path} must be a .keras or .tflite file")
    # TensorFlow loads only here: planning with a .tflite file never imports it.
    from repro.nn.model import load_model
    from repro.nn.predict import keras_predictor

    return keras_predictor(load_model(model_path))


def model_window(model_path, window: int = OURS.window) -> int:
    """The window side for ``model_path``: ``window``, or the side a fixed-size file takes."""
    model_path = Path(model_path)
    if model_path.suffix == ".tflite":
        from repro.core.runtime import LiteRTPlanner

        return LiteRTPlanner(model_path).window
    return window


# LiteRT sizes tensors with 32-bit byte counts; the float32 unfolded 3x3 x 64 input is the largest.
LITERT_TENSOR_BYTES = 2**31 - 1


def available_memory() -> int | None:
    """Bytes of memory available now (Linux ``MemAvailable``), or None where unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(shape, backend: str, available: int | None = None) -> None:
    """Refuse a map whose forward pass would not fit: in memory, or in LiteRT's tensor sizes."""
    cells = int(shape[0]) * int(shape[1])
    need = cells * dict(OURS.bytes_per_cell)[backend]
    if backend == "litert" and cells * 9 * 64 * 4 > LITERT_TENSOR_BYTES:
        raise InputError(
            f"a {shape[0]}x{shape[1]} map is too large for LiteRT: its largest tensor would pass 2 GiB "
            f"(at most {LITERT_TENSOR_BYTES // (9 * 64 * 4):,} cells)"
        )
    available = available_memory() if available is None else available
    if available is not None and need > 0.8 * available:
        raise InputError(
            f"a {shape[0]}x{shape[1]} map needs about {need / 2**30:.1f} GiB for one {backend} forward pass, "
            f"more than the {0.8 * available / 2**30:.1f} GiB free to use here"
        )


def plan(
    grid,
    starts,
    goal,
    *,
    model=None,
    cleanup=False,
    fallback=None,
    compare=False,
    repredict: int = 0,
    threads: int = 1,
    movement=Movement.PAPER,
    predictor: Predictor | None = None,
    mode: str = "auto",
    window: int | None = None,
) -> PlanResult:
    """Paths from each start to ``goal`` on ``grid`` (1 = obstacle) with one forward pass.

    ``movement`` is the diagonal rule of the walk, its validation and A*: the paper's, or
    ``"none"`` (no corner cutting, MovingAI's). ``predictor`` reuses a loaded model
    (``load_predictor``) across calls, as ``plan_scenarios`` does. ``mode``: ``"single"``
    (the paper's one pass), ``"windows"`` (``repro.core.windows``) or ``"auto"`` (windows
    where the map's larger side passes ``window``, by default ``OURS.window`` or the side a
    fixed-size model file takes).
    """
    grid = check_grid(grid)
    if not starts:
        raise InputError("give at least one start")
    starts = [check_point(grid, s, "start") for s in starts]
    goal = check_point(grid, goal, "goal")
    for s in starts:
        if s == goal:
            raise InputError(f"start {s} equals the goal")
    if fallback not in (None, "astar"):
        raise InputError(f"fallback must be 'astar', got {fallback!r}")
    if threads < 1:
        raise InputError(f"--threads must be at least 1, got {threads}")
    movement = Movement.parse(movement)
    model_path = Path(model) if model else default_model(grid.shape)
    window = window or model_window(model_path)
    if window < 2:
        raise InputError(f"--window must be at least 2 cells, got {window}")
    mode = choose_mode(mode, grid.shape, window)
    if mode == "windows" and (repredict or cleanup == "join"):
        raise InputError("--repredict and --join-cleanup work on the single pass, not with --mode windows")
    if mode == "single":
        check_memory(grid.shape, "litert" if model_path.suffix == ".tflite" else "keras")
    predictor = predictor or load_predictor(model_path, threads)
    clock = time.perf_counter()
    if mode == "windows":
        planned = plan_windows(
            grid, starts, goal, predictor, window=window, cleanup=bool(cleanup), movement=movement
        )
        found, prediction, passes = planned.paths, planned.output, planned.passes
        seconds = {"windows": time.perf_counter() - clock}
    else:
        prediction = predictor(encode(grid, starts, goal)[None])[0]
        seconds = {"predict": time.perf_counter() - clock}
        clock = time.perf_counter()
        found = reconstruct_paths(
            prediction,
            grid,
            starts,
            goal,
            cleanup=cleanup,
            repredict=repredict,
            predictor=predictor,
            movement=movement,
        )
        seconds["reconstruct"] = time.perf_counter() - clock
        passes = 1  # re-prediction passes are not counted back from the walk
    results, unreachable = [], []
    for start, path in zip(starts, found):
        result = PathResult(start, path, "fcn" if path else None)
        if compare or (fallback and path is None):
            optimum = astar(grid, start, goal, movement=movement)
            result.astar_length = path_length(optimum) if optimum else math.inf
            if optimum is None:
                unreachable.append(start)
            elif path is None and fallback:
                result.path, result.source = optimum, "astar"
        results.append(result)
    return PlanResult(grid, goal, results, prediction, str(model_path), unreachable, seconds, mode, passes)


def plan_scenarios(grid, scenarios, *, model=None, threads: int = 1, **options) -> dict:
    """Every task of a MovingAI scenario file planned on ``grid``, against the listed optimum."""
    if not scenarios:
        raise InputError("the scenario file lists no task")
    model_path = Path(model) if model else default_model(np.shape(grid))
    predictor = load_predictor(model_path, threads)
    if options.get("window") is None:  # look the model's window up once, not per task
        options["window"] = model_window(model_path)
    tasks = []
    for scenario in scenarios:
        result = plan(grid, [scenario.start], scenario.goal, model=model_path, predictor=predictor, **options)
        path = result.paths[0]
        ratio = path.length / scenario.optimal_length if path.found and scenario.optimal_length else None
        tasks.append(
            {
                "start": list(scenario.start),
                "goal": list(scenario.goal),
                "listed_optimum": scenario.optimal_length,
                "source": path.source,
                "length": path.length,
                "ratio": ratio,
                "optimal": ratio is not None and ratio <= 1 + OURS.length_tolerance,
                "mode": result.mode,
                "passes": result.passes,
            }
        )
    by_network = [t for t in tasks if t["source"] == "fcn"]
    return {
        "model": str(model_path),
        "tasks": len(tasks),
        "found_by_network": len(by_network),
        "found": sum(t["source"] is not None for t in tasks),
        "optimal_of_network_paths": sum(t["optimal"] for t in by_network),
        "mean_ratio_of_network_paths": float(np.mean([t["ratio"] for t in by_network]))
        if by_network
        else None,
        "mean_passes": float(np.mean([t["passes"] for t in tasks])),
        "paths": tasks,
    }


def scenario_summary(summary: dict) -> str:
    """One line per measure of ``plan_scenarios``."""
    network = summary["found_by_network"]
    lines = [
        f"{summary['tasks']} tasks, model {summary['model']}",
        f"found by the network: {network} ({100 * network / summary['tasks']:.1f} %)",
        f"found in all (with the fallback): {summary['found']}",
        f"network passes per task: {summary['mean_passes']:.1f} on average "
        f"(mode {summary['paths'][0]['mode']})",
    ]
    if network:
        lines.append(
            f"optimal against the listed length: {summary['optimal_of_network_paths']} of {network} "
            "network paths "
            f"({100 * summary['optimal_of_network_paths'] / network:.1f} %), "
            f"mean length ratio {summary['mean_ratio_of_network_paths']:.3f}"
        )
    return "\n".join(lines)
