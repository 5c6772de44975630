"""Slow: LiteRT and TFLite Micro against Keras on 500 test maps per shipped model (make test-slow)."""

from __future__ import annotations

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def rows():
    from repro.parity import parity

    found = parity(ROOT / "export", maps=500, micro_maps=20)
    if not found:
        pytest.skip("no model shipped in export/ yet")
    return found


def test_float32_litert_agrees_with_keras_on_500_maps_per_shipped_model(rows):
    for row in rows:
        if row["runtime"] == "LiteRT float32":
            assert row["max_abs_error"] < 1e-4 and row["same_paths"] == 1.0, row


def test_fully_integer_models_keep_sr_within_a_point_and_op_within_two_of_float32(rows):
    for row in rows:
        if row["runtime"] == "LiteRT int8":
            assert row["target_met"], row


def test_tflite_micro_computes_what_litert_computes(rows):
    micro = [r for r in rows if r["runtime"] == "TFLite Micro int8"]
    assert micro and all(r["steps_vs_builtin"] == 0 for r in micro)
