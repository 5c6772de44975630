"""Loops and second corridors of a map, and a reweighting that matches the authors' (issue 47).

Section 2.2 says nothing about them; they matter for a learnt planner because a map with a
second route almost as short as the best gives the network a near tie to get wrong. Two figures:

- the **cycle rank** of the free cells, 4-connected: edges - cells + components, the number of
  independent loops (a free 2x2 square is one; a full n x n map has (n - 1)^2);
- the **second corridor** of a start and goal: the shortest path that uses no cell of any
  shortest path (the two ends aside), as a ratio of the optimum; a map has a *near tie* when it
  is within ``OURS.near_tie_ratio`` of the optimum.

The released-style generator fits 2x2 windows, not loops: its 10x10 maps have more of both
than the authors' (``repro mapstats`` prints them). The ``matched`` generator keeps a drawn
released-style sample with probability w(cycle-rank class, near tie), fitted so that both
shares match the authors' 10x10 maps: importance resampling, which leaves every other figure as
close to the authors' as the released-style generator's were (the map-statistics table).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from repro.config import OURS
from repro.core.astar import astar_search, shortest_path_cells
from repro.files import InputError

# Cycle rank per unit square of the map, (n - 1)^2, in classes: a size-free measure of loops
# (not in the paper: our choice, 10x10 ranks 11.3, 14.6, 17.8, 21.1, 24.3 at the edges).
RANK_EDGES = (0.14, 0.18, 0.22, 0.26, 0.30)
FIT_SAMPLES = 4000  # released-style draws the acceptance table is fitted on (our choice)
FIT_SEED = 47  # their seed: the fit is the same on every machine (our choice)


def cycle_rank(grid: np.ndarray) -> int:
    """Independent loops of the free cells, 4-connected: edges - cells + components."""
    free = np.asarray(grid) == 0
    edges = int((free[1:, :] & free[:-1, :]).sum() + (free[:, 1:] & free[:, :-1]).sum())
    return edges - int(free.sum()) + ndimage.label(free)[1]


def second_corridor(grid: np.ndarray, start, goal) -> float:
    """The shortest path avoiding every cell of every shortest path, over the optimum (inf: none)."""
    grid = np.asarray(grid, dtype=np.uint8)
    start, goal = tuple(start), tuple(goal)
    if start == goal:
        return math.inf
    on_best = shortest_path_cells(grid, start, goal)
    if not on_best.any():
        raise InputError(f"the goal {goal} cannot be reached from {start}")
    optimum = astar_search(grid, start, goal).cost
    blocked = grid | on_best
    blocked[start] = blocked[goal] = 0
    other = astar_search(blocked, start, goal)
    return math.inf if other.path is None else other.cost / optimum


def rank_class(grid: np.ndarray) -> int:
    """The class of ``RANK_EDGES`` of the map's cycle rank per unit square."""
    n, m = np.shape(grid)
    return int(np.searchsorted(RANK_EDGES, cycle_rank(grid) / max(1, (n - 1) * (m - 1)), side="right"))


def near_tie(grid: np.ndarray, start, goal) -> bool:
    return second_corridor(grid, start, goal) <= OURS.near_tie_ratio


def features(maps, starts, goals) -> np.ndarray:
    """(rank class, near tie) of each single-path sample, as rows of two integers."""
    return np.array(
        [(rank_class(g), near_tie(g, s, t)) for g, s, t in zip(maps, starts, goals, strict=True)], dtype=int
    ).reshape(-1, 2)


def statistics(maps, starts=None, goals=None) -> dict:
    """Mean cycle rank, and with one start a map, the second corridors' near-tie share."""
    stats = {"cycle_rank": float(np.mean([cycle_rank(g) for g in maps]))}
    if starts is not None:
        flags = [near_tie(g, s, t) for g, s, t in zip(maps, starts, goals, strict=True)]
        stats["near_tie_share"] = float(np.mean(flags))
    return stats


def shares(rows: np.ndarray) -> np.ndarray:
    """Shares of the (rank class, near tie) cells, a (classes, 2) table."""
    counts = np.zeros((len(RANK_EDGES) + 1, 2))
    np.add.at(counts, (rows[:, 0], rows[:, 1]), 1)
    return counts / max(1, len(rows))


def fit(target_rows: np.ndarray, drawn_rows: np.ndarray) -> dict:
    """Acceptance weights that turn the drawn samples' shares into the target's (max weight 1).

    A cell the draws never reach keeps weight 0 there (nothing to keep); one the target never
    holds gets 0 too, so the matched generator never draws it.
    """
    target, drawn = shares(target_rows), shares(drawn_rows)
    weights = np.where(drawn > 0, target / np.maximum(drawn, 1e-12), 0.0)
    weights = weights / weights.max()
    return {
        "rank_edges": list(RANK_EDGES),
        "near_tie_ratio": OURS.near_tie_ratio,
        "weights": weights.round(6).tolist(),
        "target_shares": target.round(6).tolist(),
        "drawn_shares": drawn.round(6).tolist(),
        "drawn_samples": len(drawn_rows),
        "acceptance": float((drawn * weights).sum()),
    }


def drawn_features(draw, count: int = FIT_SAMPLES, seed: int = FIT_SEED) -> np.ndarray:
    """Features of ``count`` samples of ``draw(rng) -> (grid, start, goal)``, from one seeded rng."""
    rng = np.random.default_rng(seed)
    return features(*zip(*(draw(rng) for _ in range(count)), strict=True))


def accept(grid, pair, rng: np.random.Generator, table: dict) -> bool:
    """Keep a drawn sample with its class's fitted weight."""
    start, goal = pair
    weight = table["weights"][rank_class(grid)][int(near_tie(grid, start, goal))]
    return bool(rng.random() < weight)
