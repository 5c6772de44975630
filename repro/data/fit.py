"""Fitting the released-style generator to the authors' maps (``repro fit-released``).

Four tables go into ``repro/data/released_fit.json``: the obstacle mesh of the multi-path set
and of the 10x10 single-path maps (``repro.data.released``), the start/goal placement of the
10x10 maps (``repro.data.placement``), and the matched generator's acceptance weights, fitted on
released-style draws made with the first three (``repro.data.corridors``). Only the 1000 maps
in ``data/authors/`` are used; the other 1000 of the authors' 10x10 test maps stay held out.
"""

from __future__ import annotations

import numpy as np

from repro.config import PAPER
from repro.data import corridors, placement, released
from repro.data.authors import AUTHORS_DIR, figure_set, multi_set
from repro.files import atomic_write_json


def fit_all(authors_dir=AUTHORS_DIR, draws: int = corridors.FIT_SAMPLES) -> dict:
    """Both obstacle tables, the start/goal placement and the corridor weights, from ``authors_dir``."""
    figures, _ = figure_set(authors_dir)
    table = {
        "multi": released.fit(multi_set(authors_dir).maps),
        "single": released.fit(figures.maps),
        "placement": placement.fit(figures.maps, figures.starts[:, 0], figures.goals),
    }
    mesh, size = released.probabilities(table["single"]), figures.maps.shape[1]

    def draw(rng: np.random.Generator):
        """A released-style sample from these tables (what ``--generator released`` draws)."""
        while True:
            grid = released.released_map(size, rng, mesh)
            pair = placement.draw_pair(grid, rng, table["placement"], PAPER.min_start_goal_distance)
            if pair is not None:
                return grid, *pair

    target = corridors.features(figures.maps, figures.starts[:, 0], figures.goals)
    table["corridors"] = corridors.fit(target, corridors.drawn_features(draw, draws))
    return table


def write_fit(authors_dir=AUTHORS_DIR, path=released.FIT_FILE, draws: int = corridors.FIT_SAMPLES) -> dict:
    """Refit and write the tables; the next draw in this process reads the new ones."""
    table = fit_all(authors_dir, draws)
    atomic_write_json(path, table)
    released.forget_tables()
    return table
