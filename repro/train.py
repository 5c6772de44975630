"""The learning procedure of section 2.3: MSE, Adam defaults, batch 64, early stopping, 5 runs.

Every epoch ends with an atomic checkpoint (model + optimizer state + early-stopping state), so
``--resume`` continues a killed run at its last finished epoch and skips finished runs. Each run
keeps the weights of its best validation-accuracy epoch; the best run becomes ``fcn_{n}.keras``.

Layout of ``out/``::

    run_{r}/checkpoint.keras   last finished epoch, with optimizer state (removed when done)
    run_{r}/state.json         epoch, early-stopping state, precision by epoch, finished flag
    run_{r}/best.weights.h5    weights of the best epoch so far
    run_{r}/history.csv        one row per epoch
    summary.json               every run, and which one is best
    fcn_{n}.keras              the best run's best weights, without optimizer state
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import keras
import numpy as np
import tensorflow as tf

from repro.config import PAPER
from repro.dataset import Dataset, load
from repro.files import atomic_write_json
from repro.grid import encode_batch
from repro.model import PRECISIONS, build_model, compile_model, strip_optimizer


def set_seed(seed: int) -> None:
    """The one place Keras, TensorFlow, numpy and Python seeds are set."""
    keras.utils.set_random_seed(seed)


def arrays(dataset: Dataset) -> tuple[np.ndarray, np.ndarray]:
    """Network inputs (M,n,n,3) and targets (M,n,n,1); several paths are merged into one map."""
    x = encode_batch(dataset.maps, dataset.starts, dataset.goals)
    y = dataset.paths.max(axis=1)[..., None].astype(np.float32)
    return x, y


def atomic_save_model(model: keras.Model, path: Path) -> None:
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.keras")
    model.save(tmp)
    os.replace(tmp, path)


def atomic_save_weights(model: keras.Model, path: Path) -> None:
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.weights.h5")
    model.save_weights(tmp)
    os.replace(tmp, path)


class ResumableEarlyStopping(keras.callbacks.Callback):
    """Early stopping on validation accuracy whose state survives a killed process.

    Keras' EarlyStopping forgets its best value and patience counter on restart, so a resumed
    run would stop late; here both live in ``state.json``, written after each epoch's checkpoint.
    """

    def __init__(self, run_dir: Path, patience: int, state: dict):
        super().__init__()
        self.run_dir, self.patience, self.state = run_dir, patience, state
        self.clock = time.perf_counter()

    def on_train_begin(self, logs=None):
        self.clock = time.perf_counter()

    def on_epoch_end(self, epoch, logs=None):
        logs = logs or {}
        # Epoch to epoch: each epoch's seconds include the previous epoch's checkpoint.
        now = time.perf_counter()
        seconds, self.clock = now - self.clock, now
        accuracy = float(logs["val_accuracy"])
        state = self.state
        row = {"epoch": epoch + 1, "seconds": round(seconds, 2), **{k: float(v) for k, v in logs.items()}}
        history = self.run_dir / "history.csv"
        write_header = not history.exists()
        with open(history, "a", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(row))
            if write_header:
                writer.writeheader()
            writer.writerow(row)
        if accuracy > state["best_val_accuracy"]:
            state.update(best_val_accuracy=accuracy, best_epoch=epoch + 1, wait=0)
            atomic_save_weights(self.model, self.run_dir / "best.weights.h5")
        else:
            state["wait"] += 1
        state["epoch"] = epoch + 1
        state["seconds"] = state.get("seconds", 0.0) + seconds
        atomic_save_model(self.model, self.run_dir / "checkpoint.keras")
        atomic_write_json(self.run_dir / "state.json", state)
        print(
            f"run {state['run']} epoch {epoch + 1}: val_accuracy {accuracy:.5f} "
            f"(best {state['best_val_accuracy']:.5f} at {state['best_epoch']}, wait {state['wait']}) "
            f"{seconds:.1f}s",
            flush=True,
        )
        if state["wait"] >= self.patience:
            self.model.stop_training = True


@dataclass(frozen=True)
class TrainOptions:
    runs: int = PAPER.runs  # section 2.3: five runs
    epochs: int = PAPER.max_epochs  # not in the paper: our cap
    seed: int = 0  # run r uses seed + r
    resume: bool = False
    # None: a new run computes in float32 and a resumed run keeps its precision. A name switches
    # a resumed run from its next epoch on (state.json records from which epoch), weights and
    # Adam state carried over; "mixed_bfloat16" is not in the paper: our choice for CPU time.
    precision: str | None = None
    verbose: int = 2  # Keras fit verbosity: 1 = progress bar with ETA, 2 = a line per epoch


def new_state(run: int, seed: int, precision: str = "float32") -> dict:
    return {
        "run": run,
        "seed": seed,
        "epoch": 0,
        "best_val_accuracy": -1.0,
        "best_epoch": 0,
        "wait": 0,
        "seconds": 0.0,
        "finished": False,
        "precision": [[1, precision]],  # [first epoch, policy] segments
    }


def switch_precision(saved: keras.Model, precision: str) -> keras.Model:
    """The saved model's weights and optimizer state in a network computing at ``precision``."""
    model = compile_model(build_model(precision=precision))
    model.set_weights(saved.get_weights())
    model.optimizer.build(model.trainable_variables)
    for target, source in zip(model.optimizer.variables, saved.optimizer.variables, strict=True):
        target.assign(source)
    return model


