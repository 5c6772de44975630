"""Slow: LiteRT and TFLite Micro against Keras on 500 test maps per shipped model (make test-slow)."""

from __future__ import annotations

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def rows():
    from repro.bench.parity import parity

    found = parity(ROOT / "export", maps=500, micro_maps=20)
    if not found:
        pytest.skip("no model shipped in export/ yet")
    return found


def test_float32_litert_agrees_with_keras_on_500_maps_per_shipped_model(rows):
    for row in rows:
        if row["runtime"] == "LiteRT float32":
            assert row["max_abs_error"] < 1e-4 and row["same_paths"] == 1.0, row


def test_the_paper_models_fully_integer_keep_sr_within_a_point_and_op_within_two_of_float32(rows):
    # The issue's targets are the paper models' (on 500 maps here, 2000 in make parity). The models
    # beyond the paper are scored on the text generator's maps, off their own distribution for the
    # released-style ones, where 1 point of SR is 5 maps: make parity reports them, unasserted.
    checked = [
        r for r in rows if r["runtime"] == "LiteRT int8" and r["model"] in ("fcn_10", "fcn_15", "fcn_20")
    ]
    assert checked
    for row in checked:
        assert row["target_met"], row


def test_tflite_micro_computes_what_litert_computes(rows):
    micro = [r for r in rows if r["runtime"] == "TFLite Micro int8"]
    assert micro and all(r["steps_vs_builtin"] == 0 for r in micro)
