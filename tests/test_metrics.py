"""Evaluation measures (section 2.5) on small hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from repro.core.metrics import (
    at_least_found,
    is_optimal,
    mean_interval,
    path_steps,
    success_rate,
    summarize,
    wilson_interval,
)

INF = math.inf


def test_success_rate_counts_found_paths():
    assert success_rate([True, True, False, True]) == 75.0


def test_optimality_allows_rounding_but_not_a_longer_path():
    a_star = [2 + math.sqrt(2), 3.0, 3.0]
    fcn = [math.sqrt(2) + 2 + 1e-12, 3.0 + math.sqrt(2) - 1, INF]
    assert is_optimal(fcn, a_star).tolist() == [True, False, False]


def test_summary_on_a_hand_computed_case():
    # 5 maps: 4 found, of which 2 optimal; the non-optimal ratios are 1.2 and 1.4.
    a_star = [5.0, 5.0, 10.0, 10.0, 4.0]
    fcn = [5.0, 6.0, 10.0, 14.0, INF]
    s = summarize(fcn, a_star)
    assert s["sr"] == 80.0 and s["found"] == 4 and s["optimal"] == 2
    assert s["op"] == 50.0 and s["op_all"] == 40.0
    assert s["lr"] == pytest.approx(1.3) and s["non_optimal"] == 2
    # t(0.975, 1) = 12.706; std of (1.2, 1.4) = 0.14142; half width 12.706 * 0.14142 / sqrt(2) = 1.2706
    assert s["lr_ci"] == pytest.approx((1.3 - 1.2706, 1.3 + 1.2706), abs=1e-3)


def test_all_optimal_has_no_length_ratio():
    s = summarize([3.0, 4.0], [3.0, 4.0])
    assert s["op"] == 100.0 and math.isnan(s["lr"]) and s["non_optimal"] == 0


def test_wilson_interval_matches_a_textbook_value():
    # 8 of 10: Wilson 95% interval is (0.4902, 0.9433).
    low, high = wilson_interval(8, 10)
    assert low == pytest.approx(49.02, abs=0.01) and high == pytest.approx(94.33, abs=0.01)
    assert wilson_interval(10, 10)[1] == pytest.approx(100.0)


def test_mean_interval_of_identical_values_is_a_point():
    assert mean_interval([1.1, 1.1, 1.1]) == pytest.approx((1.1, 1.1, 1.1))


def test_path_steps_counts_moves():
    assert path_steps([(0, 0), (1, 1), (1, 2)]) == 2


def test_at_least_k_found_over_maps():
    found = np.array([[1, 1, 1], [1, 0, 0], [0, 0, 0], [1, 1, 0]], bool)
    assert at_least_found(found, 1) == 75.0
    assert at_least_found(found, 2) == 50.0
    assert at_least_found(found, 3) == 25.0


def test_models_table_names_the_arithmetic_and_the_cpu_of_each_epoch_range():
    from repro.paper.tables import models_table, segments_text

    assert segments_text([[1, "float32"]], 40) == "float32"
    switched = [[1, "float32"], [11, "mixed_bfloat16"]]
    assert segments_text(switched, 40) == "float32 1-10, mixed_bfloat16 11-40"
    assert segments_text([], 40) == "not recorded"  # a run adopted without its history
    record = {
        "best_of_runs": 2,
        "best_run": 1,
        "epochs": {"0": 30, "1": 40},
        "best_epochs": {"0": 20, "1": 31},
        "best_val_accuracy": 0.99,
        "wall_seconds": 7200.0,
        "hardware": "CPU, 2 cores",
        "precision": {"0": [[1, "float32"]], "1": [[1, "float32"], [11, "mixed_bfloat16"]]},
        "trained_on": {"0": [[1, "AMD EPYC (AVX2)"]], "1": [[1, None], [8, "Xeon (AVX-512, AMX)"]]},
    }
    row = models_table({"fcn_20": record}).splitlines()[-1]
    assert row.startswith("| fcn_20 | 2 | 30, 40 | 31 | 0.99000 | 2.00 | CPU, 2 cores |")
    cpus = "AMD EPYC (AVX2); not recorded 1-7, Xeon (AVX-512, AMX) 8-40"
    assert row.endswith(f"| {cpus} | float32; float32 1-10, mixed_bfloat16 11-40 |")
    # a manifest entry shipped before the CPU was recorded says so rather than guess
    del record["trained_on"]
    assert "| not recorded (each run) |" in models_table({"fcn_20": record})
    record["precision"]["1"] = [[1, "float32"]]  # runs alike are named once
    assert models_table({"fcn_20": record}).endswith("| float32 (each run) |")


def test_fitted_polynomials_print_their_signs_once():
    from repro.paper.tables import polynomial

    assert polynomial([1.3e-4, 8.7e-3, -0.025], [5, 5, 4]) == "0.00013 s^2 + 0.00870 s - 0.0250"
    assert polynomial([-0.00321, 6.6738], [5, 4]) == "-0.00321 s + 6.6738"


def test_a_length_ratio_from_few_paths_prints_its_count_and_no_interval_below_one():
    from repro.paper.tables import MIN_LR_PATHS, _ci

    few = {"lr": 1.598, "lr_ci": (-3.925, 7.121), "non_optimal": 2}
    assert _ci(few, "lr", 3) == "1.598 (n=2)"
    many = {"lr": 1.05, "lr_ci": (0.97, 1.13), "non_optimal": MIN_LR_PATHS}
    assert _ci(many, "lr", 3) == "1.050 [1.000, 1.130]"


def test_the_tables_say_which_models_they_come_from():
    from repro.paper.report import tables_markdown

    fit = {"astar_fit": [0, 0, 0], "fcn_fit": [0, 0], "crossing_steps": None, "steps_range": [4, 43]}
    runtime = {**fit, "device": "CPU", "threads": 2, "astar_median_ms": 1.0, "fcn_median_ms": 2.0}
    base = {"single": {}, "multi": {}, "runtime": runtime}
    assert "models in `runs/all/`;" in tables_markdown({**base, "models_dir": "runs/all"}).split("\n")[2]
    text = tables_markdown({**base, "models_dir": "export"})
    assert "(the shipped models)" in text and "| not within the measured 4-43 steps |" in text
