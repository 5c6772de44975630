"""What ``plan`` shows: the map and its paths in text, and as a picture in the style of the paper's figures.

Text for the terminal (section 3's figures drawn in characters), a PNG through matplotlib, which
loads only when a picture is asked for.
"""

from __future__ import annotations

import math

import numpy as np

from repro.config import OURS
from repro.core.result import PlanResult

# Path labels in text drawings: unique for 35 paths; "+" past them, "&" where paths share a cell.
LABELS = "123456789abcdefghijklmnopqrstuvwxyz"


def label(index: int, single: bool) -> str:
    """The drawing's mark for path ``index`` (from 1)."""
    if single:
        return "*"
    return LABELS[index - 1] if index <= len(LABELS) else "+"


def draw(result: PlanResult, force: bool = False) -> str:
    """The map in text: # obstacle, . free, S starts, G goals, 1-9 and a-z the paths (& shared).
    A map past ``OURS.draw_cells`` a side is left out unless ``force``; the path lines stay."""
    rows, cols = result.grid.shape
    if max(rows, cols) > OURS.draw_cells and not force:
        head = [f"the {rows}x{cols} map is not drawn (over {OURS.draw_cells} cells a side; --draw draws it)"]
        if result.mode == "windows":
            head.append(_passes(result))
        return "\n".join(head + _world_lines(result) + _path_lines(result, len(result.paths) == 1))
    canvas = [["#" if v else "." for v in row] for row in result.grid]
    single = len(result.paths) == 1
    for index, p in enumerate(result.paths, start=1):
        for r, c in p.path or []:
            canvas[r][c] = "&" if canvas[r][c] not in ".#" else label(index, single)
    for p in result.paths:
        canvas[p.start[0]][p.start[1]] = "S"
    for goal in result.goals:
        canvas[goal[0]][goal[1]] = "G"
    lines = [" ".join(row) for row in canvas]
    if any(cell == "&" for row in canvas for cell in row):
        lines.append("& marks a cell on more than one path")
    if len(result.paths) > len(LABELS):
        lines.append(f"paths past the {len(LABELS)}th are all drawn as +")
    if len(result.goals) > 1:
        lines.append("S the start, G the goals; paths numbered by length, shortest first")
    if result.mode == "windows":
        lines.append(_passes(result))
    return "\n".join(lines + _world_lines(result) + _path_lines(result, single))


def _world_lines(result: PlanResult) -> list[str]:
    """A ROS map's frame and what its unknown cells were planned as."""
    if result.geometry is None:
        return []
    g = result.geometry
    lines = [f"map frame: {g.resolution:g} m a cell, origin ({g.origin_x:g}, {g.origin_y:g}) m"]
    if result.unknown_cells is not None:
        other = "free" if result.unknown_as == "obstacle" else "obstacle"
        words = {"obstacle": "obstacles", "free": "free"}
        lines.append(
            f"unknown cells: {result.unknown_cells}, planned as {words[result.unknown_as]}"
            f" (--unknown {other} plans them as {words[other]})"
        )
    return lines


def _passes(result) -> str:
    return f"windows mode: {result.passes} network pass{'' if result.passes == 1 else 'es'}"


def _name(result: PlanResult, p, mark: str) -> str:
    """ "path 1 from (0, 0)", and its goal where the plan has several."""
    return f"path {mark} from {p.start}" + (f" to {p.goal}" if len(result.goals) > 1 else "")


def source_words(source: str) -> str:
    """Who found a path, in the words of the drawing and the picture's legend."""
    return {"astar": "A* fallback", "trivial": "the start is the goal"}.get(source, "FCN")


def _path_lines(result: PlanResult, single: bool) -> list[str]:
    lines = []
    for index, p in enumerate(result.paths, start=1):
        name = _name(result, p, label(index, single))
        if p.found:
            text = f"{name}: {len(p.path) - 1} steps, length {p.length:.3f}"
            text += f" ({source_words(p.source)}" + (
                f": the network's plan stopped, {p.reason})" if p.reason else ")"
            )
            text += "; its stations from the exit search" if p.searched else ""
        else:
            text = f"{name}: not found"
            if p.reason:
                text += f" (the plan stopped: {p.reason}; --fallback astar answers with A*)"
            elif p.unreachable:
                text += " (the goal is unreachable)"
            elif p.source is None:
                text += " (the goal is reachable: the network missed it)"
        if p.astar_length is not None and not math.isinf(p.astar_length):
            text += f"; A* optimum {p.astar_length:.3f}"
            if p.ratio is not None:
                text += f", ratio {p.ratio:.3f}"
        lines.append(text)
    if len(result.goals) > 1:
        nearest = result.nearest_goal
        lines.append(f"nearest goal: {nearest}" if nearest else "nearest goal: none reached")
    return lines


def save_png(result: PlanResult, path) -> None:
    """``plan_figure`` written as a PNG."""
    from repro.paper import plots

    plots.save(plan_figure(result), path, tight=True)


def plan_figure(result: PlanResult):
    """A picture: obstacles, the network's output as dots, each path in its own colour with a
    legend (an A* fallback path dashed), starts and goals."""
    from repro.paper import plots  # matplotlib loads only when a picture is asked for

    rows, cols = result.grid.shape
    limit = OURS.figure_inches
    width, height = min(limit, max(4, cols / 3.5)), min(limit, max(3, rows / 4))
    fig, ax = plots.plt.subplots(figsize=(width, height))
    # Markers and lines shrink with the cells once the picture stops growing with the map.
    scale = min(1.0, width / (cols / 3.5), height / (rows / 4))
    ax.imshow(1 - result.grid, cmap="gray", vmin=0, vmax=1, origin="upper")
    values = np.asarray(result.prediction, dtype=float) * (1 - result.grid)
    peak = values.max()
    if peak > 0:  # any output scale (the int8 file's walk score runs to 6): dot size by share of the peak
        r, c = np.nonzero(values > 0.05 * peak)
        ax.scatter(
            c, r, s=60 * scale**2 * values[r, c] / peak, color="tab:blue", alpha=0.35, label="network output"
        )
    colours = plots.plt.get_cmap("tab10")
    single = len(result.paths) == 1
    for index, p in enumerate(result.paths, start=1):
        name = _name(result, p, label(index, single))
        if p.path:
            r, c = zip(*p.path)
            style = "--" if p.source == "astar" else "-"
            kind = source_words(p.source)
            colour = colours((index - 1) % 10)
            ax.plot(c, r, style, color=colour, linewidth=max(0.5, 2 * scale), label=f"{name} ({kind})")
        else:
            ax.plot([], [], " ", label=f"{name}: not found")
    ax.scatter(
        *zip(*[(p.start[1], p.start[0]) for p in result.paths]),
        s=max(4.0, 60 * scale**2),
        color="tab:green",
        zorder=3,
        label="start",
    )
    goal_size = max(4.0, 60 * scale**2)
    name = "goals" if len(result.goals) > 1 else "goal"
    cells = [(g[1], g[0]) for g in result.goals]
    ax.scatter(*zip(*cells), s=goal_size, color="tab:red", zorder=3, label=name)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1), fontsize=7, frameon=False)
    return fig
