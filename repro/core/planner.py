"""The one planner: section 2.4's walk on the network's output, for every entry point and both
dimensions (2D maps, and the journal version's 3D mazes, through the same code).

``Planner(predictor, PlanOptions(...)).plan(grid, starts, goal)`` holds everything between a map
and its paths: the mode (section 2.4's single pass, or the windows of ``repro.core.windows`` on
maps past the network's reach; not in the paper), the walk and its clean-up, re-prediction
(section 4's proposal), averaging over symmetric views (``repro.core.views``; not in the paper),
validation, the A* comparison and fallback. It returns one ``PlanResult``. ``repro.api.plan``,
the CLI, the scenario runner and the benchmarks all plan through it, on LiteRT or Keras alike.
numpy only: it runs on a device beside LiteRT.
"""

from __future__ import annotations

import math
import time
from dataclasses import InitVar, dataclass, field, replace

import numpy as np

from repro.config import SYMMETRY_COUNTS
from repro.core.astar import astar, path_length, reachable
from repro.core.budget import CANCELLED, DEFAULT_BUDGET, Budget, Budgeted, OverBudget, running
from repro.core.choose import DEFAULT_READING, check_reading, chosen_path, chosen_plans, unbeatable
from repro.core.grid import Movement, check_grid, check_point, check_points, dims_of, encode
from repro.core.predictor import Counted, Padded, Predictor, as_predictor
from repro.core.reconstruct import Cleanup, check_reconstruction, reconstruct_path
from repro.core.result import PathResult, PlanResult
from repro.core.views import Views
from repro.core.windows import WindowsConfig, choose_mode, plan_windows
from repro.core.windows.abstract import GraphCache, RouteGraph, cluster_side
from repro.files import InputError, OptionError

TRIVIAL = "trivial"  # the source of a start that is the goal: a zero-length path, no network needed


@dataclass(frozen=True)
class PlanOptions:
    """How to plan; every field is checked (and names parsed) once, here."""

    mode: str = "auto"  # "single" (the paper), "windows" (our choice), "auto": windows past the
    # window, and at every size for a model whose sidecar says so (Predictor.windows_everywhere)
    # --window: the windows' side, kept in ``windows.window`` alone (None: the predictor's window)
    window: InitVar[int | None] = None
    cleanup: Cleanup = Cleanup.NONE  # section 2.4's walk as it is, or a clean-up (repro.core.reconstruct)
    repredict: int = 0  # section 4's proposal: rounds of prediction between stuck ends
    fallback: str | None = None  # "astar": A*'s path where the network's is not found
    compare: bool = False  # add A*'s optimum and the length ratio
    movement: Movement = Movement.PAPER  # the corner rule of the walk, its validation and A*
    symmetries: int = 1  # 1: the paper's one view; 4 or 8 views (not in the paper)
    # how the views are read (repro.core.choose): "best", the shortest legal path of each view's
    # walk and the average's; "mean", the average's walk alone. Windows read the average.
    views: str = DEFAULT_READING
    windows: WindowsConfig = field(default_factory=WindowsConfig)  # every setting of the windows
    # seconds a plan may take (None: no bound); past them its fallback answers (repro.core.budget)
    budget: float | None = DEFAULT_BUDGET

    def __post_init__(self, window):
        set_ = object.__setattr__  # frozen: the parsed values replace the given ones
        set_(self, "cleanup", check_reconstruction(self.cleanup, self.repredict))
        set_(self, "movement", Movement.parse(self.movement))
        if not isinstance(self.windows, WindowsConfig):
            raise InputError(f"windows must be a WindowsConfig, got {type(self.windows).__name__}")
        if window is not None:  # checked by the windows' own rule (WindowsConfig.min_window)
            set_(self, "windows", replace(self.windows, window=int(window)))
        choose_mode(self.mode, (1, 1), 2)  # refuses an unknown mode
        if self.fallback not in (None, "astar"):
            raise InputError(f"fallback must be 'astar', got {self.fallback!r}")
        check_reading(self.views)
        if self.budget is not None and not (isinstance(self.budget, int | float) and self.budget > 0):
            raise OptionError("budget", f"must be a positive number of seconds, got {self.budget!r}")
        if self.symmetries not in SYMMETRY_COUNTS:
            names = ", ".join(map(str, SYMMETRY_COUNTS))
            raise OptionError("symmetries", f"must be one of {names}, got {self.symmetries}")


