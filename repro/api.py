"""Plan on your own map: the trained FCN (sections 2.3-2.4) on any occupancy grid.

``plan(grid, starts, goal, model=...)`` opens the model once (``open_predictor``) and plans with
``repro.core.planner.Planner``, the one planner every entry point uses: one forward pass for all
starts, the walk, validation, and optionally A* to compare with or fall back to. Maps past the
network's reach go through windows of the size it learnt on (``mode="auto"``; not in the paper).
The CLI (``repro plan``) is a thin shell over it. ``default_model`` finds the shipped models,
in a checkout or in the installed package.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from repro.config import OPENVINO_PRECISIONS, OURS, PAPER, RUNTIMES
from repro.core.cpu import Cpu, read_cpu
from repro.core.grid import check_grid
from repro.core.metrics import is_optimal
from repro.core.planner import Planner, PlanOptions
from repro.core.predictor import Predictor
from repro.core.result import PlanResult
from repro.core.windows.abstract import GraphCache
from repro.files import InputError, OptionError
from repro.registry import GENERAL, Model, model_name, model_name_3d, parse_name

__all__ = [
    "EXPORT_DIR",
    "PlanResult",
    "default_model",
    "int8_planning",
    "open_model",
    "open_predictor",
    "paper_model",
    "plan",
    "plan_scenarios",
]

# The shipped models: export/ of the checkout (an editable install too); for an installed
# package, the float32 files of the paper models and the general model installed under
# sys.prefix (pyproject's data-files).
EXPORT_DIRS = (
    Path(__file__).resolve().parents[1] / "export",
    Path(sys.prefix) / "share" / "repro" / "export",
)
EXPORT_DIR = next((d for d in EXPORT_DIRS if d.is_dir()), EXPORT_DIRS[0])
# The windows' route graphs of the maps ``plan`` saw last, by their content (issue 64): a map's
# graph is built once, and each later plan on the same map reuses it. Bounded: the newest few.
ROUTE_GRAPHS = GraphCache()


def _relative(path: Path) -> Path:
    """``path`` relative to the working folder where it lies below it (shorter in the output)."""
    try:
        return path.resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        return path


def default_model(shape, export_dir=EXPORT_DIR, int8: bool = False) -> Path:
    """``plan``'s model where none is given: the general model (``fcn_20_general``, made for the
    maps a user draws; issue 29) where it is shipped, else ``paper_model``. README ("Plan on
    your own map") has the rule and the user-map suite's numbers behind it. As float32 TFLite:
    LiteRT starts in a fraction of a second where TensorFlow takes seconds, and float32 TFLite
    gives Keras's paths (``make parity``); with ``int8``, ``_shipped_file``'s int8 choice."""
    if len(shape) == 3:
        return model_3d(shape, export_dir)
    n = OURS.general_size
    general = _shipped_file(Model(model_name(n, GENERAL), n, GENERAL, Path(export_dir)), shape, int8)
    return general or paper_model(shape, export_dir, int8)


def paper_model(shape, export_dir=EXPORT_DIR, int8: bool = False) -> Path:
    """The shipped paper model trained on the size nearest the map's larger side."""
    side = max(shape)
    export_dir = Path(export_dir)
    for n in sorted(PAPER.sizes, key=lambda n: (abs(n - side), -n)):
        path = _shipped_file(Model(model_name(n), n, "", export_dir), shape, int8)
        if path is not None:
            return path
    names = ", ".join(model_name(n) for n in PAPER.sizes)
    raise InputError(f"no shipped model ({names}) in {export_dir}; pass --model FILE")


def model_3d(shape, export_dir=EXPORT_DIR) -> Path:
    """The shipped 3D model (``fcn3d_10``, issue 56): its fixed file for its own size, else the
    resizable one."""
    n = PAPER.size_3d
    path = _shipped_file(Model(model_name_3d(n), n, "_3d", Path(export_dir)), shape)
    if path is None:
        raise InputError(f"no shipped 3D model ({model_name_3d(n)}) in {export_dir}; pass --model FILE")
    return path


def resolve_model(model, shape=None, export_dir=EXPORT_DIR, int8: bool = False) -> Path:
    """A model file as given, where it exists; else a shipped model by its name (``fcn_10``,
    ``fcn_20_general``: the file ``plan`` would pick for a map of ``shape``, the resizable float32
    one where no shape is given; with ``int8``, ``_shipped_file``'s) or by its file name
    (``export/fcn_10_float32.tflite`` from any folder, in the base install too); else one line
    saying where the shipped ones are."""
    path = Path(model)
    if path.is_file() or path.is_dir():
        return path  # a folder is refused by open_predictor, in its own words
    export_dir = Path(export_dir)
    parsed = parse_name(str(model))
    if parsed is not None:
        found = _shipped_file(Model(str(model), parsed[0], parsed[1], export_dir), shape or (0, 0), int8)
        if found is not None:
            return found
    if path.name and (export_dir / path.name).is_file() and path.suffix in (".tflite", ".keras"):
        return _relative(export_dir / path.name)
    shipped = sorted({p.name.split("_float32")[0] for p in export_dir.glob("fcn*_float32*.tflite")})
    names = f": {', '.join(shipped)} (give one by name)" if shipped else ""
    raise InputError(f"model file {model} does not exist; the shipped models are in {export_dir}{names}")


def _shipped_file(model: Model, shape, int8: bool = False) -> Path | None:
    """The model's fixed-size float32 file where the map is its size (its int8 file first, with
    ``int8``), else the resizable float32 one; the ``.keras`` file only where neither is shipped;
    None where none is."""
    own = tuple(shape) == (model.size,) * max(2, len(shape))
    variants = [*(["int8"] if int8 and own else []), *(["float32"] if own else []), "float32_resizable"]
    for path in [*(model.tflite(v) for v in variants), model.keras]:
        if path.is_file():
            return _relative(path)
    return None


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity where the system says it, else all)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def int8_planning(runtime: str = "auto", precision: str = "auto", cpu: Cpu | None = None) -> bool:
    """Whether ``--runtime auto`` plans a shipped model's map of its own size with its int8 file:
    on a CPU with VNNI and no AMX, while ``OURS.int8_on_vnni`` (its comment has the measurements).
    A file given by its path runs as it is; ``--precision`` asks for OpenVINO's float arithmetic."""
    if runtime != "auto" or precision != "auto" or not OURS.int8_on_vnni:
        return False
    cpu = cpu or read_cpu()
    return cpu.vnni and not cpu.amx


