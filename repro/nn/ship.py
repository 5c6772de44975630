"""Shipping trained models: ``export/`` holds the final artifacts and ``MANIFEST.json``.

``repro ship --run runs/fcn_10`` copies the run's best model (no optimizer state) to
``export/fcn_10.keras``, writes its TFLite variants, and records in the manifest the sha256 of
every shipped file, the dataset's sha256, epochs, best validation accuracy, wall time, hardware
(and the CPU of each run's epochs), and every run the model is the best of.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from repro.config import OURS
from repro.core.cpu import describe
from repro.data.dataset import tie_break_of_file
from repro.files import (
    InputError,
    atomic_path,
    atomic_write_json,
    check_output_folder,
    read_json,
    sha256_file,
)
from repro.nn.export import export_model
from repro.nn.record import cpu_segments
from repro.registry import planning_record


def ship(
    run_dir, export_dir="export", name: str | None = None, calibration: int = OURS.calibration_maps
) -> dict:
    """Copy a finished run's model into ``export_dir`` with its TFLite variants and manifest entry.

    Where the run's best weights are the shipped model's own (a best of five whose best is the
    adopted run 0), the shipped files stay byte for byte and only the training record changes:
    a re-export would give other bytes on another CPU (``BYTES_NOTE``) for the same network.
    """
    run_dir, export_dir = Path(run_dir), Path(export_dir)
    summary_file = run_dir / "summary.json"
    if not run_dir.is_dir():
        raise InputError(f"{run_dir} does not exist: train it first (make train, make train-released)")
    if not summary_file.is_file():
        raise InputError(f"{run_dir} has no summary.json: the training has not finished")
    summary = read_json(summary_file, "training summary")
    name = name or Path(summary["model"]).stem
    target = export_dir / f"{name}.keras"
    manifest_file = export_dir / "MANIFEST.json"
    manifest = read_json(manifest_file, "manifest") if manifest_file.is_file() else {"models": {}}
    shipped = manifest["models"].get(name)
    data = summary.get("dataset")
    data = data if data and Path(data).is_file() else None
    unchanged = shipped is not None and not verify_record(export_dir, shipped)
    if unchanged and same_weights(run_dir / summary["model"], target):
        kept = {key: shipped[key] for key in ("calibration", "files", "exported_on") if key in shipped}
        print(f"{name}: the run's best weights are the shipped model's; its files are kept", flush=True)
    else:
        with atomic_path(target) as tmp:
            shutil.copyfile(run_dir / summary["model"], tmp)
        # The training record beside the model tells the exporter its size.
        files = export_model(target, export_dir, size=summary["size"], calibration=calibration, data=data)
        kept = {"calibration": _calibration(data, files), "files": _hashes([target, *files])}
        kept["exported_on"] = describe()
    manifest["models"][name] = {
        "size": summary["size"],
        "dataset": summary.get("dataset"),
        "dataset_sha256": summary.get("dataset_sha256"),
        "tie_break": shipped_tie_break(summary),
        "best_run": summary["best_run"],
        "best_of_runs": summary["best_of"],
        "best_val_accuracy": summary["best_val_accuracy"],
        "epochs": {str(r["run"]): r["epoch"] for r in summary["runs"]},
        "best_epochs": {str(r["run"]): r["best_epoch"] for r in summary["runs"]},
        "stopped_by": {str(r["run"]): r.get("stopped_by") for r in summary["runs"]},
        **({"path_weight": summary["path_weight"]} if summary.get("path_weight") else {}),
        # the model each run started from (train --init, a curriculum), where one did
        **(
            {"init": {str(r["run"]): r["init"] for r in summary["runs"] if r.get("init")}}
            if any(r.get("init") for r in summary["runs"])
            else {}
        ),
        "precision": {str(r["run"]): r["precision"] for r in summary["runs"]},  # [first epoch, policy]
        "wall_seconds": round(sum(r["seconds"] for r in summary["runs"]), 1),
        "hardware": summary.get("hardware"),
        # [first epoch, CPU] segments, null where a run's epochs predate the record (cpu_segments)
        "trained_on": {str(r["run"]): cpu_segments(r) for r in summary["runs"]},
        **scored_epochs(summary),
        **kept,
    }
    stages = continued_stages(shipped, manifest["models"][name], summary, name)
    if stages:
        manifest["models"][name]["stages"] = stages
    manifest["bytes_note"] = BYTES_NOTE
    atomic_write_json(manifest_file, manifest)
    return manifest["models"][name]


# What a stage of training records: its set, epochs, stop, start, arithmetic, time and CPU.
STAGE_FIELDS = (
    "dataset",
    "dataset_sha256",
    "best_val_accuracy",
    "epochs",
    "best_epochs",
    "stopped_by",
    "init",
    "precision",
    "wall_seconds",
    "hardware",
    "trained_on",
    "scored_epochs",
)


def scored_epochs(summary: dict) -> dict:
    """Each epoch's figure on the test maps where the run scored its epochs (``--score-maps``):
    ``{"scored_epochs": {run: [{epoch, seconds, val_accuracy, test}, ...]}}``, else nothing."""
    scored = {
        str(r["run"]): [
            {k: row[k] for k in ("epoch", "seconds", "val_accuracy", "test") if k in row}
            for row in r["history"]
            if "test" in row
        ]
        for r in summary["runs"]
    }
    return {"scored_epochs": scored} if any(scored.values()) else {}


def continued_stages(shipped: dict | None, entry: dict, summary: dict, name: str) -> list | None:
    """A run that started from the shipped model of the same name (``--init`` with its file)
    trained it on: the model's stages, the shipped entry's own (its ``stages``, or the entry
    itself as the first) and then this run's; None for a model trained from anything else."""
    if shipped is None:
        return None
    started = (summary.get("init") or {}).get("sha256")
    if started is None or started != shipped.get("files", {}).get(f"{name}.keras"):
        return None
    earlier = shipped.get("stages") or [{k: shipped[k] for k in STAGE_FIELDS if k in shipped}]
    return [*earlier, {k: entry[k] for k in STAGE_FIELDS if k in entry}]


