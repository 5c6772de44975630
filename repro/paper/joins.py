"""Where do the walk's non-optimal paths lose length? The join of section 2.4, map by map.

For every path a table of ``make paper`` walks (the paper's single pass, no clean-up), this
re-walks the cached prediction and measures three lengths: as walked, after the loop and
zig-zag removal near the join only (``cleanup="join"``, ``JOIN_WINDOW`` cells either side of
where the two walks meet), and after the authors' removal on the whole path. A non-optimal path
then counts as

- *shortened at the join*: the local clean-up at the join shortens it;
- *shortened elsewhere*: the whole-path clean-up shortens it further;
- *another route*: still longer than the optimum after the whole-path clean-up: the network
  drew a different corridor, which no local clean-up can fix.

The join itself takes the earliest cell of the other walk that the new head can step to (the
release's arrival rule, applied to the other walk's cells; section 2.4's condition 3 asks for
the walks to cross), so a join never skips a shorter meeting; the detours found near it are the
heads' own zig-zags, which zeroing visited cells causes along a thick ridge of the output.
"""

from __future__ import annotations

import math

import numpy as np

from repro.config import OURS
from repro.core.astar import path_length
from repro.core.metrics import is_optimal
from repro.core.reconstruct import (
    JOIN_WINDOW,
    cleanup_at_join,
    join_position,
    remove_loops,
    remove_zigzags,
    validate_path,
    walk,
)


def path_lengths(prediction, grid, start, goal) -> tuple[float, float, float] | None:
    """(as walked, join clean-up, whole-path clean-up), or None when the walk finds no path."""
    grid = np.asarray(grid, dtype=np.uint8)
    start, goal = tuple(int(v) for v in start), tuple(int(v) for v in goal)
    path, forward, _ = walk(np.asarray(prediction, dtype=np.float64), grid, start, goal)
    if path is None or not validate_path(grid, path, start, goal):
        return None
    joined = cleanup_at_join(path, join_position(path, forward), grid)
    whole = remove_zigzags(remove_loops(path), grid)
    return path_length(path), path_length(joined), path_length(whole)


def study(data, predictions: np.ndarray, k: int = 1) -> dict:
    """Counts, OP without / with each clean-up, and one record per non-optimal path."""
    walked, maps = [], []
    for i in range(len(data)):
        for j in range(k):
            optimum = float(data.lengths[i, j])
            lengths = path_lengths(predictions[i], data.maps[i], data.starts[i, j], data.goals[i])
            if lengths is None or not math.isfinite(optimum):
                continue
            walked.append((*lengths, optimum))
            as_walked, joined, whole = lengths
            if not is_optimal(np.array([as_walked]), np.array([optimum]))[0]:
                maps.append(
                    {
                        "map": i,
                        "start": j,
                        "excess": as_walked - optimum,
                        "at_the_join": as_walked - joined,
                        "elsewhere": joined - whole,
                        "route_excess": whole - optimum,
                    }
                )
    lengths = np.array(walked).reshape(-1, 4)
    optimal = {
        name: 100.0 * float(is_optimal(lengths[:, column], lengths[:, 3]).mean())
        if len(lengths)
        else math.nan
        for column, name in enumerate(("none", "join", "whole"))
    }
    return {
        "found": len(lengths),
        "non_optimal": len(maps),
        "at_the_join": sum(m["at_the_join"] > OURS.length_tolerance for m in maps),
        "elsewhere": sum(m["elsewhere"] > OURS.length_tolerance for m in maps),
        "another_route": sum(m["route_excess"] > OURS.length_tolerance for m in maps),
        "op": optimal,
        "window": JOIN_WINDOW,
        "maps": maps,
    }


def join_study(entries, keep_maps: str = "authors' 10x10") -> dict:
    """``study`` for each (label, data, predictions, k) entry. The per-path records stay only for
    the entries whose label names ``keep_maps`` (the maps the paper's 10x10 numbers come from),
    so that results.json stays small; the others keep their counts."""
    out = {}
    for label, data, predictions, k in entries:
        result = study(data, predictions, k)
        if keep_maps not in label:
            result.pop("maps")
        out[label] = result
    return out
