"""Slow: LiteRT float32 against Keras on 500 test maps per shipped size (make test-slow)."""

from __future__ import annotations

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.slow


def test_float32_litert_agrees_with_keras_on_500_maps_per_size():
    from repro.bench import parity

    rows = parity(ROOT / "export", maps=500)
    if not rows:
        pytest.skip("no model shipped in export/ yet")
    for row in rows:
        if row["variant"] == "float32":
            assert row["max_abs_error"] < 1e-4 and row["same_paths"] == 1.0, row