def choose_runtime(runtime: str, model_path) -> str:
    """``litert`` or ``openvino`` for a ``.tflite`` file; ``auto`` by README's rule: OpenVINO in
    bfloat16 for a float 2D file where OpenVINO is installed and the CPU has bfloat16 units (AMX or
    AVX-512 BF16), else LiteRT (the int8 file, a 3D file, every other CPU)."""
    if runtime not in RUNTIMES:
        raise OptionError("runtime", f"must be one of {', '.join(RUNTIMES)}, got {runtime!r}")
    if runtime != "auto":
        return runtime
    from repro.core import openvino_runtime
    from repro.core.runtime import LiteRTPredictor

    if OURS.openvino_bf16_default and openvino_runtime.installed() and openvino_runtime.cpu_has_bf16():
        facts = LiteRTPredictor(model_path)
        # int8 runs faster on LiteRT (README); OpenVINO reads no 3D file (no CONV_3D_TRANSPOSE)
        if facts.precision == "f32" and len(facts.input["shape"]) == 4:
            return "openvino"
    return "litert"


def open_predictor(model_path, threads: int = 1, runtime: str = "auto", precision: str = "auto") -> Predictor:
    """A ``.tflite`` file (LiteRT or OpenVINO: ``choose_runtime``; no TensorFlow) or a ``.keras``
    model, opened once. ``precision`` is OpenVINO's (``f32``, ``bf16``; ``auto``: bf16 where the
    CPU has it); LiteRT and Keras compute as the file says."""
    model_path = resolve_model(model_path)
    if threads < 1:
        raise OptionError("threads", f"must be at least 1, got {threads}")
    if threads > usable_cpus():  # more threads than CPUs never runs faster, and LiteRT crashes on 100000
        raise InputError(
            f"--threads must be at most {usable_cpus()}, the CPUs this process may use, got {threads}"
        )
    if precision not in OPENVINO_PRECISIONS:
        raise OptionError("precision", f"must be one of {', '.join(OPENVINO_PRECISIONS)}, got {precision!r}")
    if not model_path.is_file():
        raise InputError(f"model file {model_path} does not exist")
    if model_path.suffix == ".tflite":
        if choose_runtime(runtime, model_path) == "openvino":
            from repro.core.openvino_runtime import OpenVINOPredictor

            return OpenVINOPredictor(model_path, num_threads=threads, precision=precision)
        if precision != "auto":
            raise InputError("--precision is OpenVINO's: give it with --runtime openvino")
        from repro.core.runtime import LiteRTPredictor

        return LiteRTPredictor(model_path, num_threads=threads)
    if model_path.suffix != ".keras":
        raise InputError(f"model file {model_path} must be a .keras or .tflite file")
    if runtime not in ("auto", "keras") or precision != "auto":
        raise InputError(
            "--runtime and --precision choose how a .tflite file runs; a .keras model runs in Keras"
        )
    # TensorFlow loads only here: planning with a .tflite file never imports it.
    from repro.nn.model import load_model
    from repro.nn.predict import KerasPredictor

    return KerasPredictor(load_model(model_path), path=model_path)


