"""Issue 47's decision by the numbers: do the runs of one training beat another's on section 2.5's
optimal-path rate (the paper's walk, the authors' 10x10 figure maps)?

Section 2.3 ships the best of five runs and says nothing of how far runs of one protocol spread;
the five of fcn_10_released spread over 1.19 points of OP, so one run of another kind of target
cannot beat them. Not in the paper: our choice of test. The finished runs' OP of both trainings
are pooled and every split of the pool into groups of their sizes is counted (an exact
permutation test of the difference of means, ``scipy.stats.permutation_test``): its p-value is
the share of splits whose difference is at least the one observed. The new runs beat the old
when both have finished section 2.3's five runs and that share is at most ``ALPHA``; with fewer
the comparison is printed as provisional and decides nothing.
"""

from __future__ import annotations

import numpy as np

from repro.config import PAPER
from repro.paper.runs import finished_op

ALPHA = 0.05  # not in the paper: our choice, the usual one-sided level


def _mean_difference(new, old, axis=-1):
    return np.mean(new, axis=axis) - np.mean(old, axis=axis)


def compare(new: dict, old: dict) -> dict:
    """The finished runs of ``new`` against those of ``old`` (both records of ``repro runs``) on
    OP with the paper's walk: their means, the share of (new, old) pairs the new run wins (a tie
    counts half), the exact one-sided permutation p-value, and whether that decides."""
    from scipy.stats import permutation_test

    a, b = finished_op(new), finished_op(old)
    result = {
        "new": new["name"],
        "old": old["name"],
        "new_runs": len(a),
        "old_runs": len(b),
        "runs": PAPER.runs,
    }
    if len(a) < 2 or len(b) < 2:
        return {**result, "p": None, "decided": False, "beats": False}
    test = permutation_test(
        (a, b),
        _mean_difference,
        permutation_type="independent",
        alternative="greater",
        n_resamples=np.inf,  # every split: 252 for five against five
        vectorized=True,
    )
    wins = sum((x > y) + 0.5 * (x == y) for x in a for y in b)
    decided = len(a) >= PAPER.runs and len(b) >= PAPER.runs
    return {
        **result,
        "new_mean": float(np.mean(a)),
        "old_mean": float(np.mean(b)),
        "pairs_won": wins / (len(a) * len(b)),
        "p": float(test.pvalue),
        "decided": decided,
        "beats": decided and test.pvalue <= ALPHA,
    }


def comparison_text(c: dict) -> str:
    """``compare``'s verdict in one paragraph."""
    if c["p"] is None:
        return (
            f"Against the runs of {c['old']}: {c['new_runs']} and {c['old_runs']} runs finished, "
            f"too few to compare (two at least each; the decision waits for {c['runs']} each)."
        )
    figures = (
        f"Against the runs of {c['old']} (OP with the paper's walk, finished runs): "
        f"mean {c['new_mean']:.2f} over {c['new_runs']} runs against {c['old_mean']:.2f} "
        f"over {c['old_runs']} ({c['new_mean'] - c['old_mean']:+.2f} points); "
        f"a run of {c['new']} beats one of {c['old']} in {100 * c['pairs_won']:.0f}% of the pairs "
        f"(a tie counts half); exact one-sided permutation test p = {c['p']:.3f}."
    )
    if not c["decided"]:
        return (
            f"{figures} Provisional: the decision waits for {c['runs']} finished runs each "
            f"(the new runs win at p <= {ALPHA})."
        )
    verdict = "beat" if c["beats"] else "do not beat"
    rule = f"{c['runs']} runs each, p <= {ALPHA} wins"
    return f"{figures} Decided ({rule}): the runs of {c['new']} {verdict} those of {c['old']}."
