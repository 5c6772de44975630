"""Maps past the network's reach (not in the paper): a coarse route, then windows along it.

Section 2.3's network sees 43 cells (20 convolutions of 3x3 and the 3x3 head) and learnt on maps
of at most 20 x 20; on larger maps its single pass breaks (issue 18's table). Here every pass
stays within a ``window`` x ``window`` map, the size it learnt on, and section 2.4's walk reads
each pass:

1. **Coarse route.** The map pooled by ``factor`` (a coarse cell is blocked when at least
   ``blocked_share`` of its cells are) is planned the same way, one pass for every start where
   it fits the window, else recursively. It says which way round the large obstacles to go.
2. **Windows between stations** (``OURS.window_batched``). The window goals are fixed in
   advance along the coarse route, ``window_station_spacing`` cells apart (each the cell nearest
   its point of the route that the window joins to the one before, ``candidates``); the window
   round each pair of neighbours is predicted, all of them as one batch (then the other views of
   the legs not walked, as one batch each), and the walks are joined. From a leg no view walks,
   the receding window below takes over. A map within one window gets one shared pass.
3. **Receding window** (one at a time). From where the path is now, the pass's goal is the free
   cell nearest the point ``lookahead`` cells further along the coarse route (the real goal once
   it fits in the window with the path's end). The window is cut around both; the walk's first
   ``commit`` steps are kept and the next pass starts there. A failed walk tries the next nearest
   free cells, then half the lookahead; where all fail, that coarse cell is blocked and the route
   planned again from here.
4. **Exit search** (``OURS.window_search``). Where both find no way (a maze), the stations come
   from a search over the edges of small flooded boxes (``repro.core.search``) instead of the
   coarse route, and the network walks each leg in its window.

Every step lies inside one window, where the walk keeps to legal moves, so the joined path is
legal on the whole map; its loops are cut and it is validated like any other. The pieces: the
coarse map in ``repro.core.coarse``, one window's pass in ``repro.core.passes``, the second sweep
and straightening in ``repro.core.finishing``, the straight lines and string pulling in
``repro.core.geometry``. numpy only: it runs beside LiteRT on a device. Window maps smaller than
the window are padded with obstacles, so a fixed-size model file works as well as a resizable one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from repro.config import MODES, OURS
from repro.core.astar import path_length, reachable
from repro.core.coarse import coarse_factor, coarse_grid
from repro.core.finishing import finish
from repro.core.geometry import octile, pulled
from repro.core.grid import Movement, Point
from repro.core.passes import WindowRun, box, candidates, window_path, window_paths, window_walk
from repro.core.predictor import Predictor
from repro.core.reconstruct import Cleanup, remove_loops, remove_zigzags, rounded_corners
from repro.core.search import searched_path
from repro.files import InputError


@dataclass
class WindowPlan:
    """What ``plan_windows`` returns: a path per start (None where not found) and its cost."""

    paths: list
    passes: int = 0  # network forward passes, coarse ones included
    calls: int = 0  # predictor calls: a batch of windows is one
    output: np.ndarray | None = None  # the largest output each cell received in any fine window
    searched: list = field(default_factory=list)  # per start: its stations came from the exit search


def choose_mode(mode: str, shape, window: int, everywhere: bool = False) -> str:
    """``auto``: section 2.4's single pass on maps within the window, windows past it; windows
    at every size where ``everywhere`` (the general model: ``Predictor.windows_everywhere``)."""
    if mode not in MODES:
        raise InputError(f"--mode must be one of {', '.join(MODES)}, got {mode!r}")
    if mode == "auto":
        return "windows" if everywhere or max(shape) > window else "single"
    return mode


def _route(run: WindowRun, grid, starts, goal, blocked=()) -> list:
    """Each start's coarse route as fine points: start, coarse cell centres, goal (or None)."""
    factor = coarse_factor(grid.shape, run.window)
    coarse_starts = [(s[0] // factor, s[1] // factor) for s in starts]
    coarse_goal = (goal[0] // factor, goal[1] // factor)

    def pooled(corridors: bool) -> np.ndarray:
        coarse = coarse_grid(grid, factor, corridors=corridors)
        for cell in blocked:
            coarse[cell] = 1
        for cell in (*coarse_starts, coarse_goal):
            coarse[cell] = 0  # the ends lie in these cells, however crowded they are
        return coarse

    coarse = pooled(False)
    # Where pooling by share cuts a start off the goal (a maze's corridors are narrower than a
    # block), the passages are kept (``coarse_grid``); elsewhere they would open walls that a
    # free strip runs along. A flood, not a plan: the route is still the network's.
    if OURS.coarse_keeps_corridors and not set(coarse_starts) <= reachable(
        coarse, coarse_goal, movement=run.movement
    ):
        coarse = pooled(True)
    moving = [s for s in coarse_starts if s != coarse_goal]
    found = dict(zip(moving, _plan(run, coarse, moving, coarse_goal))) if moving else {}
    # The route only says which way round the obstacles to go: its detours would become the path's.
    found = {s: p and pulled(p, coarse) for s, p in found.items()}
    routes = []
    for start, coarse_start in zip(starts, coarse_starts):
        cells = [coarse_goal] if coarse_start == coarse_goal else found.get(coarse_start)
        if cells is None:
            routes.append(None)
            continue
        rows, cols = grid.shape
        centres = [
            (min(r * factor + factor // 2, rows - 1), min(c * factor + factor // 2, cols - 1))
            for r, c in cells
        ]
        routes.append([start, *centres[1:-1], goal])
    return routes


def _plan(run: WindowRun, grid, starts, goal) -> list:
    """Paths on ``grid``: one shared pass where it fits the window (then other views of it for
    the starts not found), else coarse to fine."""
    if max(grid.shape) <= run.window:
        paths, seen = [None] * len(starts), []
        for symmetry in OURS.window_symmetries:
            missing = [i for i, path in enumerate(paths) if path is None]
            if not missing:
                break
            prediction = run.predict(grid, [starts[i] for i in missing], goal, symmetry)
            seen.append((missing, prediction))
            for i in missing:
                paths[i] = window_walk(prediction, grid, starts[i], goal, run.movement)
            if grid is run.top:
                run.outputs.append(((0, 0), prediction))
        for missing, prediction in seen:  # every view stuck: the rounded corners (window_walk)
            for i in missing:
                paths[i] = paths[i] or window_walk(prediction, grid, starts[i], goal, run.movement, True)
        if grid is run.top and run.straighten:
            # The caller's own map fits one window: its walks get the finishing's straight lines
            # too (on open ground the network's walk wanders; a line is legal and shorter). With
            # several starts in the pass, the second sweep too: the network learnt one start a
            # map, and a walk can follow another start's trace; the sweep predicts each alone.
            sweep = len(starts) > 1
            paths = [p and finish(run, grid, p, s, goal, sweep=sweep) for p, s in zip(paths, starts)]
        return _searched(run, grid, starts, goal, paths)
    routes = _route(run, grid, starts, goal)
    # Without a coarse route, the straight line: the windows and their re-planning go round.
    walk = _batched if run.batched else _follow
    paths = [walk(run, grid, start, goal, route or [start, goal]) for start, route in zip(starts, routes)]
    return _searched(run, grid, starts, goal, paths)


def _searched(run: WindowRun, grid, starts, goal: Point, paths: list) -> list:
    """On the caller's map, each path not found there taken from the exit search
    (``repro.core.search``) where ``run.search``; the coarse levels keep their own."""
    if grid is not run.top or not run.search:
        return paths
    out = []
    for start, path in zip(starts, paths, strict=True):
        if path is None and start != goal:
            joined = searched_path(run, grid, start, goal)
            path = joined and finish(run, grid, joined, start, goal)
            if path is not None:
                run.searched.add(start)
        out.append(path)
    return out


def _ahead(route: list, progress: int, here: Point, reach: float) -> tuple[int, tuple[float, float]]:
    """Where ``here`` projects onto the route (its segment, from segment ``progress`` on), and the
    furthest point along the route from there within ``reach`` cells of ``here`` in both axes."""
    spot = np.asarray(here, float)
    best = None
    for i in range(progress, len(route) - 1):
        a, b = np.asarray(route[i], float), np.asarray(route[i + 1], float)
        t = float(np.clip(np.dot(spot - a, b - a) / max(np.dot(b - a, b - a), 1e-12), 0.0, 1.0))
        gap = float(np.linalg.norm(a + (b - a) * t - spot))
        if best is None or gap < best[0] - 1e-9:
            best = (gap, i, t)
    if best is None:
        return progress, tuple(np.asarray(route[-1], float))
    _, segment, t = best
    point = None
    for i in range(segment, len(route) - 1):
        a, b = np.asarray(route[i], float), np.asarray(route[i + 1], float)
        length = float(np.linalg.norm(b - a))
        for u in np.linspace(t if i == segment else 0.0, 1.0, max(2, int(2 * length) + 1)):
            step = a + (b - a) * u
            if np.abs(step - spot).max() > reach:
                return segment, tuple(spot if point is None else point)
            point = step
    return segment, tuple(point)


def _stations(grid, route: list, start: Point, goal: Point, window: int, reach: int, movement):
    """Window goals fixed in advance: from ``start``, the free cell nearest the furthest point of
    ``route`` within ``reach``, and so on to ``goal``; None where they stop moving on."""
    stations, progress = [start], 0
    while max(abs(goal[0] - stations[-1][0]), abs(goal[1] - stations[-1][1])) > reach:
        here = stations[-1]
        progress, point = _ahead(route, progress, here, reach)
        corner = box(grid.shape, here, point, window)
        cells = candidates(grid, corner, window, here, point, 1, movement)
        if not cells or cells[0] in stations or len(stations) > grid.size:
            return None
        stations.append(cells[0])
    return [*stations, goal] if stations[-1] != goal else stations


def _batched(run: WindowRun, grid, start: Point, goal: Point, route: list):
    """The windows between stations fixed along ``route`` (``_stations``), walked as one batch
    and joined; from the first leg no view walks, the receding window takes over."""
    spacing = min(OURS.window_station_spacing, run.window - 1 - OURS.window_margin)
    stations = _stations(grid, route, start, goal, run.window, spacing, run.movement)
    if stations is None:
        return _follow(run, grid, start, goal, route)
    legs = [(box(grid.shape, a, b, run.window), a, b) for a, b in zip(stations, stations[1:])]
    path = [start]
    for leg in window_paths(run, grid, legs):
        if leg is None:
            return _follow(run, grid, start, goal, route, path)
        path += leg[1:]
    return finish(run, grid, path, start, goal)


def _follow(run: WindowRun, grid, start: Point, goal: Point, route: list, prefix=None):
    """The receding window along ``route``, on from the path ``prefix`` (a legal walk from
    ``start``) where given: the joined path, or None."""
    lookahead = run.window - 1 - OURS.window_margin
    factor = coarse_factor(grid.shape, run.window)
    arc = sum(math.dist(a, b) for a, b in zip(route, route[1:]))
    # A bound, not a target: a clear route takes about arc / commit passes.
    budget = run.passes + OURS.window_tries * (math.ceil(arc / OURS.window_commit) + 1) * (
        OURS.window_replans + 1
    )
    path = list(prefix or [start])
    here, progress, blocked, seen = path[-1], 0, [], set(path)
    while run.passes < budget:
        segment, point, tried = None, None, []
        for distance in (lookahead, lookahead / 2):
            at, point = _ahead(route, progress, here, distance)
            corner = box(grid.shape, here, point, run.window)
            for target in candidates(grid, corner, run.window, here, point, OURS.window_tries, run.movement):
                found = window_path(run, grid, corner, here, target)
                if found is not None:
                    tried.append((path_length(found) / octile(here, target), found, at))
                    break
            # On open ground the network's reach is shorter (it learnt on cluttered maps, where
            # long free runs are rare): a walk far longer than the straight line tries nearer.
            if tried and tried[-1][0] <= 1 + OURS.window_slack:
                break
        if tried:
            _, segment, progress = min(tried, key=lambda option: option[0])
        if segment is None or segment[min(len(segment) - 1, OURS.window_commit)] in seen:
            # Every window failed here, or the path came back where it was: go round that cell.
            if len(blocked) >= OURS.window_replans:
                return None
            blocked.append((int(point[0]) // factor, int(point[1]) // factor))
            route = _route(run, grid, [here], goal, blocked)[0]
            if route is None:
                return None
            progress = 0
            continue
        if segment[-1] == goal:
            return finish(run, grid, path + segment[1:], start, goal)
        kept = segment[1 : OURS.window_commit + 1]
        path += kept
        seen.update(kept)
        here = path[-1]
    return None


def plan_windows(
    grid: np.ndarray,
    starts,
    goal: Point,
    predictor: Predictor,
    *,
    window: int = OURS.window,
    cleanup: Cleanup = Cleanup.NONE,
    movement=Movement.PAPER,
    tighten: bool = OURS.window_tighten,
    straighten: bool = OURS.window_straighten,
    batched: bool = OURS.window_batched,
    search: bool = OURS.window_search,
) -> WindowPlan:
    """Paths from each start to ``goal`` on a map of any size, every pass within ``window``.

    ``tighten``: a second sweep of windows along each joined path (``tighten``). ``straighten``:
    stretches replaced by straight lines where legal and shorter (``straighten``). ``batched``:
    the window goals fixed in advance along the coarse route (``_stations``) and their windows
    run as one batch, the second sweep as two (``tighten``); a leg no view walks hands over to
    the receding window. ``search``: a path the windows do not find is taken from the exit search
    (``repro.core.search``: stations found by flooding small boxes, each leg the network's walk).
    ``cleanup``: ``Cleanup.PATH`` adds the authors' loop and zig-zag removal on top; ``Cleanup.JOIN`` is the
    single pass's (a windowed path has one join per pass) and is refused. ``movement`` as
    everywhere (``reconstruct``)."""
    cleanup = Cleanup.parse(cleanup)
    if cleanup is Cleanup.JOIN:
        raise InputError("the join clean-up works on the single pass of section 2.4, not with windows")
    grid = np.asarray(grid, dtype=np.uint8)
    movement = Movement.parse(movement)
    # With no corner cutting the windows plan by the paper's rule, the one the network learnt,
    # and each joined path's corner-cutting diagonals are rounded after (``rounded_corners``): walked
    # by a rule it never learnt, a sharp output sticks at each corner it cuts, and the windows
    # then go round the other side of a block.
    learnt = Movement.PAPER if movement is Movement.NONE and OURS.window_learnt_rule else movement
    run = WindowRun(predictor, int(window), learnt, grid, tighten, straighten, batched, search)
    starts = [tuple(int(v) for v in s) for s in starts]
    goal = tuple(int(v) for v in goal)
    paths = _plan(run, grid, starts, goal)
    if learnt is not movement:
        # The paper's rule keeps one side of each corner it cuts free: the rounded path is legal.
        paths = [
            p and finish(run, grid, rounded_corners(p, grid), s, goal, sweep=False, movement=movement)
            for p, s in zip(paths, starts)
        ]
    if cleanup:
        paths = [None if p is None else remove_zigzags(remove_loops(p), grid, movement) for p in paths]
    output = np.zeros(grid.shape, np.float32)
    for (r0, c0), prediction in run.outputs:
        view = output[r0 : r0 + prediction.shape[0], c0 : c0 + prediction.shape[1]]
        np.maximum(view, prediction, out=view)
    return WindowPlan(paths, run.passes, run.calls, output, [s in run.searched for s in starts])
