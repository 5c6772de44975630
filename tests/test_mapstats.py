"""Map statistics and the generator fitted to the authors' released maps."""

from __future__ import annotations

import json

import numpy as np
import pytest

from repro import released
from repro.grid import forbidden_windows
from repro.mapstats import SHAPES, compare, map_statistics, run_lengths, total_variation, window_patterns
from repro.released_set import read_released

HAND = np.array(
    [
        [1, 1, 1, 0, 0, 0],
        [0, 0, 0, 0, 1, 1],
        [1, 0, 0, 0, 1, 1],
        [0, 0, 1, 0, 0, 0],
        [0, 0, 1, 1, 0, 0],
    ],
    np.uint8,
)


def test_components_are_classified_by_shape():
    stats = map_statistics(HAND[None])
    # a 1x3 segment, a 2x2 rectangle, a single cell, an L of three cells
    assert stats["components"] == 4
    assert stats["shapes"] == {SHAPES[0]: 0.25, SHAPES[1]: 0.25, SHAPES[2]: 0.25, SHAPES[3]: 0.25}
    assert stats["segment_lengths"]["1"] == 0.5 and stats["segment_lengths"]["3"] == 0.5
    assert stats["density"] == pytest.approx(HAND.mean())
    assert stats["row_density"][0] == pytest.approx(0.5)


def test_run_lengths_count_rows_and_columns():
    grid = np.array([[1, 1, 0], [0, 0, 0], [1, 0, 0]], np.uint8)
    # rows: [2], [1]; columns: [1, 1] (column 0 has two separate cells), [1]
    hist = run_lengths(grid[None])
    assert hist["1"] == pytest.approx(4 / 5) and hist["2"] == pytest.approx(1 / 5)


def test_window_patterns_are_a_distribution():
    windows = window_patterns(HAND[None])
    assert windows.sum() == pytest.approx(1.0) and windows[15] == pytest.approx(1 / 20)


def test_total_variation_of_identical_and_disjoint():
    assert total_variation([0.5, 0.5], [0.5, 0.5]) == 0
    assert total_variation([1, 0], [0, 1]) == 1


def test_fitted_generator_never_draws_a_forbidden_pattern():
    rng = np.random.default_rng(0)
    for n in (10, 15, 20):
        assert not any(forbidden_windows(released.released_map(n, rng)).any() for _ in range(100))


def test_fitted_generator_matches_the_released_maps_within_tolerance(released_dir):
    reference = map_statistics(read_released(released_dir).maps)
    rng = np.random.default_rng(1)
    drawn = map_statistics(np.stack([released.released_map(15, rng) for _ in range(1000)]))
    distance = compare(reference, drawn)
    assert distance["density_difference"] <= 0.02
    assert distance["segment_length_tv"] <= 0.1
    assert distance["window_tv"] <= 0.05
    assert distance["run_length_tv"] <= 0.05
    assert abs(reference["row_density"][-1] - drawn["row_density"][-1]) <= 0.03


def test_the_shipped_fit_is_what_the_released_maps_give(released_dir):
    refit = released.fit(read_released(released_dir).maps)
    shipped = json.loads(released.FIT_FILE.read_text())
    assert refit["hits"] == shipped["hits"] and refit["seen"] == shipped["seen"]


def test_text_generator_is_a_distribution_shift_from_the_released_maps(released_dir):
    from repro.grid import random_map

    reference = map_statistics(read_released(released_dir).maps)
    rng = np.random.default_rng(2)
    text = map_statistics(np.stack([random_map(15, rng) for _ in range(300)]))
    assert compare(reference, text)["density_difference"] > 0.1