def open_model(model=None, shape=(0, 0), threads: int = 1, runtime: str = "auto", precision: str = "auto"):
    """The one way a model is opened to plan (``plan``, ``plan_scenarios``, the ROS node): the
    file or shipped name given, else the default for a map of ``shape`` ((0, 0): any shape, the
    resizable file), as a ``Predictor``. A shipped model plans a map of its own size from its
    int8 file where ``int8_planning`` says so."""
    int8 = int8_planning(runtime, precision)
    path = resolve_model(model, shape, int8=int8) if model else default_model(shape, int8=int8)
    return open_predictor(path, threads, runtime, precision)


def plan(
    grid,
    starts,
    goal,
    *,
    model=None,
    predictor: Predictor | None = None,
    threads: int = 1,
    runtime: str = "auto",
    precision: str = "auto",
    world: bool = False,
    geometry=None,
    **options,
) -> PlanResult:
    """Paths from each start to ``goal`` on ``grid`` (1 = obstacle) with one forward pass.

    ``options`` are ``repro.core.planner.PlanOptions``'s: ``mode`` (``"auto"``, ``"single"``,
    ``"windows"``), ``window``, ``cleanup`` (``"none"``, ``"path"``, ``"join"``, or a bool),
    ``repredict``, ``fallback`` (``"astar"``), ``compare``, ``movement`` (``"paper"`` or
    ``"none"``: no corner cutting), ``symmetries`` (1, 4 or 8 views) and ``views`` (``"best"``:
    the shortest legal path of each view's walk and the average's, in windows mode of each view's
    whole plan and the averaged plan; ``"mean"``: the average's walk alone; ``repro.core.choose``).
    ``predictor`` reuses a model opened by ``open_predictor``; else ``model`` (a file) or the
    shipped default is opened, on ``runtime`` (``"auto"``, ``"litert"``, ``"openvino"``) at
    ``precision`` (OpenVINO's).
    ``goal`` may be a list of goals with one start (one path to each, shortest first).
    A map with a ``geometry`` (a ``repro.core.world.MapGeometry``: ``read_map`` of a ROS YAML map
    gives one, or pass it) puts each path in metres too (``path_world`` in the JSON); with
    ``world=True`` the starts and goals are (x, y) in metres of that map's frame.
    """
    planner_options = PlanOptions(**options)  # checked before any model is opened
    geometry = geometry if geometry is not None else getattr(grid, "geometry", None)
    if world:
        starts, goal = world_points(geometry, starts, goal)
    if predictor is None:
        shape = check_grid(grid).shape
        predictor = open_model(model, shape, threads, runtime, precision)
    result = Planner(predictor, planner_options, graphs=ROUTE_GRAPHS).plan(grid, starts, goal)
    if geometry is not None:
        unknown = getattr(grid, "unknown", None)
        result.geometry = geometry
        result.unknown_cells = int(unknown.sum()) if unknown is not None else None
        result.unknown_as = getattr(grid, "unknown_as", None)
    return result


