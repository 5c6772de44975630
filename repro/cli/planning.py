"""``repro plan``: the one planner (sections 2.3-2.4) on your own map.

Each stage's options and its handler side by side; the handler is a thin shell over one
function of the pipeline.
"""

from __future__ import annotations

from pathlib import Path

from repro.cli import (
    cell_points,
    cleanup_option,
    nonempty,
    point,
    reconstruction_options,
    runtime_arguments,
    runtime_options,
    stage,
    views_option,
)
from repro.config import MODES, OURS
from repro.core.budget import DEFAULT_BUDGET
from repro.core.windows.config import DEFAULT_WINDOW
from repro.core.world import UNKNOWN_AS
from repro.files import InputError, check_output_path, json_text


def _plan_command(args) -> int:
    from repro.api import plan, plan_scenarios, scenario_summary
    from repro.data.mapio import check_scenarios, read_map, read_scenarios
    from repro.drawing import draw, save_png

    if args.png:
        inputs = [("--map", args.map), ("--scen", args.scen), ("--model", args.model)]
        if args.map and str(args.map).lower().endswith((".yaml", ".yml")) and Path(args.map).is_file():
            from repro.data.rosmap import image_of  # the picture the YAML names is read too

            inputs.append(("map's picture", image_of(args.map)))
        check_output_path(args.png, (".png",), "--png", inputs)
    options = {"cleanup": cleanup_option(args), "repredict": args.repredict, "fallback": args.fallback}
    # MovingAI's listed optima assume no corner cutting: a scenario file plans by its own rule.
    movement = args.corner_rule or ("none" if args.scen else "paper")
    options["movement"], options["symmetries"], options["views"] = (
        movement,
        args.symmetries,
        views_option(args),
    )
    options["mode"], options["window"], options["budget"] = args.mode, args.window, args.budget
    if args.scen:
        if args.start or args.goal or args.png:
            raise InputError("--scen plans the file's tasks: give no --start, --goal or --png with it")
        scenarios = read_scenarios(args.scen)
        grid = read_map(args.map, unknown=args.unknown)
        tasks = check_scenarios(scenarios, args.map, grid)
        summary = plan_scenarios(grid, tasks, model=args.model, **runtime_options(args), **options)
        print(json_text(summary) if args.json else scenario_summary(summary), flush=True)
        return 0 if summary["found"] == summary["tasks"] else 1
    if not args.start or not args.goal:
        raise InputError("give --start and --goal (or --scen FILE)")
    dims = point_dims(args.start + args.goal)
    if dims == 3 and args.world:
        raise InputError("--world takes X,Y in metres of a 2-D ROS map; a 3-D map takes Z,ROW,COL cells")
    if not args.world:
        cell_points(args.start, "--start"), cell_points(args.goal, "--goal")
    grid = read_map(args.map, unknown=args.unknown, dims=dims)
    if dims == 2 and grid.ndim == 3:
        raise InputError(f"{args.map} is a 3-D map: give --start and --goal as Z,ROW,COL")
    goal = args.goal[0] if len(args.goal) == 1 else args.goal
    result = plan(
        grid,
        args.start,
        goal,
        model=args.model,
        compare=args.compare,
        world=args.world,
        **runtime_options(args),
        **options,
    )
    if dims == 3:
        from repro.drawing3d import draw_3d, save_png_3d

        draw, save_png = (lambda result, force: draw_3d(result)), save_png_3d
    print(json_text(result.to_json()) if args.json else draw(result, args.draw), flush=True)
    if args.png:  # after the result, so that a failing picture does not hide it
        save_png(result, args.png)
    return 0 if result.complete else 1


def budget_seconds(text: str) -> float | None:
    """``--budget``: positive seconds, or ``none`` for no bound."""
    import argparse

    if text.lower() == "none":
        return None
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds or none, got {text!r}")
    return value


