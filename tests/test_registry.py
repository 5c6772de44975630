"""The model registry (``repro.registry``): names, families and the manifest."""

from __future__ import annotations

import json

import pytest

from repro.registry import family_of_file, find, model_name, parse_name, shipped
from tests.conftest import ROOT


def test_every_manifest_entry_is_a_shipped_model_with_its_size_and_family():
    manifest = json.loads((ROOT / "export" / "MANIFEST.json").read_text())["models"]
    models = shipped(ROOT / "export")
    three_d = shipped(ROOT / "export", dims=3)
    assert set(models) | set(three_d) == set(manifest) and not set(models) & set(three_d)
    assert all(model.family == "_3d" for model in three_d.values())
    for name, model in models.items():
        assert model.size == manifest[name]["size"] and model.keras.is_file() and model.has_tflite()
    assert models["fcn_15_released"].family == "_released" and models["fcn_20"].family == ""
    assert find(ROOT / "export", 15, "_multi").tflite("int8").name == "fcn_15_multi_int8.tflite"


def test_names_follow_one_rule_and_a_folder_without_manifest_is_read_from_its_files(tmp_path):
    assert model_name(10, "_multi_released") == "fcn_10_multi_released"
    assert parse_name("fcn_20_released") == (20, "_released") and parse_name("fcn_20_float32") is None
    with pytest.raises(ValueError, match="unknown model family"):
        model_name(10, "_big")
    for name in ("fcn_10.keras", "fcn_15_multi.keras", "notes.keras", "fcn_20_float32.tflite"):
        (tmp_path / name).write_bytes(b"")
    models = shipped(tmp_path)
    assert list(models) == ["fcn_10", "fcn_15_multi"] and not models["fcn_10"].has_tflite()
    assert find(tmp_path, 20) is None


def test_a_model_files_family_is_read_from_its_name_whatever_its_variant():
    assert family_of_file("export/fcn_20_general_float32_resizable.tflite") == "_general"
    assert family_of_file("fcn_20_general_float32.tflite") == "_general"  # not "_resizable" cut short
    assert family_of_file("fcn_20_general.keras") == "_general"
    assert family_of_file("fcn_15_multi_released_int8.tflite") == "_multi_released"
    assert family_of_file("fcn_10_float16.tflite") == ""
    assert family_of_file("my_model.tflite") is None and family_of_file("fcn_10_fp8.tflite") is None
