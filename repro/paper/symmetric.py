"""Eight symmetric views beside the paper's walk in ``make paper`` (``--symmetries 8``; not in the paper).

Each map is predicted in the 8 symmetries of the square, the outputs turned back and averaged,
and section 2.4's walk reads the average (``repro.core.views``); the "chosen" rows walk each
view and the average and keep the shortest legal path (``repro.core.choose``, issue 54). The
rows sit beside the paper's one-view rows, never instead of them: the single-path 3x3 table
(with the time per map of one view and of eight), the authors' 10x10 figure maps, and the
multi-path sets for the paper model and the released-style ones.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from repro.config import PAPER
from repro.paper import evaluate
from repro.paper.scoring import Scorer
from repro.registry import FAMILIES, find, shipped

VIEWS = 8
TIMED_MAPS = 100  # maps per cell timed one at a time (a batch of one, as a robot would call it)


# (views, reading) of each row beside the paper's one view: averaged, then chosen (issue 54)
READINGS = ((VIEWS, "mean"), (VIEWS, "best"))


def label(name: str, reading: str = "mean") -> str:
    """A row's name: ``fcn_15, 8 views`` (averaged) or ``fcn_15, 8 views chosen`` (the shortest walk kept)."""
    return f"{name}, {VIEWS} views" + (" chosen" if reading == "best" else "")


def single_views(scorer: Scorer, models: dict[int, Path], tests: dict) -> dict:
    """Per trained and tested size: the 8-view summary and the ms per map of 1 and 8 views."""
    table = {}
    for trained, path in models.items():
        for tested, data in tests.items():
            summary = scorer.single(path, f"text {tested}", data, symmetries=VIEWS, reading="mean")["summary"]
            chosen = scorer.single(path, f"text {tested}", data, symmetries=VIEWS, reading="best")["summary"]
            timed = data.subset(slice(0, TIMED_MAPS))
            times = {
                views: 1000
                * float(np.median(evaluate.time_single_maps(scorer.predictor(path, views), timed)))
                for views in (1, VIEWS)
            }
            table.setdefault(trained, {})[tested] = {
                **summary,
                "chosen": chosen,
                "ms_one_view": times[1],
                "ms_views": times[VIEWS],
            }
    return table


def authors_views(scorer: Scorer, models_dir: Path, data) -> dict:
    """Every shipped model on the authors' 10x10 figure maps, 8 views, no clean-up."""
    return {
        label(name, reading): scorer.single(
            model.keras, "authors' 10x10 figure maps", data, symmetries=views, reading=reading
        )["summary"]
        for name, model in shipped(models_dir).items()
        for views, reading in READINGS
    }


def multi_views(scorer: Scorer, models_dir: Path, multi_sets: dict) -> dict:
    """The paper's multi-path model and the released-style ones on both multi-path sets, 1 and 8 views."""
    table = {}
    for family in FAMILIES:
        model = find(models_dir, PAPER.multi_size, family)
        if model is None:
            continue
        path = model.keras
        for views, reading in ((1, "mean"), *READINGS):
            name = path.stem if views == 1 else label(path.stem, reading)
            table[name] = {
                set_name: scorer.multi(path, f"multi {set_name}", data, symmetries=views, reading=reading)[
                    "rows"
                ]
                for set_name, data in multi_sets.items()
            }
    return table
