"""After each epoch, the figure (issue 68): section 2.5's SR and OP and the journal's share within
10% of the optimum, on the first test maps of the run's own dataset, one view, with and without
the authors' loop and zig-zag removal (their release cleans every walk; the paper's text does not).

The network's outputs come from ``model.predict`` on the training process's own model (inference
mode: dropout off, batch normalisation's moving statistics), the paths from section 2.4's walk,
the optima from the dataset's A* lengths. Not in the paper: our choice, so that a run that spans
sessions says after every epoch how far it is from the journal's claim.
"""

from __future__ import annotations

import math

import numpy as np

from repro.core.astar import path_length
from repro.core.grid import encode_batch
from repro.core.metrics import scored
from repro.core.reconstruct import Cleanup, reconstruct_path


def walked_lengths(outputs: np.ndarray, data, cleanup: bool) -> np.ndarray:
    """Each map's walked path length on its output (inf where the walk finds no path)."""
    lengths = np.full(len(data), math.inf)
    how = Cleanup.PATH if cleanup else Cleanup.NONE
    for i in range(len(data)):
        start, goal = tuple(data.starts[i, 0]), tuple(data.goals[i])
        path = reconstruct_path(outputs[i], data.maps[i], start, goal, cleanup=how)
        if path is not None:
            lengths[i] = path_length(path)
    return lengths


class EpochScore:
    """Scores a model on the first ``maps`` samples of ``test`` (a ``Dataset`` split, one start
    each): ``{"maps", "one_view": {sr, op, within_10}, "cleaned": {...}}``."""

    def __init__(self, test, maps: int):
        self.data = test.subset(slice(0, maps))
        self.x = encode_batch(self.data.maps, self.data.starts, self.data.goals)
        self.best = self.data.lengths[:, 0]

    def __call__(self, model) -> dict:
        outputs = model.predict(self.x, batch_size=64, verbose=0)[..., 0]
        figure = {"maps": len(self.data)}
        for name, cleanup in (("one_view", False), ("cleaned", True)):
            s = scored(walked_lengths(outputs, self.data, cleanup), self.best)
            figure[name] = {k: round(float(s[k]), 2) for k in ("sr", "op", "within_10")}
        return figure


def line(figure: dict) -> str:
    """The figure in one log line."""
    one, clean = figure["one_view"], figure["cleaned"]
    return (
        f"first {figure['maps']} test maps, one view: SR {one['sr']:.1f} OP {one['op']:.1f} "
        f"within 10% {one['within_10']:.1f}; with the authors' clean-up: SR {clean['sr']:.1f} "
        f"OP {clean['op']:.1f} within 10% {clean['within_10']:.1f}"
    )
