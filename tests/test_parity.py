"""Slow: LiteRT against Keras on 500 test maps per shipped model (make test-slow)."""

from __future__ import annotations

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def rows():
    from repro.bench import parity

    found = parity(ROOT / "export", maps=500)
    if not found:
        pytest.skip("no model shipped in export/ yet")
    return found


def test_float32_litert_agrees_with_keras_on_500_maps_per_shipped_model(rows):
    for row in rows:
        if row["variant"] == "float32":
            assert row["max_abs_error"] < 1e-4 and row["same_paths"] == 1.0, row


def test_int8_success_rate_of_the_paper_models_is_within_a_point_of_float32(rows):
    sr = {(r["model"], r["variant"]): r["sr"] for r in rows}
    for model in ("fcn_10", "fcn_15", "fcn_20"):
        if (model, "int8") in sr:
            assert sr[(model, "int8")] >= sr[(model, "float32")] - 1.0, model
