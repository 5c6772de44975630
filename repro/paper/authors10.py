"""The paper's single-path numbers on the authors' own 10x10 test maps (section 3, Fig. 4 left).

The paper's 99.9 / 97.5 / 1.09 (10x10 model on 10x10 maps) were measured on maps whose start and
goal are far apart and often on the border. ``data/authors/maze_10x10_figures.npz`` holds 1000 of
those maps with the authors' network output read back from their figures. Here every shipped
model and the authors' network are walked by the same code (section 2.4), with and without the
authors' clean-up, and scored against our A* optimum; OP is also split by A* path length.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from repro.config import OURS
from repro.core.metrics import is_optimal, summarize
from repro.data import authors
from repro.data.dataset import Dataset
from repro.data.mapstats import LENGTH_BINS, length_bin
from repro.paper import evaluate
from repro.paper.faithful import CHOSEN_ROW, FAITHFUL
from repro.paper.scoring import Scorer
from repro.registry import shipped

AUTHORS_NETWORK = "the authors' network (read back from their figures)"


def figure_maps(
    limit: int | None = None, authors_dir=authors.AUTHORS_DIR
) -> tuple[Dataset, Dataset, np.ndarray]:
    """(their maps with our A* optimum as lengths, the same with their A* lengths, their network's output)."""
    theirs, output = authors.figure_set(authors_dir, reference="theirs")
    if limit:
        theirs, output = theirs.subset(slice(0, limit)), output[:limit]
    ours = authors.optimum_lengths(theirs.maps, theirs.starts, theirs.goals)
    data = Dataset(theirs.maps, theirs.starts, theirs.goals, theirs.paths, ours, theirs.manifest)
    return data, theirs, np.nan_to_num(output, nan=0.0)  # start and goal carry no dot; the walk zeroes them


def authors_ten(
    scorer: Scorer, models_dir: Path, limit: int | None = None, authors_dir=authors.AUTHORS_DIR
) -> dict:
    """Rows per model and clean-up, the per-length OP, and how often their A* is not optimal."""
    data, theirs, network_output = figure_maps(limit, authors_dir)
    ours = data.lengths
    rows, per_length = {}, {}
    for cleanup in (False, True):
        scored = evaluate.score_paths(data, network_output, 1, cleanup=cleanup)
        label = AUTHORS_NETWORK + (" + clean-up" if cleanup else "")
        rows[label] = summarize(scored["fcn_lengths"][:, 0], ours[:, 0])
        if not cleanup:
            per_length[AUTHORS_NETWORK] = _op_by_length(scored["fcn_lengths"][:, 0], ours[:, 0])
            walked = scored["fcn_lengths"][:, 0]
    best, best_op = None, -1.0
    for path in (model.keras for model in shipped(models_dir).values()):
        for cleanup in (False, True):
            outcome = scorer.single(path, "authors' 10x10 figure maps", data, cleanup=cleanup)
            rows[path.stem + (" + clean-up" if cleanup else "")] = outcome["summary"]
            if not cleanup and outcome["summary"]["op"] > best_op:
                best, best_op = path.stem, outcome["summary"]["op"]
                per_length[path.stem] = _op_by_length(outcome["fcn_lengths"][:, 0], ours[:, 0])
    faithful = shipped(models_dir).get(FAITHFUL)
    if faithful is not None:  # the chosen reading of 8 views (issue 54): README's headline row
        outcome = scorer.single(
            faithful.keras, "authors' 10x10 figure maps", data, symmetries=8, reading="best"
        )
        rows[CHOSEN_ROW] = outcome["summary"]
    per_length = {name: per_length[name] for name in (best, AUTHORS_NETWORK) if name}
    difference = theirs.lengths[:, 0] - ours[:, 0]
    # Where their network is not optimal, is its path as long as their own (non-optimal) A*'s?
    missed = np.isfinite(walked) & ~is_optimal(walked, ours[:, 0])
    copies = np.abs(walked[missed] - theirs.lengths[missed, 0]) <= OURS.length_tolerance
    return {
        "rows": rows,
        "best_model": best,
        "op_by_length": per_length,
        "maps_per_length": _counts(ours[:, 0]),
        "ground_truth": {
            "maps": len(data),
            "theirs_longer": int((difference > OURS.length_tolerance).sum()),
            "ours_longer": int((difference < -OURS.length_tolerance).sum()),
            "max_excess": float(difference.max()),
            "network_non_optimal": int(missed.sum()),
            "network_as_long_as_their_astar": int(copies.sum()),
        },
    }


def _op_by_length(fcn_lengths, optimum) -> dict:
    """OP % within found paths, per A* length bin."""
    bins = length_bin(optimum)
    found = np.isfinite(fcn_lengths)
    optimal = is_optimal(fcn_lengths, optimum)
    out = {}
    for index, label in enumerate(LENGTH_BINS):
        here = (bins == index) & found
        out[label] = 100.0 * float(optimal[here].sum() / here.sum()) if here.any() else None
    return out


def _counts(optimum) -> dict:
    counts = np.bincount(length_bin(optimum), minlength=len(LENGTH_BINS))
    return dict(zip(LENGTH_BINS, counts.tolist(), strict=True))
