"""The coarse map of the windows' route (``repro.core.windows``): the map pooled so
that its route fits the network's window, and the passages that pooling must not lose. numpy only.
"""

from __future__ import annotations

import numpy as np

from repro.core.grid import Grid, Movement


def coarse_grid(
    grid: np.ndarray, factor: int, blocked_share: float = 0.5, corridors: bool = False
) -> np.ndarray:
    """The map pooled by ``factor``: a coarse cell is blocked where at least ``blocked_share``
    (``WindowsConfig.coarse_blocked_share``) of its cells is; cells past the map's edge count as
    blocked.

    With ``corridors`` (``_route`` asks for it where the share alone cuts the route), a mostly
    blocked cell stays free where
    a passage crosses it: a connected group of its free cells touching two of its sides (a
    1-wide corridor through a 4 x 4 block is 4 of its 16 cells). Pooling by share alone loses
    every corridor narrower than half a block, and with it the coarse route of a maze.
    """
    rows, cols = grid.shape
    up_rows, up_cols = -(-rows // factor) * factor, -(-cols // factor) * factor
    padded = np.ones((up_rows, up_cols), np.float32)
    padded[:rows, :cols] = grid
    blocks = padded.reshape(up_rows // factor, factor, up_cols // factor, factor).transpose(0, 2, 1, 3)
    coarse = (blocks.mean(axis=(2, 3)) >= blocked_share).astype(np.uint8)
    if corridors:
        for r, c in np.argwhere(coarse & (blocks.min(axis=(2, 3)) == 0)):
            coarse[r, c] = 0 if _crossed(blocks[r, c]) else 1
    return coarse


def _crossed(block: np.ndarray) -> bool:
    """Whether a group of free cells, connected by king moves, touches two sides of ``block``."""
    size = block.shape[0]
    world = Grid(block, Movement.ANY)  # any king move joins two free cells
    free = {(int(r), int(c)) for r, c in np.argwhere(block == 0)}
    while free:
        stack, sides = [free.pop()], set()
        while stack:
            r, c = stack.pop()
            sides.update(
                side
                for side, on in (
                    ("top", r == 0),
                    ("bottom", r == size - 1),
                    ("left", c == 0),
                    ("right", c == size - 1),
                )
                if on
            )
            for cell, _ in world.neighbours((r, c)):
                if cell in free:
                    free.discard(cell)
                    stack.append(cell)
        if len(sides) >= 2:
            return True
    return False


def coarse_factor(shape, window: int, factor_max: int) -> int:
    """The pooling factor: the smallest that brings the map within the window, at most
    ``factor_max`` (``WindowsConfig.coarse_factor_max``; larger maps take several coarse levels)."""
    return min(factor_max, max(2, -(-max(shape) // window)))