def shipped_tie_break(summary: dict) -> str:
    """The A* tie-break of a run's training targets: its summary's, else its dataset manifest's
    (a run whose training predates the record), else ours (the only rule before the choice)."""
    if summary.get("tie_break"):
        return summary["tie_break"]
    return (tie_break_of_file(summary["dataset"]) if summary.get("dataset") else None) or "ours"


def refresh_planning(export_dir="export") -> list[Path]:
    """Each shipped sidecar's ``planning`` record (``repro.registry.planning_record``) written
    anew, the manifest's sha256 of the sidecars with it; the model files are not touched."""
    export_dir = Path(export_dir)
    manifest_file = export_dir / "MANIFEST.json"
    manifest = read_json(manifest_file, "manifest")
    written = []
    for name, entry in manifest["models"].items():
        for file in sorted(entry["files"]):
            if not file.endswith(".json"):
                continue
            record = read_json(export_dir / file, "sidecar")
            record["planning"] = planning_record(name, entry["size"])
            atomic_write_json(export_dir / file, record)
            entry["files"][file] = sha256_file(export_dir / file)
            written.append(export_dir / file)
    atomic_write_json(manifest_file, manifest)
    return written


def same_weights(model_a: Path, model_b: Path) -> bool:
    """Whether two .keras files hold the same network, weight for weight (optimizer state aside)."""
    from repro.nn.model import load_model

    if not model_b.is_file():
        return False
    a, b = load_model(model_a).get_weights(), load_model(model_b).get_weights()
    return len(a) == len(b) and all(
        x.shape == y.shape and np.array_equal(x, y) for x, y in zip(a, b, strict=True)
    )


def reexport(
    model_path, out_dir, *, size=None, data=None, calibration: int = OURS.calibration_maps
) -> list[Path]:
    """Export one model's TFLite variants again; a shipped model's manifest entry follows.

    int8 calibrates on the dataset the manifest names, as at shipping, unless ``data`` says
    otherwise. Where that dataset is missing or differs (by sha256), it refuses rather than
    silently calibrate on other maps. On the CPU that shipped it the bytes come out the same;
    elsewhere they may not (``BYTES_NOTE``): ``check_exports`` compares what can be compared.
    """
    model_path, out_dir = Path(model_path), Path(out_dir)
    check_output_folder(out_dir, "--out")  # before anything else is looked at
    manifest_file, manifest, record = _record(model_path)
    data = calibration_dataset(model_path, record, data)
    if record is not None and size is None:
        size = record.get("size")
    files = export_model(model_path, out_dir, size=size, data=data, calibration=calibration)
    if record is not None and out_dir.resolve() == model_path.parent.resolve():
        _update(record, data, files)
        atomic_write_json(manifest_file, manifest)
    return files


