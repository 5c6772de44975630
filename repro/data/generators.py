"""Sample generators of section 2.2: one map, its start(s) and goal, and the A* ground truth.

Map families, one ``Generator`` each in ``GENERATORS``:

- ``text``: what section 2.2 says, i.i.d. obstacles with p_o = 0.6 (repaired) and uniform
  start/goal pairs at least 5 apart;
- ``released``: maps like the authors' own (``repro.data.released``), and on single-path maps
  start/goal pairs placed like theirs (``repro.data.placement``);
- ``matched``: ``released`` single-path samples kept with fitted weights, so that their loops
  and near ties match the authors' 10x10 maps too (``repro.data.corridors``); its multi-path
  maps are ``released``'s;
- ``general`` (not in the paper): a mixture from open ground to mazes with far-apart and
  window-edge placements (``repro.data.general``), for a general-purpose model.

Every maker takes the sample's own ``numpy.random.Generator``, so sample i depends on (seed, i)
alone. Multi-path maps keep the paper's fixed corner starts and centre goal.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from repro.config import GENERATORS as GENERATOR_NAMES
from repro.config import OURS, PAPER
from repro.core.astar import astar
from repro.data import corridors, general, placement, released
from repro.data.grids import random_map, sample_pair


@dataclass(frozen=True)
class Generator:
    """One map family: how it draws a map, and how it places a single path's start and goal."""

    # (size, rng, table) -> map; table "single" or "multi" picks the released-style fit
    draw_map: Callable[[int, np.random.Generator, str], np.ndarray]
    # (map, rng) -> (start, goal), or None when this draw failed
    draw_pair: Callable[[np.ndarray, np.random.Generator], tuple | None]
    # (map, (start, goal), rng) -> whether a drawn single-path sample is kept; None keeps all
    accept: Callable[[np.ndarray, tuple, np.random.Generator], bool] | None = None


def _uniform_pair(grid: np.ndarray, rng: np.random.Generator):
    return sample_pair(grid, rng, PAPER.min_start_goal_distance)


def _released_pair(grid: np.ndarray, rng: np.random.Generator):
    return placement.draw_pair(grid, rng, released.fitted("placement"), PAPER.min_start_goal_distance)


def _matched_accept(grid: np.ndarray, pair: tuple, rng: np.random.Generator) -> bool:
    return corridors.accept(grid, pair, rng, released.fitted("corridors"))


GENERATORS: dict[str, Generator] = {
    "text": Generator(lambda size, rng, table: random_map(size, rng), _uniform_pair),
    "released": Generator(released.released_map, _released_pair),
    "matched": Generator(released.released_map, _released_pair, _matched_accept),
    "general": Generator(general.general_map, general.general_pair),
}
assert tuple(GENERATORS) == GENERATOR_NAMES, "config.GENERATORS names the registry's entries"


def make_single_sample(
    size: int, rng: np.random.Generator, generator: str = "text", tie_break: str = PAPER.tie_break
):
    """One single-path sample: map, start, goal and the A* path (section 2.2).

    ``tie_break`` picks the target among equally short paths (``repro.core.astar``); it draws
    nothing from ``rng``, so both rules give the same maps, starts and goals.
    """
    family = GENERATORS[generator]
    while True:
        grid = family.draw_map(size, rng, "single")
        for _ in range(OURS.pair_attempts):
            pair = family.draw_pair(grid, rng)
            if pair is None:
                continue
            path = astar(grid, *pair, tie_break=tie_break)
            if path is None:
                continue
            if family.accept is None or family.accept(grid, pair, rng):
                return grid, [pair[0]], pair[1], [path]
            break  # rejected: the weights are of (map, pair), so a new map and a new pair


def make_multi_sample(
    size: int, rng: np.random.Generator, generator: str = "text", tie_break: str = PAPER.tie_break
):
    """One multi-path sample: fixed corner starts and centre goal, every start reachable."""
    scale = (size - 1) / (PAPER.multi_size - 1)
    starts = [(round(r * scale), round(c * scale)) for r, c in PAPER.multi_starts]
    goal = (size // 2, size // 2)
    while True:
        grid = GENERATORS[generator].draw_map(size, rng, "multi")
        if grid[goal] or any(grid[s] for s in starts):
            continue
        paths = [astar(grid, s, goal, tie_break=tie_break) for s in starts]
        if all(p is not None for p in paths):
            return grid, starts, goal, paths


def make_mixed_sample(
    size: int,
    rng: np.random.Generator,
    generator: str = "text",
    max_starts: int = 3,
    tie_break: str = PAPER.tie_break,
):
    """1 to ``max_starts`` random starts to one goal (section 4's proposal; not in the paper).

    Starts are distinct free cells at distance >= 5 from the goal, each reaching it; the
    training target is the union of their A* paths. Unused start slots are (-1, -1). Maps use
    the multi-path fit, since these sets train for the multi-path test.
    """
    count = int(rng.integers(1, max_starts + 1))
    draw_map = GENERATORS[generator].draw_map
    while True:
        grid = draw_map(size, rng, "multi")
        pair = _uniform_pair(grid, rng)
        if pair is None:
            continue
        goal, starts = pair[1], [pair[0]]
        for _ in range(OURS.pair_attempts):
            if len(starts) == count:
                break
            extra = _uniform_pair(grid, rng)
            if (
                extra
                and extra[0] not in starts
                and math.dist(extra[0], goal) >= PAPER.min_start_goal_distance
            ):
                starts.append(extra[0])
        paths = [astar(grid, s, goal, tie_break=tie_break) for s in starts]
        if len(starts) == count and all(p is not None for p in paths):
            pad = max_starts - count
            return grid, starts + [(-1, -1)] * pad, goal, paths + [None] * pad


def make_chunk(job):
    """Samples ``indices`` of one set: the unit of work of ``dataset.build``'s process pool."""
    size, multi, seed, indices, generator, max_starts, tie_break, dims = job
    if dims == 3:
        from repro.data.maps3d import make_sample3

        return [make_sample3(size, np.random.default_rng([seed, i]), tie_break) for i in indices]
    if max_starts > 1:
        return [
            make_mixed_sample(size, np.random.default_rng([seed, i]), generator, max_starts, tie_break)
            for i in indices
        ]
    maker = make_multi_sample if multi else make_single_sample
    return [maker(size, np.random.default_rng([seed, i]), generator, tie_break) for i in indices]
