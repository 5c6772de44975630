"""Map statistics and the generator fitted to the authors' released maps."""

from __future__ import annotations

import json

import numpy as np
import pytest

from repro.data import authors, placement, released
from repro.data.dataset import build
from repro.data.grids import forbidden_windows
from repro.data.mapstats import SHAPES, compare, map_statistics, run_lengths, total_variation, window_patterns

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


def test_fitted_generator_matches_the_released_maps_within_tolerance():
    reference = map_statistics(authors.multi_set().maps)
    rng = np.random.default_rng(1)
    drawn = map_statistics(np.stack([released.released_map(15, rng) for _ in range(1000)]))
    distance = compare(reference, drawn)
    assert distance["density_difference"] <= 0.02
    assert distance["segment_length_tv"] <= 0.1
    assert distance["window_tv"] <= 0.05
    assert distance["run_length_tv"] <= 0.05
    assert abs(reference["row_density"][-1] - drawn["row_density"][-1]) <= 0.03


def test_the_shipped_obstacle_fits_are_what_the_authors_maps_give():
    shipped = json.loads(released.FIT_FILE.read_text())
    for name, maps in (("multi", authors.multi_set().maps), ("single", authors.figure_set()[0].maps)):
        refit = released.fit(maps)
        assert refit["hits"] == shipped[name]["hits"] and refit["seen"] == shipped[name]["seen"]


@pytest.mark.slow
def test_the_shipped_placement_fit_is_what_the_authors_pairs_give():
    figures, _ = authors.figure_set()
    refit = placement.fit(figures.maps, figures.starts[:, 0], figures.goals)
    shipped = json.loads(released.FIT_FILE.read_text())["placement"]
    for name in placement.FACTORS:
        np.testing.assert_allclose(refit["factors"][name], shipped["factors"][name], rtol=1e-9)


def test_released_style_single_path_maps_place_start_and_goal_like_the_authors():
    figures, _ = authors.figure_set()
    theirs = placement.placement_statistics(figures.maps, figures.starts[:, 0], figures.goals)
    ours_data = build(10, 1000, seed=77, generator="released", workers=1)
    ours = placement.placement_statistics(ours_data.maps, ours_data.starts[:, 0], ours_data.goals)
    uniform_data = build(10, 1000, seed=77, workers=1)
    uniform = placement.placement_statistics(uniform_data.maps, uniform_data.starts[:, 0], uniform_data.goals)
    assert abs(ours["distance_mean"] - theirs["distance_mean"]) < 0.25  # 8.9 for theirs
    assert uniform["distance_mean"] < theirs["distance_mean"] - 1.0  # the shift the fit removes
    for key in ("start_border", "start_corner", "goal_border", "goal_corner"):
        assert abs(ours[key] - theirs[key]) < 0.05, key
    # Corner cells hold obstacles as often as on the authors' maps (the multi-path fit never
    # blocks one: its three corners are the fixed starts).
    corners = (slice(None), [0, 0, -1, -1], [0, -1, 0, -1])
    assert abs(ours_data.maps[corners].mean() - figures.maps[corners].mean()) < 0.05


def test_placement_weights_follow_the_fitted_factors():
    table = {name: np.ones(placement.LEVELS[name]) for name in placement.FACTORS}
    table["distance"] = np.arange(placement.DISTANCE_BINS, dtype=float)
    features = placement.pair_features(np.array([[0, 0], [4, 4]]), np.array([[9, 9], [4, 9]]), 10)
    # (0,0)-(9,9): 12.73 apart, the last bin; (4,4)-(4,9): 5 apart, bin 1.
    assert features["distance"].tolist() == [8, 1] and features["corner_start"].tolist() == [1, 0]
    assert features["ring_start"].tolist() == [0, 3] and features["ring_goal"].tolist() == [0, 0]
    assert placement.weights(features, table).tolist() == [8.0, 1.0]


def test_text_generator_is_a_distribution_shift_from_the_released_maps():
    from repro.data.grids import random_map

    reference = map_statistics(authors.multi_set().maps)
    rng = np.random.default_rng(2)
    text = map_statistics(np.stack([random_map(15, rng) for _ in range(300)]))
    assert compare(reference, text)["density_difference"] > 0.1
