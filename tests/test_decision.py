"""Issue 47's decision (``repro.paper.decision``): two trainings' runs compared on OP by an exact
permutation test, deciding only on section 2.3's five runs each."""

from __future__ import annotations

import json
from itertools import combinations

import numpy as np
import pytest

from repro.files import InputError


def record(name, ops, finished=None):
    finished = finished or [True] * len(ops)
    return {"name": name, "runs": [{"op": op, "finished": f} for op, f in zip(ops, finished)]}


def test_two_against_two_counts_the_six_splits_by_hand():
    from repro.paper.decision import compare

    # pooled 1, 2, 3, 4: of the six ways to pick two as "new", only (3, 4) has a difference of
    # means as large as the observed +2, so p = 1/6; both new runs beat both old ones
    c = compare(record("new", [3.0, 4.0]), record("old", [1.0, 2.0]))
    assert c["p"] == pytest.approx(1 / 6) and c["pairs_won"] == 1.0
    assert (c["new_mean"], c["old_mean"]) == (3.5, 1.5) and not c["decided"] and not c["beats"]


def test_the_p_value_equals_an_independent_count_over_every_split_with_ties():
    from repro.paper.decision import compare

    new, old = [95.7, 94.9, 94.6, 95.2, 94.6], [94.6, 94.9, 94.6, 93.7, 94.3]
    pool = np.array(new + old)
    observed = np.mean(new) - np.mean(old)
    diffs = [pool[list(s)].mean() - np.delete(pool, list(s)).mean() for s in combinations(range(10), 5)]
    expected = np.mean([d >= observed - 1e-12 for d in diffs])
    c = compare(record("new", new), record("old", old))
    assert c["p"] == pytest.approx(expected) and len(diffs) == 252
    # the pairs: 95.7 and 95.2 beat all five, each 94.6 beats two and ties two, 94.9 beats four, ties one
    assert c["pairs_won"] == pytest.approx((5 + 5 + 2 * (2 + 1) + 4.5) / 25)


def test_five_runs_each_all_above_the_old_decide_a_beat_and_overlapping_ones_do_not():
    from repro.paper.decision import compare, comparison_text

    old = record("fcn_10_released", [94.6, 94.87, 94.6, 93.69, 94.28])
    above = compare(record("fcn_10_released_authors", [95.0, 95.1, 95.2, 95.3, 95.7]), old)
    assert above["decided"] and above["beats"] and above["p"] == pytest.approx(1 / 252)
    assert "the runs of fcn_10_released_authors beat those of fcn_10_released" in comparison_text(above)
    mixed = compare(record("fcn_10_released_authors", [95.7, 94.87, 93.2, 94.0, 94.5]), old)
    assert mixed["decided"] and not mixed["beats"] and mixed["p"] > 0.05
    assert "do not beat those of fcn_10_released" in comparison_text(mixed)


def test_unfinished_runs_do_not_count_and_too_few_decide_nothing():
    from repro.paper.decision import compare, comparison_text

    old = record("old", [94.6, 94.87, 94.6, 93.69, 94.28])
    running = compare(record("new", [99.0, 95.7, 94.87], [False, True, True]), old)
    assert running["new_runs"] == 2 and running["new_mean"] == pytest.approx((95.7 + 94.87) / 2)
    assert "Provisional: the decision waits for 5 finished runs each" in comparison_text(running)
    alone = compare(record("new", [95.7]), old)
    assert alone["p"] is None and "too few to compare" in comparison_text(alone)


def test_against_a_record_that_is_not_there_is_one_line_before_anything_is_scored(tmp_path):
    from repro.paper.runs import write_runs

    with pytest.raises(InputError, match="--against fcn_99: no .*runs_fcn_99.json: score it first"):
        write_runs(tmp_path / "nowhere", tmp_path, against="fcn_99")


def test_make_paper_prints_the_comparison_under_the_runs_that_name_another(tmp_path):
    from repro.paper.report import tables_markdown
    from tests.conftest import ROOT

    results = json.loads((ROOT / "results" / "results.json").read_text())
    row = {"finished": True, "stopped_by": "early stopping", "adopted": False, "hours": 1.0, "precision": "x"}
    row.update(epochs=60, best_epoch=50, best_val_accuracy=0.99, sr=100.0, op_views=97.0, sr_views=100.0)
    runs = {
        name: {
            "name": name,
            "maps": 1000,
            "views": 8,
            "best_run": 0,
            "runs": [{**row, "run": i, "seed": i, "op": op} for i, op in enumerate(ops)],
        }
        for name, ops in (("old", [94.0, 94.5]), ("new", [95.5, 96.0]))
    }
    runs["new"]["against"] = "old"
    text = tables_markdown({**results, "runs": runs})
    figures = "mean 95.75 over 2 runs against 94.25"
    assert f"Against the runs of old (OP with the paper's walk, finished runs): {figures}" in text
    assert text.count("Against the runs of old") == 1 and "p = 0.167" in text
