"""Fitting the released-style generator to the authors' maps (``repro fit-released``).

Three tables go into ``repro/data/released_fit.json``: the obstacle mesh of the multi-path set
and of the 10x10 single-path maps (``repro.data.released``), and the start/goal placement of
the 10x10 maps (``repro.data.placement``). Only the 1000 maps in ``data/authors/`` are used;
the other 1000 of the authors' 10x10 test maps stay held out.
"""

from __future__ import annotations

from repro.data import placement, released
from repro.data.authors import AUTHORS_DIR, figure_set, multi_set
from repro.files import atomic_write_json


def fit_all(authors_dir=AUTHORS_DIR) -> dict:
    """Both obstacle tables and the start/goal placement, from the authors' sets in ``authors_dir``."""
    figures, _ = figure_set(authors_dir)
    return {
        "multi": released.fit(multi_set(authors_dir).maps),
        "single": released.fit(figures.maps),
        "placement": placement.fit(figures.maps, figures.starts[:, 0], figures.goals),
    }


def write_fit(authors_dir=AUTHORS_DIR, path=released.FIT_FILE) -> dict:
    """Refit and write the tables; the next draw in this process reads the new ones."""
    table = fit_all(authors_dir)
    atomic_write_json(path, table)
    released.forget_tables()
    return table
