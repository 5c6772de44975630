"""Maps a user draws (issue 29; not in the paper): the ``general`` generator of a general-purpose model.

The paper's models learnt on one map family each and plan badly on open ground, rooms and mazes.
The general-purpose model keeps the paper's protocol and network (sections 2.2-2.3) and changes
the data only: each sample draws its map family and its start/goal placement from the mixture
``OURS.general_maps`` and ``OURS.general_pairs`` (shares and names in ``repro/config.py``; the
dataset's seed is ``OURS.general_seed``). The families:

- ``open``: open ground with a few obstacles (density 0-5%);
- ``density``: i.i.d. obstacles at a density drawn from 0 (empty) to 45%;
- ``text``: section 2.2's own maps; ``released``: maps fitted to the authors' release;
- ``rooms``: rooms of 4-8 cells behind one-cell walls, joined by doors 1-2 cells wide;
- ``maze1``, ``maze2``: perfect mazes with corridors 1 and 2 cells wide.

The placements: ``uniform`` (section 2.2's, at least 5 apart), ``far`` (opposite corners or
opposite sides: the long routes users ask for), ``window`` (the goal within
``OURS.general_window_margin`` cells of an edge, as ``repro.core.windows`` poses its passes). Every
sample's A* path is the target, as in section 2.2. ``repro mapstats`` measures a built set.
"""

from __future__ import annotations

import numpy as np

from repro.config import OURS, PAPER
from repro.data import released
from repro.data.grids import random_map, sample_pair
from repro.data.worlds import maze, random_density, rooms


def _open(n, rng):
    return random_density(n, rng, 0.0, 0.05)


def _density(n, rng):
    return random_density(n, rng, 0.0, 0.45)


def _rooms(n, rng):
    return rooms(n, rng, room=int(rng.integers(4, 9)), door=int(rng.integers(1, 3)))


MAPS = {
    "open": _open,
    "density": _density,
    "text": lambda n, rng: random_map(n, rng),
    "released": lambda n, rng: released.released_map(n, rng, "single"),
    "rooms": _rooms,
    "maze1": lambda n, rng: maze(n, rng, corridor=1),
    "maze2": lambda n, rng: maze(n, rng, corridor=2),
}


def _uniform(grid, rng):
    return sample_pair(grid, rng, PAPER.min_start_goal_distance)


def _far(grid, rng):
    """Opposite corners or the middles of opposite sides, moved to the nearest free cell."""
    n = len(grid) - 1
    ends = [((0, 0), (n, n)), ((0, n), (n, 0)), ((0, n // 2), (n, n // 2)), ((n // 2, 0), (n // 2, n))]
    pair = ends[int(rng.integers(len(ends)))]
    free = np.argwhere(grid == 0)
    if len(free) < 2:
        return None
    start, goal = (tuple(int(v) for v in free[np.abs(free - p).sum(axis=1).argmin()]) for p in pair)
    return (start, goal) if start != goal else None


def _window(grid, rng):
    """A start anywhere, the goal within ``OURS.general_window_margin`` cells of one edge."""
    n = len(grid)
    margin = OURS.general_window_margin
    band = np.zeros_like(grid, dtype=bool)
    side = int(rng.integers(4))
    if side == 0:
        band[:margin] = True
    elif side == 1:
        band[-margin:] = True
    elif side == 2:
        band[:, :margin] = True
    else:
        band[:, -margin:] = True
    goals = np.argwhere(band & (grid == 0))
    starts = np.argwhere(grid == 0)
    if not len(goals) or len(starts) < 2:
        return None
    goal = tuple(int(v) for v in goals[int(rng.integers(len(goals)))])
    far = starts[np.hypot(*(starts - goal).T) >= min(PAPER.min_start_goal_distance, n / 2)]
    if not len(far):
        return None
    return tuple(int(v) for v in far[int(rng.integers(len(far)))]), goal


PAIRS = {"uniform": _uniform, "far": _far, "window": _window}


def _pick(mixture, rng) -> str:
    shares = np.array([share for share, _ in mixture], dtype=float)
    return mixture[int(rng.choice(len(mixture), p=shares / shares.sum()))][1]


def general_map(n: int, rng: np.random.Generator, table: str = "single") -> np.ndarray:
    """One map of a family drawn from ``OURS.general_maps`` (``table`` is the registry's; unused)."""
    return MAPS[_pick(OURS.general_maps, rng)](n, rng)


def general_pair(grid: np.ndarray, rng: np.random.Generator):
    """A start and goal by a placement drawn from ``OURS.general_pairs``, or None."""
    return PAIRS[_pick(OURS.general_pairs, rng)](grid, rng)