def point_dims(points) -> int:
    """2 where every point is ROW,COL, 3 where every one is Z,ROW,COL; a mixture is refused."""
    sizes = {len(p) for p in points}
    if len(sizes) > 1:
        raise InputError(
            "give every --start and --goal as ROW,COL (a 2-D map) or every one as Z,ROW,COL (3-D)"
        )
    return sizes.pop()


def add(sub) -> None:
    p = stage(
        sub,
        "plan",
        "the network's paths on your own map",
        "Cells are ROW,COL from 0 at the top left. An image map: one pixel a cell, brightness below "
        "half (8- or 16-bit) or a transparent pixel an obstacle. Exit codes: 0 every path found, "
        "1 some path not found or unreachable, 2 bad input. A 3-D map (a (z, row, col) .npy array, or "
        "text layers separated by blank lines, the floor first) takes Z,ROW,COL points. "
        "Example: repro plan --map tests/maps/rooms.txt --start 0,0 --goal 5,4 "
        "--compare",
    )
    p.add_argument(
        "--map",
        required=True,
        help="text grid (0/1 or ./#), image (dark = obstacle), .map, .npy, a ROS map_server .yaml; "
        "- reads a text or .map grid from stdin",
    )
    runtime_arguments(p)
    p.add_argument(
        "--start",
        type=point,
        action="append",
        help="ROW,COL, or Z,ROW,COL on a 3-D map (repeatable; required without --scen)",
    )
    p.add_argument(
        "--goal",
        type=point,
        action="append",
        help="ROW,COL (required without --scen); repeated with one --start: a path to each goal, "
        "shortest first (the journal's one-to-many direction)",
    )
    p.add_argument(
        "--world",
        action="store_true",
        help="--start and --goal are X,Y in metres of the map's frame (a ROS YAML map); the JSON "
        "gives every map with a frame path_world, cell centres in metres",
    )
    p.add_argument(
        "--unknown",
        choices=UNKNOWN_AS,
        default="obstacle",
        help="a ROS map's unknown cells (grey between its thresholds): planned as obstacles, or free",
    )
    p.add_argument(
        "--scen",
        default=None,
        help="a MovingAI .scen file: plan each of its tasks and compare with its listed optimal length",
    )
    p.add_argument(
        "--corner-rule",
        choices=("paper", "none"),
        default=None,
        help="diagonal steps: paper (refused only between two diagonal obstacles) or none "
        "(no corner cutting, as MovingAI lists its optima); default: paper, none with --scen",
    )
    p.add_argument(
        "--model",
        default=None,
        help=".keras or .tflite (default: the shipped float32 .tflite of the general model "
        "fcn_20_general where it is shipped, else of the paper model of the nearest size)",
    )
    p.add_argument(
        "--mode",
        choices=MODES,
        default="auto",
        help="single: the paper's one pass; windows: a coarse route and windows the network sees whole "
        "(not in the paper); auto: windows where the map's larger side passes --window, and at "
        "every size with the general model",
    )
    p.add_argument(
        "--window",
        type=int,
        default=None,
        help=f"window side for --mode windows (default: the model's sidecar's, {DEFAULT_WINDOW}, or the "
        "side a fixed-size model takes)",
    )
    reconstruction_options(p)
    p.add_argument(
        "--budget",
        type=budget_seconds,
        default=DEFAULT_BUDGET,
        metavar="SECONDS",
        help=f"time a plan may take (default {DEFAULT_BUDGET:g}; none: no bound); past it the fallback's "
        "path, or no path, with the reason",
    )
    p.add_argument("--fallback", choices=("astar",), default=None, help="A* for paths the network misses")
    p.add_argument("--compare", action="store_true", help="add the A* optimum and the length ratio")
    p.add_argument("--png", type=nonempty, default=None, help="write a picture of the result")
    p.add_argument("--json", action="store_true", help="machine-readable output instead of the drawing")
    p.add_argument(
        "--draw",
        action="store_true",
        help=f"draw the map in the terminal past {OURS.draw_cells} cells a side too",
    )
    p.set_defaults(handler=_plan_command)
