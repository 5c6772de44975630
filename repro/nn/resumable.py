"""Early stopping of section 2.3 (validation accuracy, patience 10) that survives a killed process.

Keras' EarlyStopping forgets its best value and patience counter on restart, so a resumed run
would stop late; here both live in ``state.json`` (``repro.nn.record``), written after each
epoch's checkpoint. Within an epoch, every ``backup_seconds`` (not in the paper: our choice, for
a 10^3 3D epoch that outlasts a session) the model and its optimizer state go to
``partial.keras`` and ``state.json`` says after which batch of which epoch: a resumed run starts
that epoch again from those weights, as Keras' own BackupAndRestore does, so a killed process
loses at most ``backup_seconds`` of training (the epoch's history row then says
``resumed_after_batches``: it saw more batches than one pass).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import keras

from repro.files import atomic_path, atomic_write_json
from repro.nn.backend import device
from repro.nn.record import BEST_WEIGHTS, PARTIAL, plateaued, save_best_weights


def atomic_save_model(model: keras.Model, path: Path) -> None:
    with atomic_path(path) as tmp:
        model.save(tmp)


class ResumableEarlyStopping(keras.callbacks.Callback):
    """Early stopping whose state lives in ``state.json``, with backups within each epoch."""

    def __init__(
        self,
        run_dir: Path,
        patience: int,
        state: dict,
        pause_at: float | None = None,
        backup_seconds: float | None = None,
        score=None,
        plateau: float | None = None,
    ):
        super().__init__()
        self.run_dir, self.patience, self.state = run_dir, patience, state
        self.clock = time.perf_counter()
        # pause_at: a time.perf_counter() instant, the same for every run of one train() call
        self.pause_at, self.paused = pause_at, False
        self.backup_seconds, self.backed_up = backup_seconds, time.perf_counter()
        # A resumed partial epoch: its batches before the kill and the seconds they took.
        self.resumed = dict(state.get("partial") or {})
        # An epoch's seconds mean little without the machine: a run spanning sessions changes CPUs.
        self.cpu = device()
        # score(model) -> dict after each epoch, kept in its history row (repro.nn.epoch_score);
        # plateau: stop where its figure gained less than that two epochs running (train.plateaued)
        self.score, self.plateau = score, plateau
        self.nonfinite = None  # the epoch whose loss became NaN or infinite: it stops, uncommitted

    def on_train_begin(self, logs=None):
        self.clock = self.backed_up = time.perf_counter()

    def on_train_batch_end(self, batch, logs=None):
        loss = (logs or {}).get("loss")
        if loss is not None and not math.isfinite(float(loss)):
            # Keras' TerminateOnNaN stops too, but would let this epoch be committed
            self.nonfinite, self.model.stop_training = self.state["epoch"] + 1, True
            print(
                f"run {self.state['run']}: the loss became {float(loss)} in epoch {self.nonfinite}; stopped",
                flush=True,
            )
            return
        now = time.perf_counter()
        if self.backup_seconds is None or now - self.backed_up < self.backup_seconds:
            return
        self.backed_up = now
        atomic_save_model(self.model, self.run_dir / PARTIAL)
        self.state["partial"] = {
            "epoch": self.state["epoch"] + 1,
            "batches": self.resumed.get("batches", 0) + batch + 1,
            "seconds": round(self.resumed.get("seconds", 0.0) + now - self.clock, 2),
        }
        atomic_write_json(self.run_dir / "state.json", self.state)

    def on_epoch_end(self, epoch, logs=None):
        if self.nonfinite is not None:
            return  # nothing of this epoch is kept: state.json and the checkpoint stay the last good ones
        logs = logs or {}
        # Epoch to epoch: each epoch's seconds include the previous epoch's checkpoint.
        now = time.perf_counter()
        seconds, self.clock = now - self.clock + self.resumed.get("seconds", 0.0), now
        accuracy = float(logs["val_accuracy"])
        state = self.state
        row = {"epoch": epoch + 1, "seconds": round(seconds, 2), "cpu": self.cpu}
        row.update({k: float(v) for k, v in logs.items()})
        if self.resumed:
            row["resumed_after_batches"] = self.resumed["batches"]
        if self.score is not None:
            from repro.nn.epoch_score import line

            row["test"] = self.score(self.model)
            row["test"]["seconds"] = round(time.perf_counter() - now, 2)
            self.clock = time.perf_counter()  # the next epoch's seconds leave the scoring out
            print(f"run {state['run']} epoch {epoch + 1}: {line(row['test'])}", flush=True)
        self.resumed = {}
        state["history"].append(row)
        best = accuracy > state["best_val_accuracy"]
        if best:
            state.update(best_val_accuracy=accuracy, best_epoch=epoch + 1, wait=0)
        else:
            state["wait"] += 1
        state["epoch"] = epoch + 1
        state["seconds"] = state["seconds"] + seconds
        state.pop("partial", None)
        atomic_save_model(self.model, self.run_dir / "checkpoint.keras")
        # The commit point: a kill before this line replays the epoch from the last state.json.
        atomic_write_json(self.run_dir / "state.json", state)
        # After the commit point (issue 65): a kill before it leaves the last committed epoch's
        # best weights; a kill after it, before this, leaves a best epoch that is the
        # checkpointed one, whose weights a resume writes again (repro.nn.train.train_run).
        if best:
            save_best_weights(self.model, self.run_dir / BEST_WEIGHTS)
        (self.run_dir / PARTIAL).unlink(missing_ok=True)
        self.backed_up = now
        print(
            f"run {state['run']} epoch {epoch + 1}: val_accuracy {accuracy:.5f} "
            f"(best {state['best_val_accuracy']:.5f} at {state['best_epoch']}, wait {state['wait']}) "
            f"{seconds:.1f}s",
            flush=True,
        )
        if state["wait"] >= self.patience or plateaued(state["history"], self.plateau):
            self.model.stop_training = True
        elif self.pause_at is not None and now >= self.pause_at and state["best_epoch"] == state["epoch"]:
            # The checkpoint is now the best epoch, so it alone (with state.json) carries the run.
            self.model.stop_training, self.paused = True, True
            print(f"run {state['run']}: paused after epoch {epoch + 1}, its best so far", flush=True)
