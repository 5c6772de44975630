"""The authors' released multi-path test set (section 2.2's second dataset; format in NOTES.md).

1000 maps of 15x15, one row a map, row-major, 1 = obstacle, and the A* path maps from three
corner starts to the centre, read into the same ``Dataset`` structure as our own sets.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from repro.astar import astar, path_length
from repro.dataset import Dataset, statistics

RELEASED_FILES = ("outputs.dat", "outputs_2.dat", "outputs_3.dat")
RELEASED_STARTS = ((0, 0), (14, 0), (0, 14))  # the order of the three outputs files
RELEASED_GOAL = (7, 7)


def read_released(directory) -> Dataset:
    """The authors' 1000 15x15 maps and their A* path maps, as a ``Dataset``.

    Their files hold path maps, not sequences; a path's length is the shortest route that stays
    on its own path cells, which is the length of the path the map draws.
    """
    directory = Path(directory)
    if not (directory / "inputs.dat").is_file():
        raise ValueError(f"{directory} holds no inputs.dat: not the released multi-path set")
    maps = _read_dat(directory / "inputs.dat")
    count, n = len(maps), maps.shape[1]
    paths = np.stack([_read_dat(directory / name) for name in RELEASED_FILES], axis=1)
    starts = np.tile(np.array(RELEASED_STARTS, dtype=np.int64), (count, 1, 1))
    goals = np.tile(np.array(RELEASED_GOAL, dtype=np.int64), (count, 1))
    lengths = np.empty((count, len(RELEASED_FILES)))
    for i in range(count):
        for k, start in enumerate(RELEASED_STARTS):
            own = astar(1 - paths[i, k], start, RELEASED_GOAL, corner_cutting="any")
            lengths[i, k] = path_length(own) if own is not None else math.nan
    manifest = {"source": "authors' release", "size": n, "samples": count, "multi": True}
    dataset = Dataset(maps, starts, goals, paths, lengths, manifest)
    dataset.manifest.update(statistics(dataset))
    return dataset


def _read_dat(path) -> np.ndarray:
    values = np.loadtxt(path, dtype=np.float64, ndmin=2)
    side = math.isqrt(values.shape[1])
    if side * side != values.shape[1]:
        raise ValueError(f"{path}: rows of {values.shape[1]} numbers are not square maps")
    return values.reshape(len(values), side, side).astype(np.uint8)