def world_points(geometry, starts, goal):
    """(x, y) points in metres as the cells that hold them, by the map's ``geometry``."""
    if geometry is None:
        raise InputError("points in metres need a map with a resolution and an origin (a ROS YAML map)")

    def cell(point, name):
        try:
            x, y = (float(v) for v in point)
        except (TypeError, ValueError):
            raise InputError(f"{name} in metres must be an (x, y) pair of numbers, got {point!r}") from None
        return geometry.to_cell(x, y, name)

    goals = goal if np.ndim(goal) == 2 else [goal]
    cells = [cell(g, "goal") for g in goals]
    return [cell(s, "start") for s in starts], (cells if np.ndim(goal) == 2 else cells[0])


def plan_scenarios(
    grid, scenarios, *, model=None, threads: int = 1, runtime="auto", precision="auto", **options
) -> dict:
    """Every task of a MovingAI scenario file planned on ``grid``, against the listed optimum."""
    if not scenarios:
        raise InputError("the scenario file lists no task")
    options = PlanOptions(**options)
    planner = Planner(open_model(model, check_grid(grid).shape, threads, runtime, precision), options)
    graph = planner.prepare(grid)  # the map's route graph, once for every task (None: not needed)
    tasks = []
    for scenario in scenarios:
        result = planner.plan(grid, [scenario.start], scenario.goal)
        path = result.paths[0]
        ratio = None
        if path.found:  # a listed 0 is a start on its goal (read_scenarios refuses any other)
            ratio = path.length / scenario.optimal_length if scenario.optimal_length else 1.0
        tasks.append(
            {
                "start": list(scenario.start),
                "goal": list(scenario.goal),
                "listed_optimum": scenario.optimal_length,
                "source": path.source,
                "length": path.length,
                "ratio": ratio,
                "optimal": path.found and bool(is_optimal(path.length, scenario.optimal_length)),
                "mode": result.mode,
                "passes": result.passes,
            }
        )
    # a task whose start is its goal needs no network and counts as found by it (a zero-length path)
    by_network = [t for t in tasks if t["source"] in ("fcn", "trivial")]
    return {
        "model": planner.predictor.name,
        "model_sha256": planner.predictor.sha256,
        "runtime": planner.predictor.backend,
        "precision": planner.predictor.precision,
        "tasks": len(tasks),
        "found_by_network": len(by_network),
        "found": sum(t["source"] is not None for t in tasks),
        "optimal_of_network_paths": sum(t["optimal"] for t in by_network),
        "mean_ratio_of_network_paths": float(np.mean([t["ratio"] for t in by_network]))
        if by_network
        else None,
        "mean_passes": float(np.mean([t["passes"] for t in tasks])),
        "movement": planner.options.movement.value,
        # the windows' route graph of the map, built once before the first task (issue 64)
        "graph_seconds": graph.seconds if graph is not None else None,
        "fallback": planner.options.fallback,
        "paths": tasks,
    }


def scenario_summary(summary: dict) -> str:
    """One line per measure of ``plan_scenarios``."""
    network = summary["found_by_network"]
    rule = summary["movement"]
    lines = [
        f"{summary['tasks']} tasks, model {summary['model']}, corner rule {rule}"
        + (" (as MovingAI's listed optima)" if rule == "none" else " (MovingAI's optima assume none)"),
        f"found by the network: {network} ({100 * network / summary['tasks']:.1f} %)",
    ]
    if summary["fallback"]:
        lines.append(f"found in all (with the {summary['fallback']} fallback): {summary['found']}")
    mode = summary["paths"][0]["mode"]
    lines.append(f"network passes per task: {summary['mean_passes']:.1f} on average (mode {mode})")
    if summary.get("graph_seconds") is not None:
        lines.append(
            f"route graph of the map: built once, in {summary['graph_seconds']:.2f} s, for every task"
        )
    if network:
        lines.append(
            f"optimal against the listed length: {summary['optimal_of_network_paths']} of {network} "
            "network paths "
            f"({100 * summary['optimal_of_network_paths'] / network:.1f} %), "
            f"mean length ratio {summary['mean_ratio_of_network_paths']:.3f}"
        )
    return "\n".join(lines)
