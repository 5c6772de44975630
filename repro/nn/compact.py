"""A run's carry between sessions, compact (issue 68; section 2.3's run made to span sessions).

A 3D run outlasts a session, and what carries it (the weights and Adam's state at its last
commit point) is 25 MB as a float32 ``checkpoint.keras``; git keeps every carry forever. Here it
goes as one ``carry.npz`` of half the size: the weights and Adam's first moments in float16, its
second moments as their square roots in float16 (a second moment is a squared gradient, 1e-10
and less, under float16's range; its root, what Adam divides by, is not), the step count and
the learning rate exact; the best epoch's weights in float16 where they are not the carried
ones; ``state.json`` beside it, as it is. ``unpack`` builds the run's network again and writes
``checkpoint.keras`` (or ``partial.keras`` for a carry within an epoch), ``best.weights.npz``
and ``state.json`` last, so that ``repro train --resume`` goes on. Not in the paper: our choice.

    python -m repro.nn.compact pack runs/fcn3d_10_on carry/fcn3d_10_on
    python -m repro.nn.compact unpack carry/fcn3d_10_on runs/fcn3d_10_on
"""

from __future__ import annotations

import io
import shutil
import sys
from pathlib import Path

import numpy as np

from repro.config import PAPER, PaperConfig
from repro.files import InputError, atomic_path, atomic_write_bytes, read_json
from repro.nn.record import BEST_WEIGHTS, PARTIAL, save_best_weights

CARRY, STATE, CHECKPOINT = "carry.npz", "state.json", "checkpoint.keras"
HALF_MAX = 60000.0  # past this an array stays float32 (float16 ends at 65504)


def _half(value: np.ndarray) -> np.ndarray:
    return value.astype(np.float16) if np.abs(value).max(initial=0.0) < HALF_MAX else value


def resumable_model(run_dir: Path, state: dict):
    """The model a resume would start from: the backup within the next epoch, else the checkpoint."""
    import keras

    path = run_dir / (PARTIAL if state.get("partial") else CHECKPOINT)
    if not path.is_file():
        raise InputError(f"{run_dir}: {path.name} is absent, so there is nothing to carry")
    return keras.saving.load_model(path)


def pack(run_folder, out, run: int = 0) -> Path:
    """``run_{run}`` of ``run_folder`` as ``out/carry.npz`` and ``out/state.json``."""
    run_dir, out = Path(run_folder) / f"run_{run}", Path(out)
    state = read_json(run_dir / STATE, "run state")
    if state.get("finished"):
        raise InputError(f"{run_dir} has finished: ship it (make ship-3d) instead of carrying it")
    model = resumable_model(run_dir, state)
    arrays = {f"weight_{i}": _half(w) for i, w in enumerate(model.get_weights())}
    for i, variable in enumerate(model.optimizer.variables):
        value = np.asarray(variable.numpy())
        if value.ndim == 0:  # the step count and the learning rate, exact
            arrays[f"optimizer_{i}"] = value
        elif variable.path.endswith("_velocity"):
            arrays[f"optimizer_{i}_root"] = _half(np.sqrt(np.maximum(value, 0.0)))
        else:
            arrays[f"optimizer_{i}"] = _half(value)
    own_best = state["best_epoch"] == state["epoch"] and not state.get("partial")
    if not own_best and (run_dir / BEST_WEIGHTS).is_file():
        with np.load(run_dir / BEST_WEIGHTS) as best:
            arrays.update({f"best_{k}": _half(best[k]) for k in best.files})
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    atomic_write_bytes(out / CARRY, buffer.getvalue())
    with atomic_path(out / STATE) as tmp:
        shutil.copyfile(run_dir / STATE, tmp)
    return out / CARRY


def unpack(source, run_folder, run: int = 0, config: PaperConfig = PAPER) -> Path:
    """``source``'s carry back into ``run_folder/run_{run}``, ready for ``repro train --resume``
    (``config``: the network's shape, the paper's unless a test trains a tiny one)."""
    from repro.nn.model import build_model, compile_model
    from repro.nn.resumable import atomic_save_model

    source, run_dir = Path(source), Path(run_folder) / f"run_{run}"
    if not (source / CARRY).is_file() or not (source / STATE).is_file():
        raise InputError(f"{source} holds no {CARRY} and {STATE}: not what pack writes")
    state = read_json(source / STATE, "run state")
    with np.load(source / CARRY) as carried:
        arrays = {k: carried[k] for k in carried.files}
    network = state.get("network") or "fcn"
    model = compile_model(build_model(config, precision=state["precision"][-1][1], network=network), config)
    weights = [arrays[f"weight_{i}"].astype(np.float32) for i in range(len(model.get_weights()))]
    model.set_weights(weights)
    model.optimizer.build(model.trainable_variables)
    for i, variable in enumerate(model.optimizer.variables):
        if f"optimizer_{i}_root" in arrays:
            variable.assign(np.square(arrays[f"optimizer_{i}_root"].astype(np.float32)))
        else:
            variable.assign(arrays[f"optimizer_{i}"].astype(variable.dtype))
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_save_model(model, run_dir / (PARTIAL if state.get("partial") else CHECKPOINT))
    best = sorted((k for k in arrays if k.startswith("best_")), key=lambda k: int(k.rsplit("_", 1)[1]))
    if best:
        buffer = io.BytesIO()
        np.savez(buffer, *[arrays[k].astype(np.float32) for k in best])
        atomic_write_bytes(run_dir / BEST_WEIGHTS, buffer.getvalue())
    elif state["epoch"] > 0:
        save_best_weights(model, run_dir / BEST_WEIGHTS)
    with atomic_path(run_dir / STATE) as tmp:  # the commit point, last
        shutil.copyfile(source / STATE, tmp)
    return run_dir


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 3 or args[0] not in ("pack", "unpack"):
        print(
            "usage: python -m repro.nn.compact pack RUN_FOLDER OUT | unpack CARRY RUN_FOLDER", file=sys.stderr
        )
        return 2
    try:
        written = (pack if args[0] == "pack" else unpack)(args[1], args[2])
    except InputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args[0] == "pack":
        run_dir = Path(args[1]) / "run_0"
        carried = max((run_dir / n for n in (PARTIAL, CHECKPOINT) if (run_dir / n).is_file()), key=_mtime)
        print(
            f"pack: {written} ({written.stat().st_size / 1e6:.1f} MB; the {carried.name} it carries: "
            f"{carried.stat().st_size / 1e6:.1f} MB)"
        )
    else:
        print(f"unpack: {written}")
    return 0


def _mtime(path: Path) -> float:
    return path.stat().st_mtime


if __name__ == "__main__":
    sys.exit(main())
