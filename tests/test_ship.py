"""Shipping's checks without a trained model: ``make export``'s all-or-nothing re-export, the
export check's comparison, and where a model's size and calibration maps come from."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT, snapshot


def test_map_size_comes_from_flag_then_training_record_then_name(tmp_path):
    from repro.nn.export import model_size

    model = tmp_path / "best.keras"
    model.write_bytes(b"")
    assert model_size(model, 12) == 12
    (tmp_path / "summary.json").write_text(json.dumps({"model": "best.keras", "size": 15}))
    assert model_size(model) == 15
    assert model_size(tmp_path / "fcn_20_released.keras") == 20
    with pytest.raises(ValueError, match="--size"):
        model_size(tmp_path / "mystery.keras")


def test_a_shipped_model_exported_elsewhere_still_calibrates_on_its_own_dataset(tmp_path, monkeypatch):
    from repro.files import InputError
    from repro.nn.ship import reexport

    manifest = json.loads((ROOT / "export" / "MANIFEST.json").read_text())["models"]["fcn_10"]
    monkeypatch.chdir(tmp_path)  # the manifest's dataset path (data/single_10.npz) is missing here
    with pytest.raises(
        InputError, match=f"calibrated on {manifest['calibration']['dataset']}, which is missing"
    ):
        reexport(ROOT / "export" / "fcn_10.keras", tmp_path / "elsewhere")
    assert not (tmp_path / "elsewhere").exists()


def _two_model_folder(tmp_path, datasets: dict) -> Path:
    """An export folder of two tiny stand-in models, each with a manifest entry naming its dataset."""
    from repro.files import atomic_write_json

    folder = tmp_path / "export"
    folder.mkdir()
    models = {}
    for name, data in datasets.items():
        (folder / f"{name}.keras").write_bytes(b"model " + name.encode())
        (folder / f"{name}_float32.tflite").write_bytes(b"old")
        models[name] = {"size": 10, "dataset": data, "files": {f"{name}_float32.tflite": "0" * 64}}
    atomic_write_json(folder / "MANIFEST.json", {"models": models})
    return folder


def test_make_export_checks_every_dataset_first_and_writes_nothing_on_a_problem(tmp_path, monkeypatch):
    from repro.nn import ship

    folder = _two_model_folder(tmp_path, {"fcn_10": None, "fcn_15": "data/absent_15.npz"})
    before = snapshot(folder)
    monkeypatch.setattr(ship, "export_model", lambda *a, **k: pytest.fail("converted before checking"))
    with pytest.raises(ValueError, match="nothing exported; 1 problem.*absent_15.npz, which is missing"):
        ship.reexport_all(folder)
    assert snapshot(folder) == before


def test_make_export_is_all_or_nothing_when_a_conversion_fails_half_way(tmp_path, monkeypatch):
    from repro.nn import ship

    folder = _two_model_folder(tmp_path, {"fcn_10": None, "fcn_15": None})
    before = snapshot(folder)
    done = []

    def fake_export(model_path, out_dir, **kwargs):
        if done:
            raise RuntimeError("the converter failed on the second model")
        paths = [
            Path(out_dir) / f"{Path(model_path).stem}_{variant}.tflite" for variant in ("float32", "int8")
        ]
        for path in paths:
            path.write_bytes(b"new")
        paths[0].with_suffix(".json").write_text("{}")
        paths[1].with_suffix(".json").write_text('{"calibration": {"maps": 7}}')  # the maps int8 used
        done.extend(paths)
        return paths

    monkeypatch.setattr(ship, "export_model", fake_export)
    with pytest.raises(RuntimeError, match="second model"):
        ship.reexport_all(folder)
    assert snapshot(folder) == before  # the first model's new file never replaced the old one
    done.clear()
    monkeypatch.setattr(ship, "export_model", lambda m, o, **k: done.clear() or fake_export(m, o))
    written = ship.reexport_all(folder)
    manifest = json.loads((folder / "MANIFEST.json").read_text())
    assert sorted(p.name for p in written) == [
        f"fcn_{n}_{v}.tflite" for n in (10, 15) for v in ("float32", "int8")
    ]
    assert (folder / "fcn_15_float32.tflite").read_bytes() == b"new" and "bytes_note" in manifest
    assert manifest["models"]["fcn_15"]["calibration"]["maps"] == 7  # as the int8 sidecar counts them
    assert manifest["models"]["fcn_10"]["exported_on"] and not list(folder.glob(".export-*"))


def test_export_check_compares_differing_files_by_the_paths_the_paper_walk_takes():
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPredictor
    from repro.data.dataset import test_split
    from repro.nn.ship import _compare
    from repro.paper.evaluate import score_paths

    # float16 weights against the float32 file: other bytes, nearly the same output
    fresh, shipped = (ROOT / "export" / f"fcn_10_{v}.tflite" for v in ("float16", "float32"))
    row = _compare(fresh, shipped, maps=30)
    data = test_split(10, limit=30)
    x = encode_batch(data.maps, data.starts[:, :1], data.goals)
    walked = [score_paths(data, LiteRTPredictor(f)(x), 1)["paths"] for f in (fresh, shipped)]
    expected = np.mean([a == b for a, b in zip(*walked, strict=True)])
    assert not row["identical"] and row["same_paths"] == pytest.approx(expected)
    assert 0 < row["max_abs_difference"] <= 1e-2 and row["within"] == (expected >= 0.99)