# Said in the manifest and README: TFLite bytes depend on the CPU that converted them.
BYTES_NOTE = (
    "TFLite bytes depend on the CPU that converted them: the converter and the int8 calibration "
    "compute in float arithmetic whose rounding follows the CPU's vector units, so a re-export "
    "elsewhere may differ in bytes. `repro export --all --check` compares outputs and paths instead."
)


def _record(model_path: Path) -> tuple[Path, dict, dict | None]:
    """The manifest beside ``model_path`` (it knows the model's dataset), and the model's entry."""
    manifest_file = model_path.parent / "MANIFEST.json"
    manifest = read_json(manifest_file, "manifest") if manifest_file.is_file() else {"models": {}}
    return manifest_file, manifest, manifest["models"].get(model_path.stem)


def calibration_dataset(model_path: Path, record: dict | None, data=None):
    """The dataset int8 calibrates on: ``data``, else the one the manifest names (checked), else None."""
    known = (record or {}).get("calibration") or {
        "dataset": (record or {}).get("dataset"),
        "dataset_sha256": (record or {}).get("dataset_sha256"),
    }
    if record is None or data is not None or not known["dataset"]:
        return data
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
    return known["dataset"]


def _update(record: dict, data, files: list[Path]) -> None:
    record["calibration"] = _calibration(data, files)
    record["files"].update(_hashes(files))
    record["exported_on"] = describe()


def reexport_all(
    export_dir="export", calibration: int = OURS.calibration_maps, missing: bool = False
) -> list[Path]:
    """``make export``: every shipped model's TFLite files again, all or nothing.

    Every model's calibration dataset is checked before anything is converted; every file is
    written to a staging folder inside ``export_dir`` first and moved into place, with one
    manifest write, only once all of them were made. A failure leaves ``export_dir`` as it was.
    ``missing``: only the files a model's manifest entry lacks (a variant added since it
    shipped) are put in place; the shipped ones keep their bytes (``BYTES_NOTE``).
    """
    from repro.registry import shipped

    export_dir = Path(export_dir)
    check_output_folder(export_dir, "--out")
    manifest_file, manifest, _ = _record(export_dir / "x.keras")
    models = [m for m in shipped(export_dir).values() if m.name in manifest["models"]]
    if not models:
        raise InputError(f"no shipped model in {export_dir}/ (MANIFEST.json lists none)")
    datasets, problems = {}, []
    for model in models:
        try:
            datasets[model.name] = calibration_dataset(model.keras, manifest["models"][model.name])
        except InputError as error:
            problems.append(str(error))
    if problems:
        raise InputError(f"nothing exported; {len(problems)} problem(s): " + "; ".join(problems))
    staging = Path(tempfile.mkdtemp(prefix=".export-", dir=export_dir))
    try:
        staged = {}
        for model in models:
            record = manifest["models"][model.name]
            staged[model.name] = export_model(
                model.keras,
                staging,
                size=record.get("size"),
                data=datasets[model.name],
                calibration=calibration,
            )
        written = []
        for name, files in staged.items():
            if missing:
                files = [f for f in files if f.name not in manifest["models"][name]["files"]]
                manifest["models"][name]["files"].update(_hashes(files))
            else:
                _update(manifest["models"][name], datasets[name], files)
            for path in files:
                for file in (path, path.with_suffix(".json")):
                    os.replace(file, export_dir / file.name)
                written.append(export_dir / path.name)
        manifest["bytes_note"] = BYTES_NOTE
        atomic_write_json(manifest_file, manifest)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return written


