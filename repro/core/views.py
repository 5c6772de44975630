"""Symmetric views of a map (not in the paper): the square's 8 symmetries, and their averaged output.

Planning commutes with the 8 symmetries of the square: turned or mirrored, the moves, their
costs and the corner rule of section 2.2 are the same. The network, which learnt no such
invariance, errs differently in each view. ``Views`` shows it the map in 1, 4 (quarter turns)
or 8 (turns and mirrors) views, undoes each transform on the output and averages, so a cell that
one view leaves weak is held up by the others; the walk of section 2.4 then reads the average
in the map's own frame, unchanged (``--views mean``). ``each_view`` gives every view's output
apart, for the chosen reading (``--views best``, ``repro.core.choose``).

A 3D map (z, row, col; issue 56) turns in its (row, col) plane, every floor alike: the 26 moves,
their costs and the axis-by-axis corner rule of ``repro.core.moves`` are the same in each view, and a
map of columns standing on the floor stays one (turning z would stand them on the ceiling, maps
the network never saw). numpy only.
"""

from __future__ import annotations

import numpy as np

from repro.config import SYMMETRY_COUNTS
from repro.core.memory import check_memory
from repro.core.predictor import Layer, Predictor
from repro.files import InputError, OptionError


def turn(x: np.ndarray, symmetry: int, inverse: bool = False, axes=(0, 1)) -> np.ndarray:
    """One of the square's 8 symmetries (``symmetry`` // 4 transposes, % 4 quarter turns) on
    ``axes`` (the first two by default; a batch turns on (1, 2))."""
    quarter, mirrored = symmetry % 4, symmetry >= 4
    if inverse:
        x = np.swapaxes(x, *axes) if mirrored else x
        return np.rot90(x, -quarter, axes=axes)
    x = np.rot90(x, quarter, axes=axes)
    return np.swapaxes(x, *axes) if mirrored else x


def cell_maps(shape, symmetry: int):
    """(into view ``symmetry`` of a map of ``shape``, back into the map's frame): each a function
    of one (row, col) cell, as ``turn`` moves the cells."""
    index = turn(np.arange(shape[0] * shape[1]).reshape(shape), symmetry)
    where = np.argsort(index.ravel())

    def forward(cell):
        return tuple(int(v) for v in divmod(int(where[cell[0] * shape[1] + cell[1]]), index.shape[1]))

    def back(cell):
        return tuple(int(v) for v in divmod(int(index[cell]), shape[1]))

    return forward, back


class Views(Layer):
    """``inner``'s output averaged over ``count`` symmetric views of each map.

    The views of a batch go through ``inner`` as one batch per view shape (a square map: one
    batch of B x count maps; a fixed-size file then runs them one by one, as it runs any batch).
    """

    def __init__(self, inner: Predictor, count: int):
        if count not in SYMMETRY_COUNTS:
            raise OptionError(
                "symmetries", f"must be one of {', '.join(map(str, SYMMETRY_COUNTS))}, got {count}"
            )
        super().__init__(inner)
        self.count = count
        if count > 1 and inner.map_shape is not None and inner.map_shape[-2] != inner.map_shape[-1]:
            raise InputError(f"{inner.name} takes {inner.map_shape} maps only: its turned views do not fit")

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self.count == 1:
            self._check(x)
            return self.inner(x)
        return np.mean(self.each_view(x), axis=0, dtype=np.float64).astype(np.float32)

    def _check(self, x: np.ndarray) -> None:
        # every pass, single or in windows, is checked before it runs (a fixed-size file runs its
        # batch map by map, so one map is what it holds at once)
        maps, views = (len(x), self.count) if self.batches else (1, 1)
        check_memory(x.shape[1:-1], self.backend, maps=maps, views=views)

    def each_view(self, x: np.ndarray, symmetries=None) -> np.ndarray:
        """(views, B, n, m), or (views, B, z, n, m) for 3D maps: each view's output turned back
        into the map's frame, view 0 the map as it is (the chosen reading of
        ``repro.core.choose`` walks each one); ``symmetries`` picks some of the views (all
        ``count`` by default), in that order."""
        self._check(x)
        wanted = list(range(self.count) if symmetries is None else symmetries)
        if wanted == [0]:
            return self.inner(x)[None]
        x = np.asarray(x, dtype=np.float32)
        planes = (x.ndim - 3, x.ndim - 2)  # (row, col): a 3D map's every floor turns alike
        views = {s: np.ascontiguousarray(turn(x, s, axes=planes)) for s in wanted}
        outputs: dict = {}
        for shape in {v.shape for v in views.values()}:
            chosen = [s for s in wanted if views[s].shape == shape]
            y = self.inner(np.concatenate([views[s] for s in chosen]))
            for k, s in enumerate(chosen):
                outputs[s] = turn(y[k * len(x) : (k + 1) * len(x)], s, inverse=True, axes=planes)
        return np.stack([outputs[s] for s in wanted])
