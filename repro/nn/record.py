"""A run's record on disk (section 2.3's runs, made to span sessions): ``state.json``, the
weights of its best epoch, and a shipped best-of-one model adopted as run 0 of a best of five.

``state.json`` holds the run's seed, dataset sha256, epoch, early-stopping state (best
validation accuracy, best epoch, wait), wall seconds, precision segments and one history row per
finished epoch (its seconds, its CPU and Keras' logs); ``repro.nn.train`` writes it after each
epoch's checkpoint and reads it to resume.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from repro.data.dataset import load
from repro.files import InputError, atomic_write_bytes, atomic_write_json, read_json

BEST_WEIGHTS = "best.weights.npz"
PARTIAL = "partial.keras"  # weights and optimizer state within the epoch after the last checkpoint


def new_state(run: int, seed: int, precision: str, dataset_sha256: str | None) -> dict:
    return {
        "run": run,
        "seed": seed,
        "dataset_sha256": dataset_sha256,
        "history": [],  # one row per finished epoch
        "epoch": 0,
        "best_val_accuracy": -1.0,
        "best_epoch": 0,
        "wait": 0,
        "seconds": 0.0,
        "finished": False,
        "precision": [[1, precision]],  # [first epoch, policy] segments
    }


def cpu_segments(state: dict) -> list:
    """The CPU of each epoch as ``[first epoch, CPU]`` segments; CPU ``None`` for epochs recorded
    before the history named it, and for every epoch of a run adopted without history."""
    if not state["history"] and state.get("epoch", 0) > 0:
        return [[1, None]]
    segments = []
    for row in state["history"]:
        if not segments or segments[-1][1] != row.get("cpu"):
            segments.append([row["epoch"], row.get("cpu")])
    return segments


def plateaued(history: list, points: float | None) -> bool:
    """Whether the last two epochs each gained less than ``points`` of the share within 10% with
    the clean-up on the scored test maps (``--score-maps``); False before three scored epochs."""
    if points is None:
        return False
    shares = [row["test"]["cleaned"]["within_10"] for row in history if "test" in row]
    if len(shares) < 3:
        return False
    return all(later - earlier < points for earlier, later in zip(shares[-3:], shares[-2:]))


def save_best_weights(model, path: Path) -> None:
    """Layer weights only (2.8 MB): Keras' ``save_weights`` would add 5.7 MB of Adam state."""
    buffer = io.BytesIO()
    np.savez(buffer, *model.get_weights())
    atomic_write_bytes(path, buffer.getvalue())


def load_best_weights(model, path: Path) -> None:
    with np.load(path, allow_pickle=False) as archive:
        model.set_weights([archive[f"arr_{i}"] for i in range(len(archive.files))])


def finished_state(run_dir: Path, dataset_sha256: str | None) -> dict | None:
    """A finished run's state on the same dataset, or None while it has not finished."""
    state_file = run_dir / "state.json"
    if not state_file.is_file():
        return None
    state = read_json(state_file, "training state")
    if state.get("dataset_sha256") != dataset_sha256:
        raise InputError(f"{run_dir} was trained on another dataset; give its own --data or a new --out")
    if not state["finished"]:
        return None
    if not (run_dir / BEST_WEIGHTS).is_file():
        raise InputError(f"{run_dir} has finished but lacks {BEST_WEIGHTS}")
    return state


def adopt_shipped(model_path, out_dir, data_path) -> dict:
    """Record a shipped best-of-one model as the finished run 0 of ``out_dir``.

    A shipped model trained as one run (seed 0, its manifest entry) is run 0 of the paper's best
    of five: its state.json is rebuilt from the manifest (epochs, best epoch, validation accuracy,
    precision, seconds; no per-epoch history, which the manifest does not keep) and its weights
    become run 0's best weights, so ``--only-run 1..4`` add the other four. Refused unless the
    manifest says it was one run on this very dataset.
    """
    model_path, run_dir = Path(model_path), Path(out_dir) / "run_0"
    manifest = read_json(model_path.parent / "MANIFEST.json", "manifest")
    record = manifest["models"].get(model_path.stem)
    digest = load(data_path).manifest.get("sha256")
    if record is None or record.get("best_of_runs") != 1 or record.get("best_run") != 0:
        raise InputError(f"{model_path} is not a shipped best-of-one run 0 in its MANIFEST.json")
    if record.get("dataset_sha256") != digest:
        raise InputError(f"{model_path} was trained on another dataset than {data_path}")
    if (run_dir / "state.json").exists():
        raise InputError(f"{run_dir} already holds a run")
    state = new_state(0, 0, record["precision"]["0"][0][1], digest)
    state.update(
        epoch=record["epochs"]["0"],
        best_epoch=record["best_epochs"]["0"],
        best_val_accuracy=record["best_val_accuracy"],
        wait=record["epochs"]["0"] - record["best_epochs"]["0"],
        seconds=record["wall_seconds"],
        precision=record["precision"]["0"],
        finished=True,
        stopped_by=record["stopped_by"]["0"],
        adopted_from=f"{model_path.name} (sha256 {record['files'][model_path.name]})",
    )
    run_dir.mkdir(parents=True)
    from repro.nn.model import load_model

    save_best_weights(load_model(model_path), run_dir / BEST_WEIGHTS)
    atomic_write_json(run_dir / "state.json", state)
    return state