@dataclass
class Routed:
    """What windows mode says of its routes, beside the paths: each task's route source, the ends
    the route graph found cut off (None where no graph was asked), the graph's build seconds."""

    routes: dict = field(default_factory=dict)
    cut_off: set | None = None
    graph_seconds: float = 0.0


def check_dimension(predictor: Predictor, grid) -> None:
    """A model of the other dimension is one line, before any pass: the model's dimension
    (``Predictor.dims``, read when its file opened) and the map's, and what would plan it."""
    dims = dims_of(grid)
    if predictor.dims is None or predictor.dims == dims or dims not in (2, 3):
        return
    layouts = {2: "(row, col)", 3: "(z, row, col)"}
    other = "a 3D model such as fcn3d_10" if dims == 3 else "a 2D model such as fcn_20_general"
    raise InputError(
        f"{predictor.name} plans {predictor.dims}D maps {layouts[predictor.dims]}, and this map is "
        f"{dims}D {tuple(np.shape(grid))}: plan it with {other}"
    )


def as_goals(grid: np.ndarray, goal) -> list:
    """``goal`` (one ``(row, col)`` or a list of them) as a checked list of points."""
    many = np.ndim(goal) == 2 or (
        isinstance(goal, (list, tuple))
        and goal
        and all(isinstance(g, (list, tuple, np.ndarray)) for g in goal)
    )
    goals = [check_point(grid, g, "goal") for g in goal] if many else [check_point(grid, goal, "goal")]
    if not goals:
        raise InputError("give at least one goal")
    return goals


