"""Start and goal placement like the authors' single-path test maps (section 2.2, as released).

Section 2.2 only says start and goal are free and at least 5 apart. The authors' 10x10 test maps
(``data/authors/maze_10x10_figures.npz``) put them far apart and often on the border: mean
distance 8.8 against about 7.1 for uniform pairs, 64% of starts on the border, 19% in a corner.
Path length drives optimality, so a generator that draws uniform pairs tests easier maps.

We fit a maximum-entropy reweighting of uniform pairs: a candidate pair (both free, distance
>= 5, same free component) gets the weight

    w = ring_start[r_s] * ring_goal[r_g] * corner_start[c_s] * corner_goal[c_g] * distance[d]

where ``r`` is a cell's ring (0 = border, capped at ``RINGS - 1``), ``c`` says whether it is a
corner, and ``d`` is the distance bin in 10x10 units (distance * 9 / (n - 1), so a 15x15 map is
placed like a scaled 10x10 one). Iterative proportional fitting on the authors' own maps makes
each factor's expected share under ``w`` equal its share in their pairs. Numpy only.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from repro.config import PAPER

RINGS = 4  # border, second ring, third ring, everything further in
DISTANCE_BINS = 9  # below 5 (only on maps larger than 10x10), then 5-6, ..., 11-12, 12 and more
FACTORS = ("ring_start", "ring_goal", "corner_start", "corner_goal", "distance")
LEVELS = {"ring_start": RINGS, "ring_goal": RINGS, "corner_start": 2, "corner_goal": 2}
LEVELS["distance"] = DISTANCE_BINS
FIT_ROUNDS = 100  # iterative proportional fitting rounds; the shares settle well before this


def cell_features(points: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Ring (capped) and corner flag of each (row, col) in ``points`` (k, 2) on a size x size map."""
    points = np.asarray(points)
    edge = np.minimum(points, size - 1 - points)
    ring = np.minimum(edge.min(axis=-1), RINGS - 1)
    corner = (edge == 0).all(axis=-1).astype(np.int64)
    return ring, corner


def distance_bin(distance: np.ndarray, size: int) -> np.ndarray:
    """Bin 0 below 5 (10x10 units), then one bin per unit from 5, the last open-ended."""
    scaled = np.asarray(distance) * 9.0 / (size - 1)
    return np.clip(np.floor(scaled).astype(np.int64) - 4, 0, DISTANCE_BINS - 1)


def candidates(grid: np.ndarray, min_distance: float) -> tuple[np.ndarray, np.ndarray]:
    """Every ordered (start, goal) pair of free cells at distance >= ``min_distance`` in one component.

    Components are 4-connected: on maps with no forbidden 2x2 window (the released-style
    generator never draws one) every legal diagonal step has a free side cell, so 4-connected
    components are exactly the components of the paper's movement rule.
    """
    labels, _ = ndimage.label(grid == 0)
    free = np.argwhere(grid == 0)
    a, b = np.meshgrid(np.arange(len(free)), np.arange(len(free)), indexing="ij")
    a, b = a.ravel(), b.ravel()
    gap = np.hypot(*(free[a] - free[b]).T)
    keep = (gap >= min_distance) & (labels[tuple(free[a].T)] == labels[tuple(free[b].T)])
    return free[a[keep]], free[b[keep]]


def pair_features(starts: np.ndarray, goals: np.ndarray, size: int) -> dict[str, np.ndarray]:
    ring_s, corner_s = cell_features(starts, size)
    ring_g, corner_g = cell_features(goals, size)
    distance = distance_bin(np.hypot(*(np.asarray(starts) - np.asarray(goals)).T), size)
    return {
        "ring_start": ring_s,
        "ring_goal": ring_g,
        "corner_start": corner_s,
        "corner_goal": corner_g,
        "distance": distance,
    }


def weights(features: dict[str, np.ndarray], table: dict) -> np.ndarray:
    w = np.ones(len(features["distance"]))
    for name in FACTORS:
        w = w * np.asarray(table[name])[features[name]]
    return w


def fit(maps, starts, goals, min_distance: float = PAPER.min_start_goal_distance) -> dict:
    """The factor table that makes weighted uniform pairs match the given pairs' shares."""
    maps = np.asarray(maps)
    size = maps.shape[1]
    observed = pair_features(np.asarray(starts), np.asarray(goals), size)
    target = {name: np.bincount(observed[name], minlength=LEVELS[name]) / len(maps) for name in FACTORS}
    pools = [pair_features(*candidates(grid, min_distance), size) for grid in maps]
    owner = np.concatenate([np.full(len(f["distance"]), i) for i, f in enumerate(pools)])
    pool = {name: np.concatenate([f[name] for f in pools]) for name in FACTORS}
    table = {name: np.ones(LEVELS[name]) for name in FACTORS}
    for _ in range(FIT_ROUNDS):
        for name in FACTORS:
            w = weights(pool, table)
            share = w / np.bincount(owner, weights=w)[owner]
            expected = np.bincount(pool[name], weights=share, minlength=LEVELS[name]) / len(maps)
            # A level the authors never use gets weight 0.
            table[name] = table[name] * target[name] / np.maximum(expected, 1e-12)
            table[name] = table[name] / table[name].max()
    for name in FACTORS:
        # Levels no candidate reaches (distance bin 0 on a 10x10 map) borrow the nearest one's
        # weight, so a larger map is placed like the nearest case the fit has seen.
        present = np.flatnonzero(np.bincount(pool[name], minlength=LEVELS[name]))
        nearest = present[np.abs(np.arange(LEVELS[name])[:, None] - present[None, :]).argmin(axis=1)]
        table[name] = table[name][nearest]
    return {
        "maps": len(maps),
        "size": size,
        "min_distance": min_distance,
        "factors": {name: table[name].tolist() for name in FACTORS},
        "target_shares": {name: target[name].tolist() for name in FACTORS},
    }


def draw_pair(grid: np.ndarray, rng: np.random.Generator, table: dict, min_distance: float):
    """One (start, goal) drawn with the fitted weights, or None when the map has no candidate."""
    starts, goals = candidates(grid, min_distance)
    if len(starts) == 0:
        return None
    w = weights(pair_features(starts, goals, grid.shape[0]), table["factors"])
    if not w.sum() > 0:
        return None
    i = int(rng.choice(len(w), p=w / w.sum()))
    return tuple(int(v) for v in starts[i]), tuple(int(v) for v in goals[i])


def placement_statistics(maps, starts, goals) -> dict:
    """Distance and border/corner shares of single-path pairs (what ``mapstats`` prints)."""
    maps, starts, goals = np.asarray(maps), np.asarray(starts), np.asarray(goals)
    size = maps.shape[1]
    ring_s, corner_s = cell_features(starts, size)
    ring_g, corner_g = cell_features(goals, size)
    distance = np.hypot(*(starts - goals).T)
    return {
        "distance_mean": float(distance.mean()),
        "start_border": float((ring_s == 0).mean()),
        "start_corner": float(corner_s.mean()),
        "goal_border": float((ring_g == 0).mean()),
        "goal_corner": float(corner_g.mean()),
    }
