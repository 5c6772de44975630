"""What ``plan`` shows of a 3D map (issue 56): its layers in text, floor first, and a picture of
the obstacles and the path in 3D (matplotlib's voxels) with A*'s path beside it.
"""

from __future__ import annotations

import numpy as np

from repro.core.result import PlanResult
from repro.drawing import _path_lines


def draw_3d(result: PlanResult) -> str:
    """Each layer z as rows: # obstacle, . free, S the starts, G the goal(s), * a path cell."""
    canvas = np.where(result.grid.astype(bool), "#", ".").astype("<U1")
    for p in result.paths:
        for cell in p.path or []:
            canvas[cell] = "*"
    for p in result.paths:
        canvas[p.start] = "S"
    for goal in result.goals:
        canvas[goal] = "G"
    lines = []
    for z, layer in enumerate(canvas):
        lines.append(f"z = {z}" + (" (the floor)" if z == 0 else ""))
        lines.extend(" ".join(row) for row in layer)
    return "\n".join(lines + _path_lines(result, len(result.paths) == 1))


def plan_figure_3d(result: PlanResult, optimum=None):
    """Obstacles as grey voxels, the network's path in blue, A*'s (``optimum``) dashed beside it."""
    from repro.paper import plots

    fig = plots.plt.figure(figsize=(10, 5))
    panels = [("FCN", [p.path for p in result.paths])]
    if optimum is not None:
        panels.append(("A*", optimum))
    for index, (title, paths) in enumerate(panels, start=1):
        ax = fig.add_subplot(1, len(panels), index, projection="3d")
        # voxels index (x, y, z): col, row, height, so the floor lies at the bottom
        solid = np.transpose(result.grid.astype(bool), (2, 1, 0))
        ax.voxels(solid, facecolors="#9e9e9e30", edgecolor="#7070701a")
        for path in paths:
            if path:
                z, r, c = (np.array(v) + 0.5 for v in zip(*path))
                ax.plot(
                    c,
                    r,
                    z,
                    "-" if title == "FCN" else "--",
                    color="tab:blue" if title == "FCN" else "tab:red",
                )
        for p in result.paths:
            ax.scatter(*(np.array(p.start)[::-1] + 0.5), color="tab:green", s=40)
        for goal in result.goals:
            ax.scatter(*(np.array(goal)[::-1] + 0.5), color="tab:red", marker="*", s=80)
        ax.set(xlabel="col", ylabel="row", zlabel="z", title=title)
    return fig


def save_png_3d(result: PlanResult, path) -> None:
    from repro.core.astar import astar
    from repro.paper import plots

    optimum = [astar(result.grid, p.start, p.goal) for p in result.paths]
    plots.save(plan_figure_3d(result, optimum), path, tight=True)
