"""The shipped models in export/: they match MANIFEST.json, load, and their TFLite matches them."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from tests.conftest import ROOT

EXPORT = ROOT / "export"
MANIFEST = EXPORT / "MANIFEST.json"


def shipped_models():
    if not MANIFEST.is_file():
        return []
    return sorted(json.loads(MANIFEST.read_text())["models"])


def test_every_shipped_file_matches_the_manifest():
    if not MANIFEST.is_file():
        pytest.skip("no model shipped in export/ yet (MANIFEST.json absent)")
    from repro.nn.ship import verify

    assert verify(EXPORT) == []
    listed = {
        name for record in json.loads(MANIFEST.read_text())["models"].values() for name in record["files"]
    }
    on_disk = {p.name for p in EXPORT.iterdir() if p.suffix in (".keras", ".tflite", ".json")} - {
        "MANIFEST.json"
    }
    assert on_disk == listed, "export/ holds files the manifest does not list, or the reverse"


@pytest.mark.parametrize(
    "name", shipped_models() or [pytest.param("none", marks=pytest.mark.skip("none shipped"))]
)
def test_shipped_model_loads_and_its_float32_tflite_matches(name):
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPredictor
    from repro.data import dataset
    from repro.nn.model import load_model
    from repro.nn.predict import keras_predictor

    record = json.loads(MANIFEST.read_text())["models"][name]
    model = load_model(EXPORT / f"{name}.keras")
    three_d = name.startswith("fcn3d")
    parameters = 2_114_565 if three_d else 709_125  # the text's network, 3x3x3 kernels in 3D
    assert model.count_params() == parameters
    with zipfile.ZipFile(EXPORT / f"{name}.keras") as archive:  # shipped without optimizer state
        assert not json.loads(archive.read("config.json")).get("compile_config")
        weights = archive.read("model.weights.h5")
    assert len(weights) < 1.1 * 4 * parameters  # float32 weights alone; Adam's state would triple it
    data = dataset.build(
        record["size"], 20 if not three_d else 4, seed=99, workers=1, dims=3 if three_d else 2
    )
    x = encode_batch(data.maps, data.starts, data.goals)
    keras_out = keras_predictor(model)(x)
    lite_out = LiteRTPredictor(EXPORT / f"{name}_float32.tflite")(x)
    assert np.abs(keras_out - lite_out).max() < 1e-4
