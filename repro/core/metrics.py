"""Evaluation measures of section 2.5: success rate, optimal paths, length ratio, steps.

Pure functions over per-path records, numpy only (a device can score itself). Percentages are
0-100. ``L_FCN == L_A*`` is tested up to ``OURS.length_tolerance``: lengths are sums of 1 and
sqrt(2), and two equal sums can differ in the last bits.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

from repro.config import OURS, PAPER

# The normal quantile of section 3's two-sided interval (1.95996... for 95%).
Z95 = NormalDist().inv_cdf(0.5 + PAPER.confidence / 2)


def path_steps(path) -> int:
    """Steps from start to goal: one fewer than the points (section 2.5, run-time study)."""
    return len(path) - 1


def wilson_interval(successes: int, total: int, z: float = Z95) -> tuple[float, float]:
    """95% Wilson score interval of a proportion, in percent; sound near 0% and 100%."""
    if total == 0:
        return (math.nan, math.nan)
    p = successes / total
    centre = (p + z * z / (2 * total)) / (1 + z * z / total)
    half = z * math.sqrt(p * (1 - p) / total + z * z / (4 * total * total)) / (1 + z * z / total)
    return (100 * max(0.0, centre - half), 100 * min(1.0, centre + half))


def mean_interval(values, confidence: float = PAPER.confidence) -> tuple[float, float, float]:
    """Mean and its two-sided t confidence interval; (nan, nan, nan) for no values."""
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return (math.nan, math.nan, math.nan)
    mean = float(values.mean())
    if values.size == 1:
        return (mean, mean, mean)
    from scipy.stats import t  # only the interval needs scipy

    half = float(t.ppf(0.5 + confidence / 2, values.size - 1) * values.std(ddof=1) / math.sqrt(values.size))
    return (mean, mean - half, mean + half)


def is_optimal(fcn_lengths, astar_lengths, tolerance: float = OURS.length_tolerance) -> np.ndarray:
    """Per path: found (finite length) and no longer than A*."""
    fcn, best = np.asarray(fcn_lengths, float), np.asarray(astar_lengths, float)
    return np.isfinite(fcn) & (fcn <= best + tolerance)


def success_rate(found) -> float:
    """SR = 100 N_S / N_T."""
    found = np.asarray(found, bool)
    return 100.0 * found.mean() if found.size else math.nan


def summarize(fcn_lengths, astar_lengths) -> dict:
    """SR, OP (within successes and over all), and LR of the non-optimal paths, with intervals.

    ``fcn_lengths`` holds inf where the network's path was not found.
    """
    fcn, best = np.asarray(fcn_lengths, float), np.asarray(astar_lengths, float)
    found = np.isfinite(fcn)
    optimal = is_optimal(fcn, best)
    total, successes, optimal_count = fcn.size, int(found.sum()), int(optimal.sum())
    ratios = fcn[found & ~optimal] / best[found & ~optimal]
    lr, lr_low, lr_high = mean_interval(ratios)
    return {
        "paths": total,
        "found": successes,
        "optimal": optimal_count,
        "sr": success_rate(found),
        "sr_ci": wilson_interval(successes, total),
        "op": 100.0 * optimal_count / successes if successes else math.nan,
        "op_ci": wilson_interval(optimal_count, successes),
        "op_all": 100.0 * optimal_count / total if total else math.nan,
        "lr": lr,
        "lr_ci": (lr_low, lr_high),
        "non_optimal": int(ratios.size),
    }


WITHIN = 1.10  # the journal's abstract: "in most cases under 10% longer"


def scored(lengths, best, within: float = WITHIN) -> dict:
    """``summarize`` and the share of found paths within ``within`` of the optimum (``within_10``
    for the journal's 10%), in percent of the found ones."""
    lengths, best = np.asarray(lengths, float), np.asarray(best, float)
    summary = summarize(lengths, best)
    found = np.isfinite(lengths)
    summary["within_10"] = (
        100.0 * float((lengths[found] <= within * best[found] + 1e-9).mean()) if found.any() else math.nan
    )
    return summary


def at_least_found(found_matrix, k: int) -> float:
    """Percentage of maps with at least ``k`` of their searched paths found (multi-path)."""
    found_matrix = np.asarray(found_matrix, bool)
    return 100.0 * float((found_matrix.sum(axis=1) >= k).mean())