def _calibration(data, files: list[Path]) -> dict:
    """What int8 was calibrated on: a dataset's train split (with its sha256), or generated maps,
    and how many maps, as the int8 file's sidecar counts them (a train split shorter than asked
    gives all it has)."""
    int8 = next((f for f in files if f.name.endswith("_int8.tflite")), None)
    if int8 is None:  # a 3D model: no int8 file (repro.nn.export.VARIANTS_3D), nothing calibrated
        return {"dataset": None, "dataset_sha256": None, "maps": 0}
    return {
        "dataset": str(data) if data else None,
        "dataset_sha256": sha256_file(data) if data else None,
        "maps": json.loads(int8.with_suffix(".json").read_text())["calibration"]["maps"],
    }


def _hashes(files: list[Path]) -> dict:
    """sha256 of each file, and of the JSON sidecar beside each TFLite file."""
    paths = [*files, *(f.with_suffix(".json") for f in files if f.suffix == ".tflite")]
    return {p.name: sha256_file(p) for p in paths}


def verify(export_dir="export") -> list[str]:
    """Names of shipped files whose sha256 differs from the manifest, or that are missing."""
    export_dir = Path(export_dir)
    manifest = read_json(export_dir / "MANIFEST.json", "manifest")
    return [name for record in manifest["models"].values() for name in verify_record(export_dir, record)]


def verify_record(export_dir: Path, record: dict) -> list[str]:
    """The files of one manifest entry that are missing or differ from their sha256."""
    return [
        name
        for name, digest in record["files"].items()
        if not (export_dir / name).is_file() or sha256_file(export_dir / name) != digest
    ]


# What a re-export elsewhere must keep (``check_exports``): the same paths on this share of the
# test maps, and outputs this close (output-map units; int8: walk-score units, 0.005-0.02 a step).
SAME_PATHS_NEEDED = 0.99
OUTPUT_TOLERANCE = {"float32": 1e-3, "float16": 1e-2, "int8": 0.5}


def check_exports(
    export_dir="export", maps: int = 200, calibration: int = OURS.calibration_maps
) -> list[dict]:
    """Export every shipped model again into a scratch folder and compare with the shipped files:
    identical bytes, or else outputs within ``OUTPUT_TOLERANCE`` and the same paths on
    ``SAME_PATHS_NEEDED`` of ``maps`` test maps. ``export_dir`` is not touched."""
    export_dir = Path(export_dir)
    names = read_json(export_dir / "MANIFEST.json", "manifest")["models"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp)
        shutil.copy(export_dir / "MANIFEST.json", scratch / "MANIFEST.json")
        for name in names:
            if (export_dir / f"{name}.keras").is_file():
                shutil.copy(export_dir / f"{name}.keras", scratch / f"{name}.keras")
        for path in reexport_all(scratch, calibration):
            rows.append(_compare(path, export_dir / path.name, maps))
    return rows


def _compare(fresh: Path, shipped_file: Path, maps: int) -> dict:
    """One fresh file against the shipped one (the module docstring of ``check_exports``)."""
    from repro.core.grid import encode_batch
    from repro.core.reconstruct import reconstruct_path
    from repro.core.runtime import LiteRTPredictor
    from repro.data.dataset import test_split

    facts = read_json(fresh.with_suffix(".json"), "sidecar")
    row = {
        "file": fresh.name,
        "identical": shipped_file.is_file() and sha256_file(fresh) == sha256_file(shipped_file),
    }
    if row["identical"] or not shipped_file.is_file():
        row["within"] = row["identical"]
        return row
    data = test_split(facts["n"], limit=maps)
    x = encode_batch(data.maps, data.starts[:, :1], data.goals)
    ours, theirs = LiteRTPredictor(fresh)(x), LiteRTPredictor(shipped_file)(x)
    tasks = list(zip(data.maps, data.starts[:, 0], data.goals, strict=True))
    same = [
        reconstruct_path(a, grid, start, goal) == reconstruct_path(b, grid, start, goal)
        for a, b, (grid, start, goal) in zip(ours, theirs, tasks, strict=True)
    ]
    row["same_paths"] = float(np.mean(same))
    row["max_abs_difference"] = float(np.abs(ours - theirs).max())
    row["within"] = bool(
        row["same_paths"] >= SAME_PATHS_NEEDED
        and row["max_abs_difference"] <= OUTPUT_TOLERANCE[facts["variant"]]
    )
    return row
