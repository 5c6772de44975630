"""Shipping trained models: ``export/`` holds the final artifacts and ``MANIFEST.json``.

``repro ship --run runs/fcn_10`` copies the run's best model (no optimizer state) to
``export/fcn_10.keras``, writes its TFLite variants, and records in the manifest the sha256 of
every shipped file, the dataset's sha256, epochs, best validation accuracy, wall time, hardware,
and every run the model is the best of.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from repro.config import OURS
from repro.files import (
    InputError,
    atomic_path,
    atomic_write_json,
    check_output_folder,
    read_json,
    sha256_file,
)
from repro.nn.export import export_model


def ship(
    run_dir, export_dir="export", name: str | None = None, calibration: int = OURS.calibration_maps
) -> dict:
    """Copy a finished run's model into ``export_dir`` with its TFLite variants and manifest entry."""
    run_dir, export_dir = Path(run_dir), Path(export_dir)
    summary_file = run_dir / "summary.json"
    if not run_dir.is_dir():
        raise InputError(f"{run_dir} does not exist: train it first (make train, make train-released)")
    if not summary_file.is_file():
        raise InputError(f"{run_dir} has no summary.json: the training has not finished")
    summary = read_json(summary_file, "training summary")
    name = name or Path(summary["model"]).stem
    target = export_dir / f"{name}.keras"
    with atomic_path(target) as tmp:
        shutil.copyfile(run_dir / summary["model"], tmp)
    # The training record beside the model tells the exporter its size.
    data = summary.get("dataset")
    files = export_model(
        target,
        export_dir,
        size=summary["size"],
        calibration=calibration,
        data=data if data and Path(data).is_file() else None,
    )
    manifest_file = export_dir / "MANIFEST.json"
    manifest = read_json(manifest_file, "manifest") if manifest_file.is_file() else {"models": {}}
    manifest["models"][name] = {
        "size": summary["size"],
        "dataset": summary.get("dataset"),
        "dataset_sha256": summary.get("dataset_sha256"),
        "best_run": summary["best_run"],
        "best_of_runs": summary["best_of"],
        "best_val_accuracy": summary["best_val_accuracy"],
        "epochs": {str(r["run"]): r["epoch"] for r in summary["runs"]},
        "best_epochs": {str(r["run"]): r["best_epoch"] for r in summary["runs"]},
        "stopped_by": {str(r["run"]): r.get("stopped_by") for r in summary["runs"]},
        "precision": {str(r["run"]): r["precision"] for r in summary["runs"]},  # [first epoch, policy]
        "wall_seconds": round(sum(r["seconds"] for r in summary["runs"]), 1),
        "hardware": summary.get("hardware"),
        "calibration": _calibration(data if data and Path(data).is_file() else None, calibration),
        "files": _hashes([target, *files]),
    }
    atomic_write_json(manifest_file, manifest)
    return manifest["models"][name]


def reexport(
    model_path, out_dir, *, size=None, data=None, calibration: int = OURS.calibration_maps
) -> list[Path]:
    """Export one model's TFLite variants again; a shipped model's manifest entry follows.

    int8 calibrates on the dataset the manifest names, as at shipping, unless ``data`` says
    otherwise, so a re-export of a shipped model reproduces what ``ship`` wrote byte for byte.
    Where that dataset is missing or differs (by sha256), it refuses rather than silently
    calibrate on other maps.
    """
    model_path, out_dir = Path(model_path), Path(out_dir)
    check_output_folder(out_dir, "--out")  # before anything else is looked at
    # The manifest beside the model knows its dataset, wherever the files are written.
    manifest_file = model_path.parent / "MANIFEST.json"
    manifest = read_json(manifest_file, "manifest") if manifest_file.is_file() else {"models": {}}
    record = manifest["models"].get(model_path.stem)
    in_place = record is not None and out_dir.resolve() == model_path.parent.resolve()
    known = (record or {}).get("calibration") or {
        "dataset": (record or {}).get("dataset"),
        "dataset_sha256": (record or {}).get("dataset_sha256"),
    }
    if record is not None and data is None and known["dataset"]:
        if not Path(known["dataset"]).is_file():
            # Generated maps would calibrate int8 differently and silently change a shipped file.
            raise InputError(
                f"{model_path.name} was calibrated on {known['dataset']}, which is missing: "
                "build it first (make data or make data-extra) or pass --data"
            )
        if known.get("dataset_sha256") and sha256_file(known["dataset"]) != known["dataset_sha256"]:
            raise InputError(
                f"{known['dataset']} is not the dataset {model_path.name} was calibrated on "
                f"(sha256 {known['dataset_sha256'][:12]}...): rebuild it, or pass --data to calibrate anew"
            )
        data = known["dataset"]
    if record is not None and size is None:
        size = record.get("size")
    files = export_model(model_path, out_dir, size=size, data=data, calibration=calibration)
    if in_place:
        record["calibration"] = _calibration(data, calibration)
        record["files"].update(_hashes(files))
        atomic_write_json(manifest_file, manifest)
    return files


def _calibration(data, maps: int) -> dict:
    """What int8 was calibrated on: a dataset's train split (with its sha256), or generated maps."""
    return {
        "dataset": str(data) if data else None,
        "dataset_sha256": sha256_file(data) if data else None,
        "maps": maps,
    }


def _hashes(files: list[Path]) -> dict:
    """sha256 of each file, and of the JSON sidecar beside each TFLite file."""
    paths = [*files, *(f.with_suffix(".json") for f in files if f.suffix == ".tflite")]
    return {p.name: sha256_file(p) for p in paths}


def verify(export_dir="export") -> list[str]:
    """Names of shipped files whose sha256 differs from the manifest, or that are missing."""
    export_dir = Path(export_dir)
    manifest = read_json(export_dir / "MANIFEST.json", "manifest")
    bad = []
    for record in manifest["models"].values():
        for name, digest in record["files"].items():
            path = export_dir / name
            if not path.is_file() or sha256_file(path) != digest:
                bad.append(name)
    return bad
