"""Figures of section 3 (matplotlib, PNG), drawn like the paper's.

Examples: obstacles black, A* path as crosses, the network's output as blue dots sized by value,
start green, goal red. Bar charts of SR / OP / LR with 95% intervals. The run-time scatter with
its 2nd-order (A*) and 1st-order (FCN) fits.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from repro.core.metrics import is_optimal  # noqa: E402
from repro.files import atomic_path  # noqa: E402


def draw_example(ax, grid, starts, goal, astar_maps, prediction, title="") -> None:
    """One map in the paper's style."""
    rows, cols = grid.shape
    ax.imshow(1 - grid, cmap="gray", vmin=0, vmax=1, origin="upper")
    for truth in astar_maps:
        r, c = np.nonzero(truth)
        ax.scatter(c, r, marker="x", s=30, color="black", linewidths=1)
    values = np.clip(np.asarray(prediction).reshape(rows, cols), 0, 1) * (1 - grid)
    r, c = np.nonzero(values > 0.05)
    ax.scatter(c, r, s=80 * values[r, c], color="tab:blue", alpha=0.8)
    for s in starts:
        ax.scatter([s[1]], [s[0]], s=60, color="tab:green", zorder=3)
    ax.scatter([goal[1]], [goal[0]], s=60, color="tab:red", zorder=3)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=8)


def pick_examples(fcn_lengths, astar_lengths, per_kind: int = 2) -> dict[str, list[int]]:
    """Indices of optimal, suboptimal and not-found cases, the columns of the paper's figures."""
    fcn = np.asarray(fcn_lengths, float).reshape(len(fcn_lengths), -1)
    best = np.asarray(astar_lengths, float).reshape(fcn.shape)
    found = np.isfinite(fcn).all(axis=1)
    optimal = is_optimal(fcn, best).all(axis=1)
    kinds = {"optimal": optimal, "suboptimal": found & ~optimal, "not found": ~found}
    return {name: list(np.flatnonzero(mask)[:per_kind]) for name, mask in kinds.items()}


def example_figure(rows: list[tuple[str, dict, object, int]], path) -> None:
    """One row per (label, details, data, k paths): two optimal, two suboptimal, two failed."""
    fig, axes = plt.subplots(len(rows), 6, figsize=(12, 2.2 * len(rows)), squeeze=False)
    for row, (label, details, data, k) in enumerate(rows):
        chosen = pick_examples(details["fcn_lengths"], details["astar_lengths"])
        cells = [(kind, i) for kind, picks in chosen.items() for i in picks]
        for col in range(6):
            ax = axes[row, col]
            if col >= len(cells):
                ax.axis("off")
                continue
            kind, i = cells[col]
            draw_example(
                ax,
                data.maps[i],
                data.starts[i, :k],
                data.goals[i],
                data.paths[i, :k],
                details["predictions"][i],
                f"{label}: {kind}",
            )
    fig.tight_layout()
    save(fig, path)


def bar_chart(groups: list[str], series: dict[str, list[dict]], path, title: str) -> None:
    """SR, OP and LR panels; ``series[name][g]`` is a metrics summary for group ``g``."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    width = 0.8 / max(1, len(series))
    x = np.arange(len(groups))
    for panel, (key, label) in enumerate((("sr", "SR %"), ("op", "OP %"), ("lr", "LR"))):
        ax = axes[panel]
        for j, (name, summaries) in enumerate(series.items()):
            values = [s[key] if s else math.nan for s in summaries]
            intervals = [s[f"{key}_ci"] if s else (math.nan, math.nan) for s in summaries]
            # Missing intervals (no non-optimal path, say) draw no error bar.
            low = np.nan_to_num(
                [max(0.0, v - (i[0] if i[0] is not None else v)) for v, i in zip(values, intervals)]
            )
            high = np.nan_to_num(
                [max(0.0, (i[1] if i[1] is not None else v) - v) for v, i in zip(values, intervals)]
            )
            ax.bar(x + j * width, values, width, label=name, yerr=[low, high], capsize=2)
        ax.set_xticks(x + width * (len(series) - 1) / 2, groups)
        ax.set_ylabel(label)
        if key != "lr":
            finite = [s[key] for v in series.values() for s in v if s and np.isfinite(s[key])]
            ax.set_ylim(max(0, min(finite, default=0) - 10), 101)
        else:
            ax.set_ylim(1.0, None)
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save(fig, path)


def runtime_figure(steps, astar_seconds, fcn_seconds, study: dict, path) -> None:
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.scatter(steps, 1000 * np.asarray(astar_seconds), s=6, alpha=0.4, label="A* search")
    ax.scatter(steps, 1000 * np.asarray(fcn_seconds), s=6, alpha=0.4, label=f"FCN ({study['device']})")
    grid = np.linspace(0, max(max(steps), (study["crossing_steps"] or 0) * 1.1), 200)
    ax.plot(grid, 1000 * np.polyval(study["astar_fit"], grid), color="tab:blue", label="A* 2nd-order fit")
    ax.plot(grid, 1000 * np.polyval(study["fcn_fit"], grid), color="tab:orange", label="FCN 1st-order fit")
    if study["crossing_steps"]:
        ax.axvline(study["crossing_steps"], color="gray", linestyle="--", linewidth=1)
    ax.set_xlabel("path length (steps)")
    ax.set_ylabel("time per map (ms)")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)


def save(fig, path, tight: bool = False) -> None:
    """Write and close ``fig``; ``tight`` grows the canvas to a legend outside the axes."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, bbox_inches="tight" if tight else None)
    finally:
        plt.close(fig)


def map_families(families: dict[str, np.ndarray], path, per_family: int = 5) -> None:
    """Example maps side by side, one row per family (the fitted generator against the release)."""
    per_family = min(per_family, *(len(maps) for maps in families.values()))
    fig, axes = plt.subplots(
        len(families), per_family, figsize=(2 * per_family, 2.1 * len(families)), squeeze=False
    )
    for row, (name, maps) in enumerate(families.items()):
        for col in range(per_family):
            ax = axes[row, col]
            ax.imshow(1 - maps[col], cmap="gray", vmin=0, vmax=1)
            ax.set_xticks([])
            ax.set_yticks([])
            if col == 0:
                ax.set_ylabel(name, fontsize=8)
    fig.tight_layout()
    save(fig, path)
