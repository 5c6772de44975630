"""The moves of section 2.2, and of its 3D extension (section 4, the authors' release): one
neighbourhood, one step cost and one corner rule for both dimensions.

A cell has 8 neighbours in 2D and 26 in 3D. A step's kind is how many axes it changes (1, 2 or
3) and it costs sqrt(kind): 1 and sqrt 2 in the plane, sqrt 3 for a cube diagonal. A diagonal
step can be taken axis by axis in several orders, each passing intermediate cells (one for an
edge diagonal, two for a cube diagonal); the corner rule (``Movement``) asks which of those
orders must pass free cells only. In a plane the paper's rule ("some order") is exactly section
2.2's: a diagonal is refused only between two diagonal obstacles. In 3D it is our choice (not in
the paper): the rule that keeps a body out of every solid corner. numpy only.
"""

from __future__ import annotations

import functools
import itertools
import math
from enum import StrEnum

import numpy as np

from repro.files import InputError

# The neighbourhoods in a fixed order: A* and the walk iterate in it, so every tie between
# equally good moves is broken the same way on every run. 2D: N, NE, E, SE, S, SW, W, NW (the
# order every 2D target was drawn in); 3D: z, then row, then col, each -1, 0, 1.
MOVES: dict[int, tuple[tuple[int, ...], ...]] = {
    2: ((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1)),
    3: tuple(m for m in itertools.product((-1, 0, 1), repeat=3) if any(m)),
}
STEP_LENGTHS = (0.0, 1.0, math.sqrt(2.0), math.sqrt(3.0))  # by a step's kind


class Movement(StrEnum):
    """Which diagonal steps are legal: the one corner rule of A*, the walk and validation."""

    PAPER = "paper"  # section 2.2: some axis-by-axis order of the step passes free cells only
    NONE = "none"  # no corner cutting: every order does (in 2D both side cells free, MovingAI's rule)
    # Every diagonal: it measures the length of a drawn path map, where every cell off the
    # path counts as blocked.
    ANY = "any"

    @classmethod
    def parse(cls, name) -> Movement:
        try:
            return cls(name)
        except ValueError:
            names = ", ".join(m.value for m in cls)
            raise InputError(f"movement rule must be one of {names}, got {name!r}") from None

    def permits(self, free_orders) -> bool:
        """Whether a diagonal step is legal, given for each order of taking it axis by axis
        whether every cell that order passes is free."""
        if self is Movement.PAPER:
            return any(free_orders)
        if self is Movement.NONE:
            return all(free_orders)
        return True

    def allows(self, side1, side2) -> bool:
        """``permits`` for an edge diagonal, given its two side cells (1 = obstacle)."""
        return self.permits((not side1, not side2))

    def allows_all(self, side1: np.ndarray, side2: np.ndarray) -> np.ndarray:
        """``allows`` over arrays of side cells at once (the windows' labelling and graph)."""
        side1, side2 = side1.astype(bool), side2.astype(bool)
        if self is Movement.PAPER:
            return ~(side1 & side2)
        if self is Movement.NONE:
            return ~(side1 | side2)
        return np.ones(side1.shape, bool)


def orders(move: tuple[int, ...]) -> tuple[tuple[tuple[int, ...], ...], ...]:
    """For each order in which a diagonal ``move``'s axes can be stepped one at a time, the
    intermediate offsets it passes (one for an edge diagonal, two for a cube diagonal)."""
    axes = [i for i in range(len(move)) if move[i]]
    routes = set()
    for order in itertools.permutations(axes):
        offset, passed = [0] * len(move), []
        for axis in order[:-1]:
            offset[axis] = move[axis]
            passed.append(tuple(offset))
        routes.add(tuple(passed))
    return tuple(sorted(routes))


# How a move's corner rule is checked on a flat index (``rules``): no cell beside it counts (a
# straight step, or Movement.ANY); an edge diagonal's two side cells, one free (the paper's rule)
# or both; a cube diagonal's orders, one free or every one.
FREE, SIDES_EITHER, SIDES_BOTH, ORDERS_EITHER, ORDERS_ALL = range(5)


@functools.lru_cache(maxsize=64)
def rules(dims: int, movement: Movement, strides: tuple[int, ...]):
    """Per move of ``MOVES[dims]``: (its offset on a flat index with ``strides``, its kind, how its
    corner rule is checked, then the two side offsets of an edge diagonal, or a cube diagonal's
    orders as offsets and None). ``Movement.permits`` is the rule these checks write out."""
    out = []
    either = movement is Movement.PAPER
    for move in MOVES[dims]:
        kind = sum(map(abs, move))
        offset = sum(m * s for m, s in zip(move, strides))
        routes = tuple(tuple(sum(o * s for o, s in zip(cell, strides)) for cell in r) for r in orders(move))
        if kind == 1 or movement is Movement.ANY:
            out.append((offset, kind, FREE, None, None))
        elif kind == 2:
            out.append((offset, kind, SIDES_EITHER if either else SIDES_BOTH, routes[0][0], routes[1][0]))
        else:
            out.append((offset, kind, ORDERS_EITHER if either else ORDERS_ALL, routes, None))
    return tuple(out)
