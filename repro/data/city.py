"""Street-like maps of our own making (issue 64's benchmark; not in the paper): city blocks.

A robot on a city's streets meets what the MovingAI street maps hold: straight streets of
several widths between blocks of different sizes, crossings, streets that end at a block
(T-junctions) or in a dead end, squares, and short alleys into the blocks that lead nowhere.
``city_blocks`` draws such a map from its ``numpy.random.Generator``; 1 = obstacle (a block).
"""

from __future__ import annotations

import numpy as np

WIDTHS = (2, 3, 4, 6, 8)  # street widths in cells, a lane to an avenue
BLOCKS = (6, 22)  # a block's side in cells, drawn in [low, high)


def _streets(n: int, rng: np.random.Generator) -> list[tuple[int, int]]:
    """[first, past the last) rows (or columns) of each street across the map."""
    at, out = int(rng.integers(0, BLOCKS[0])), []
    while at < n:
        width = int(rng.choice(WIDTHS))
        out.append((at, min(n, at + width)))
        at += width + int(rng.integers(*BLOCKS))
    return out


def city_blocks(
    n: int, rng: np.random.Generator, closed: float = 0.2, squares: int = 3, alleys: int = 60
) -> np.ndarray:
    """An ``n`` x ``n`` city: a grid of streets (``WIDTHS``) round blocks (``BLOCKS``); each stretch
    of street between two crossings closed with probability ``closed`` (so streets end at blocks
    and in dead ends); ``squares`` open squares; ``alleys`` passages one or two cells wide
    between buildings, through a block or ending blind inside it."""
    grid = np.ones((n, n), np.uint8)
    across, down = _streets(n, rng), _streets(n, rng)
    for a, b in across:
        grid[a:b, :] = 0
    for a, b in down:
        grid[:, a:b] = 0
    # close stretches between crossings: the blocks on either side join across the street
    for streets, others, horizontal in ((across, down, True), (down, across, False)):
        bounds = [0, *(b for _, b in others)]
        ends = [a for a, _ in others] + [n]
        for a, b in streets:
            for low, high in zip(bounds, ends):
                if high > low and rng.random() < closed:
                    if horizontal:
                        grid[a:b, low:high] = 1
                    else:
                        grid[low:high, a:b] = 1
    # passages through the blocks between buildings, and blind alleys that end inside a block
    for _ in range(alleys):
        r, c = (int(v) for v in rng.integers(0, n, size=2))
        horizontal, width = bool(rng.integers(2)), int(rng.integers(1, 3))
        length = int(rng.integers(4, 25))
        if horizontal:
            grid[r : r + width, c : c + length] = 0
        else:
            grid[r : r + length, c : c + width] = 0
    for _ in range(squares):
        side_r, side_c = (int(v) for v in rng.integers(10, 26, size=2))
        r, c = int(rng.integers(0, n - side_r)), int(rng.integers(0, n - side_c))
        grid[r : r + side_r, c : c + side_c] = 0
    return grid