def train_run(run_dir: Path, run: int, data, options: TrainOptions) -> dict:
    """Train (or resume) one run to early stopping; return its final state."""
    run_dir.mkdir(parents=True, exist_ok=True)
    state_file = run_dir / "state.json"
    if state_file.exists():
        if not options.resume:
            raise ValueError(f"{run_dir} already holds a run; pass --resume to continue it")
        state = json.loads(state_file.read_text())
        state.setdefault("precision", [[1, "float32"]])  # runs from before the record
        if state["finished"]:
            print(f"run {run} already finished at epoch {state['epoch']}; skipped", flush=True)
            return state
    else:
        state = new_state(run, options.seed + run)
    set_seed(state["seed"] + state["epoch"])
    (x_train, y_train), (x_val, y_val) = data
    strategy = tf.distribute.MirroredStrategy() if len(tf.config.list_physical_devices("GPU")) > 1 else None
    with strategy.scope() if strategy else contextlib.nullcontext():
        if state["epoch"] > 0 and (run_dir / "checkpoint.keras").exists():
            model = keras.saving.load_model(run_dir / "checkpoint.keras")
            trim_history(run_dir / "history.csv", state["epoch"])
            print(f"run {run}: resuming after epoch {state['epoch']}", flush=True)
            if options.precision not in (None, state["precision"][-1][1]):
                model = switch_precision(model, options.precision)
                state["precision"].append([state["epoch"] + 1, options.precision])
                print(f"run {run}: {options.precision} from epoch {state['epoch'] + 1}", flush=True)
        else:
            state = new_state(run, options.seed + run, options.precision or "float32")
            (run_dir / "history.csv").unlink(missing_ok=True)
            model = compile_model(build_model(precision=state["precision"][0][1]))
    stopper = ResumableEarlyStopping(run_dir, PAPER.patience, state)
    if state["wait"] < PAPER.patience and state["epoch"] < options.epochs:
        model.fit(
            x_train,
            y_train,
            batch_size=PAPER.batch_size,
            epochs=options.epochs,
            initial_epoch=state["epoch"],
            validation_data=(x_val, y_val),
            shuffle=True,
            callbacks=[stopper],
            verbose=options.verbose,
        )
    state["finished"] = True
    state["stopped_by"] = "early stopping" if state["wait"] >= PAPER.patience else "epoch cap"
    atomic_write_json(state_file, state)
    (run_dir / "checkpoint.keras").unlink(missing_ok=True)
    return state


def trim_history(path: Path, epochs: int) -> None:
    """Drop rows past the checkpointed epoch: a kill can land between the row and the checkpoint."""
    if not path.exists():
        return
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    kept = [row for row in rows if int(row["epoch"]) <= epochs]
    if len(kept) != len(rows) and kept:
        with open(path, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(kept[0]))
            writer.writeheader()
            writer.writerows(kept)


def train(data_path, out_dir, options: TrainOptions = TrainOptions()) -> dict:
    """Run ``options.runs`` runs on a dataset file; write the best as ``fcn_{n}.keras``."""
    if options.runs < 1 or options.epochs < 1:
        raise ValueError("runs and epochs must be positive")
    if options.precision not in (None, *PRECISIONS):
        raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, not {options.precision!r}")
    dataset = load(data_path)
    size = dataset.maps.shape[1]
    out_dir = Path(out_dir)
    data = (arrays(dataset.split("train")), arrays(dataset.split("validation")))
    states = [train_run(out_dir / f"run_{r}", r, data, options) for r in range(options.runs)]
    best = max(states, key=lambda s: s["best_val_accuracy"])
    model = build_model()
    model.load_weights(out_dir / f"run_{best['run']}" / "best.weights.h5")
    final = out_dir / f"fcn_{size}.keras"
    atomic_save_model(strip_optimizer(model), final)
    summary = {
        "size": size,
        "dataset": str(data_path),
        "dataset_sha256": dataset.manifest.get("sha256"),
        "runs": states,
        "best_run": best["run"],
        "best_val_accuracy": best["best_val_accuracy"],
        "best_of": len(states),
        "model": final.name,
        "hardware": hardware(),
    }
    atomic_write_json(out_dir / "summary.json", summary)
    return summary


def hardware() -> str:
    gpus = tf.config.list_physical_devices("GPU")
    return f"{len(gpus)} GPU" if gpus else f"CPU, {os.cpu_count()} cores"