class Planner:
    """Paths on any map with one predictor and one set of options."""

    def __init__(
        self, predictor: Predictor, options: PlanOptions | None = None, graphs: GraphCache | None = None
    ):
        self.predictor = as_predictor(predictor)
        self.options = options or PlanOptions()
        # the route graphs of recent maps (windows' graph route), built once a map, reused after
        self.graphs = graphs if graphs is not None else GraphCache()
        self.window = self.options.windows.window or self.predictor.window
        if self.predictor.map_shape is not None and self.window > self.predictor.window:
            raise InputError(
                f"--window {self.window}: {self.predictor.name} takes maps of at most "
                f"{self.predictor.window} cells a side, so its windows are at most that"
            )
        # a fixed-size file plans smaller maps padded with obstacles, in one pass as in windows
        self.views = Views(Budgeted(Padded(self.predictor)), self.options.symmetries)
        self.one_view = Views(Budgeted(Padded(self.predictor)), 1)  # windows' chosen reading
        self.cancel = None  # a threading.Event another thread may set: the plan ends at its next pass

    def prepare(self, grid) -> RouteGraph | None:
        """The map's route graph (``repro.core.windows.abstract``), built now and kept in
        ``graphs`` where this planner's plans on the map will use one (windows mode, a map past
        the window, the graph route); None where they will not. For a map that has just arrived
        (the ROS node), or before many plans on one map: every later plan on it reuses the graph."""
        grid = check_grid(grid)
        config = self.options.windows
        window = self.window_for(grid.shape)
        if self.mode_for(grid.shape) != "windows" or config.route != "graph" or max(grid.shape) <= window:
            return None
        return self.graphs.get(grid, config.cluster or cluster_side(window), self.options.movement)[0]

    def window_for(self, shape) -> int:
        """The window side on a map of ``shape``: the one asked for, but no larger than the map's
        larger side or the predictor's own window, whichever is larger (a wider window only
        pads the map with obstacles, at the cost of its cells)."""
        return min(self.window, max(*shape, self.predictor.window))

    def mode_for(self, shape) -> str:
        """The mode a map of ``shape`` is planned in: ``"single"`` or ``"windows"``. A 3D map is
        planned in one pass (a resizable file at any size): windows are 2D's."""
        if len(shape) == 3:
            if self.options.mode == "windows":
                raise OptionError("mode", "windows does not apply to a 3D map: it is planned in one pass")
            if self.options.windows.window is not None:
                raise OptionError(
                    "window",
                    f"{self.options.windows.window} does not apply to a 3D map: it is planned in one pass",
                )
            return "single"
        everywhere = self.predictor.windows_everywhere
        mode = choose_mode(self.options.mode, shape, self.window, everywhere)
        options = self.options
        if mode == "windows" and (options.repredict or options.cleanup is Cleanup.JOIN):
            given = "--repredict" if options.repredict else "--join-cleanup"
            why = "with --mode windows"
            if options.mode == "auto":
                why = (
                    f"its larger side passes the window of {self.window} cells (mode auto)"
                    if max(shape) > self.window
                    else "the general model plans through windows at every size (mode auto)"
                )
            raise InputError(
                f"{given} works on the single pass, and this {shape[0]}x{shape[1]} map is planned with "
                f"windows: {why}; pass --mode single to plan it in one pass"
            )
        return mode

    def plan(self, grid, starts, goal) -> PlanResult:
        """Paths from each start to ``goal`` on ``grid`` (1 = obstacle).

        ``goal`` may be several goals with one start (the journal's other direction, not in this
        paper): every goal in the goal channel of one pass, one path per goal, shortest first."""
        options = self.options
        check_dimension(self.predictor, grid)
        grid = check_grid(grid)  # (row, col) or (z, row, col): one planner for both (issue 65)
        starts = check_points(grid, starts, "start")
        goals = as_goals(grid, goal)
        if len(goals) > 1 and len(starts) > 1:
            raise InputError(
                f"give several starts with one goal, or one start with several goals, not {len(starts)} "
                f"starts and {len(goals)} goals: the method does not say which start serves which goal"
            )
        tasks = [(s, goals[0]) for s in starts] if len(goals) == 1 else [(starts[0], g) for g in goals]
        mode = self.mode_for(grid.shape)
        walked = list(dict.fromkeys(t for t in tasks if t[0] != t[1]))
        counted = Counted(self.views)
        clock = time.perf_counter()
        prediction, found, searched, winners = np.zeros(grid.shape, np.float32), {}, set(), {}
        stopped, routed = None, Routed()
        budget = Budget(options.budget, self.cancel)  # the whole call's: A* after the network too
        if walked:
            try:
                with running(budget):
                    prediction, found, searched, winners = self._walk(grid, walked, counted, mode, routed)
            except OverBudget as error:  # every path of the plan is the fallback's, or none
                stopped, found = str(error), dict.fromkeys(walked)
        cut_off = set()
        if routed.cut_off is not None:  # the route graph knows the map's components: no flood
            cut_off = routed.cut_off
        elif any(path is None for path in found.values()) and not options.compare and stopped is None:
            # Whether a missed end could reach the other at all: one flood from the shared end.
            shared = goals[0] if len(goals) == 1 else starts[0]
            ends = {t[0] if len(goals) == 1 else t[1] for t in walked}
            cut_off = ends - reachable(grid, shared, movement=options.movement)
        cancelled = stopped == CANCELLED  # no A* either: whoever cancelled waits for no path
        with running(budget):
            results = [self._result(grid, task, found, cut_off, len(goals) > 1, cancelled) for task in tasks]
        total = time.perf_counter() - clock  # the call's wall time, A* included (issue 65)
        # "graph": the windows' route graph built by this call (0: none needed, or kept from before)
        seconds = {
            "predict": counted.seconds,
            "reconstruct": total - counted.seconds - routed.graph_seconds,
            "graph": routed.graph_seconds,
            "total": total,
        }
        for task, result in zip(tasks, results, strict=True):
            result.searched = task in searched
            result.reason = (stopped or result.reason) if task in found else None
            result.view = winners.get(task) if result.source == "fcn" else None
            result.route = routed.routes.get(task) if result.source == "fcn" else None
        if len(goals) > 1:  # which goal is reached first: the paths by length, not found last
            results.sort(key=lambda r: math.inf if r.length is None else r.length)
        return PlanResult(
            grid=grid,
            goal=goals[0] if len(goals) == 1 else None,
            paths=results,
            prediction=prediction,
            model=self.predictor.name,
            model_sha256=self.predictor.sha256,
            seconds=seconds,
            mode=mode,
            passes=counted.maps,
            symmetries=options.symmetries,
            views=self.reading(),
            goals=goals,
            runtime=self.predictor.backend,
            precision=self.predictor.precision,
        )

    def reading(self) -> str | None:
        """How this plan reads its views: "best" or "mean" (windows choose whole plans); None for one view."""
        if self.options.symmetries == 1:
            return None
        return self.options.views

    def _walk(self, grid, tasks, counted, mode, routed) -> tuple[np.ndarray, dict, set, dict]:
        """The output, the walked path (or None) of each (start, goal) task, the tasks whose
        stations came from the windows' exit search, and each task's winning view (chosen reading)."""
        options = self.options
        starts = list(dict.fromkeys(t[0] for t in tasks))
        goals = list(dict.fromkeys(t[1] for t in tasks))
        if mode == "windows":
            return self._windows(grid, starts, goals, counted, routed)
        x = encode(grid, starts, goals)[None]
        kwargs = {"cleanup": options.cleanup, "repredict": options.repredict, "movement": options.movement}
        if self.reading() == "best":
            # view 0 first: where its walk of every task is at the octile distance, no view can
            # beat it and it wins the tie, so the other views are never predicted (exact)
            first = counted.each_view(x, [0])[:, 0]
            walked = {t: reconstruct_path(first[0], grid, *t, predictor=counted, **kwargs) for t in tasks}
            if all(unbeatable(path, *t) for t, path in walked.items()):
                return first[0], walked, set(), dict.fromkeys(tasks, 0)
            rest = counted.each_view(x, range(1, options.symmetries))[:, 0]
            outputs = np.concatenate([first, rest])
            prediction = np.mean(outputs, axis=0, dtype=np.float64).astype(np.float32)
            chosen = {
                t: chosen_path(outputs, prediction, grid, *t, predictor=counted, **kwargs) for t in tasks
            }
            return (
                prediction,
                {t: c[0] for t, c in chosen.items()},
                set(),
                {t: c[1] for t, c in chosen.items()},
            )
        prediction = counted(x)[0]
        paths = {
            (s, g): reconstruct_path(prediction, grid, s, g, predictor=counted, **kwargs) for s, g in tasks
        }
        return prediction, paths, set(), {}

    def _windows(self, grid, starts, goals, counted, routed) -> tuple[np.ndarray, dict, set, dict]:
        """``_walk`` in windows mode (``repro.core.windows``); the chosen reading of views there
        chooses among whole plans (``repro.core.choose.chosen_plans``)."""
        options = self.options
        # The windows pose their own one-goal tasks: several goals are planned from each
        # goal to the start and turned round (a step is legal both ways, so is the path).
        reverse = len(goals) > 1
        ends, target = (goals, starts[0]) if reverse else (starts, goals[0])

        def windows(predictor):
            return lambda grid, ends, target: plan_windows(
                grid,
                ends,
                target,
                predictor,
                window=self.window_for(grid.shape),
                config=options.windows,
                cleanup=options.cleanup,
                movement=options.movement,
                graphs=self.graphs,
            )

        winners = [None] * len(ends)
        if self.reading() == "best":  # whole plans in each view, then the averaged one
            one = Counted(self.one_view)
            try:
                planned, winners = chosen_plans(
                    windows(one), grid, ends, target, options.symmetries, windows(counted)
                )
            finally:  # a plan stopped by its budget still says the passes it made (issue 66)
                counted.add(one)
        else:
            planned = windows(counted)(grid, ends, target)
        paths = [p[::-1] if p and reverse else p for p in planned.paths]
        keys = [(target, e) if reverse else (e, target) for e in ends]
        routed.routes = dict(zip(keys, planned.routes or [None] * len(keys), strict=True))
        routed.graph_seconds = planned.graph_seconds
        if planned.unreachable:  # the graph was asked: it knows the map's components
            routed.cut_off = {key[1] if reverse else key[0] for key, u in zip(keys, planned.unreachable) if u}
        searched = {key for key, flag in zip(keys, planned.searched, strict=True) if flag}
        return planned.output, dict(zip(keys, paths, strict=True)), searched, dict(zip(keys, winners))

    def _result(self, grid, task, found, cut_off, by_goal, cancelled=False) -> PathResult:
        """One task's ``PathResult``: its path, and A*'s optimum where compared or for a fallback."""
        options = self.options
        start, goal = task
        if start == goal:
            return PathResult(start, [start], TRIVIAL, 0.0 if options.compare else None, goal)
        path = found[task]
        result = PathResult(start, path, "fcn" if path else None, goal=goal)
        result.unreachable = (goal if by_goal else start) in cut_off
        if not cancelled and (options.compare or (options.fallback and path is None)):
            try:
                optimum = astar(grid, start, goal, movement=options.movement)
            except OverBudget as error:  # A* checks the plan's clock too: past it, no A* path
                result.reason = str(error)
                return result
            result.astar_length = path_length(optimum) if optimum else math.inf
            result.unreachable = optimum is None
            if path is None and optimum is not None and options.fallback:
                result.path, result.source = optimum, "astar"
        return result
