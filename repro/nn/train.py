"""The learning procedure of section 2.3: MSE, Adam defaults, batch 64, early stopping, 5 runs.

Every epoch ends with an atomic checkpoint (model + optimizer state), then one commit point:
``state.json`` (``repro.nn.record``: epoch, early-stopping state, history with each epoch's
seconds and CPU, precision by epoch), written last, so ``--resume`` continues a killed run at its
last committed epoch and skips finished runs. Each run keeps the weights of its best
validation-accuracy epoch; the best run becomes ``fcn_{n}.keras``.

Layout of ``out/``::

    run_{r}/checkpoint.keras   last finished epoch, with optimizer state (removed when done)
    run_{r}/partial.keras      within the next epoch, every OURS.backup_seconds (repro.nn.resumable);
                               with best.weights.npz it carries a run without its checkpoint
    run_{r}/state.json         the commit point: epoch, early stopping, history, precision
    run_{r}/best.weights.npz   layer weights of the best epoch so far, no optimizer state
    summary.json               every run, and which one is best
    fcn_{n}.keras              the best run's best weights, without optimizer state
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path

import keras
import numpy as np

from repro.config import OURS, PAPER, PRECISIONS, PaperConfig
from repro.core.grid import encode_batch
from repro.data.dataset import Dataset, load, tie_break_of
from repro.files import (
    InputError,
    atomic_write_json,
    check_output_folder,
    read_json,
    sha256_file,
)
from repro.nn.backend import device, distribution_strategy, hardware
from repro.nn.model import build_model, compile_model, dims_of, load_model, network_of, strip_optimizer
from repro.nn.record import (
    BEST_WEIGHTS,
    finished_state,
    load_best_weights,
    new_state,
    plateaued,
    save_best_weights,
)
from repro.nn.resumable import PARTIAL, ResumableEarlyStopping, atomic_save_model
from repro.registry import model_name, model_name_3d


def set_seed(seed: int) -> None:
    """The one place Keras, TensorFlow, numpy and Python seeds are set."""
    keras.utils.set_random_seed(seed)


def arrays(dataset: Dataset) -> tuple[np.ndarray, np.ndarray]:
    """Network inputs (M,n,n,3) and targets (M,n,n,1); several paths are merged into one map."""
    x = encode_batch(dataset.maps, dataset.starts, dataset.goals)
    y = dataset.paths.max(axis=1)[..., None].astype(np.float32)
    return x, y


@dataclass(frozen=True)
class TrainOptions:
    runs: int = PAPER.runs  # section 2.3: five runs
    epochs: int = OURS.max_epochs  # not in the paper: our cap
    seed: int = 0  # run r uses seed + r
    resume: bool = False
    # None: a new run computes in float32 and a resumed run keeps its precision. A name switches
    # a resumed run from its next epoch on (state.json records from which epoch), weights and
    # Adam state carried over; "mixed_bfloat16" is not in the paper: our choice for CPU time.
    precision: str | None = None
    verbose: int = 2  # Keras fit verbosity: 1 = progress bar with ETA, 2 = a line per epoch
    # Stop (unfinished, resumable) at the first epoch that is the run's best once this many
    # seconds have passed since train() began, over all its runs (a session's budget, not a
    # run's): its checkpoint.keras and state.json then carry the run, no best weights beside
    # them. Not in the paper: our choice, for runs that span sessions.
    pause_after: float | None = None
    # Train this run alone (seed + run); the other runs' finished states in ``out/`` count towards
    # the best of ``runs``. Not in the paper: our choice, so five runs spread over sessions or machines.
    only_run: int | None = None
    # repro.nn.model.NETWORKS; None: the paper's for a 2D set, "fcn3d" (the text's widths) for 3D
    network: str | None = None
    # A .keras model of the same network whose weights each new run starts from (Adam starts
    # afresh): a curriculum, smaller maps first, since one set of weights runs at every size; a
    # 2D fcn model starting a 3D run is inflated (``start_from``).
    # Not in the paper: our choice, for the 3D network, whose path cells are under 1% of a 10^3
    # map and which, from a random start there, settles on "no path anywhere" (REPRODUCTION.md).
    init: str | None = None
    # Each path cell's weight in the MSE, the other cells' 1 (None: the paper's plain MSE). Not in
    # the paper: our choice for 3D, whose path cells are 0.8-2.3% of a map against 10% of a
    # 10 x 10 one, and where the plain MSE's network settles on no path anywhere. Recorded in
    # state.json; a resumed run keeps its own; validation stays unweighted.
    path_weight: float | None = None
    # Back up weights and optimizer state within an epoch this often (repro.nn.resumable;
    # None: never). Not in the paper: our choice.
    backup_seconds: float | None = OURS.backup_seconds
    # After each epoch, SR, OP and the share within 10% on this many of the set's first test maps,
    # one view with and without the authors' clean-up, in the epoch's history row and the log
    # (repro.nn.epoch_score; None: not scored). Not in the paper: our choice (issue 68).
    score_maps: int | None = None
    # Stop once two successive epochs each gained less than this many points of that figure's
    # share within 10% with the clean-up (None: no such stop). Not in the paper: issue 68's rule
    # for the 3D run, whose epochs are hours on a CPU while early stopping waits ten of them.
    plateau: float | None = None


def auto_precision() -> str:
    """``--precision auto``: mixed bfloat16 on a CPU with bfloat16 units (AVX-512 BF16 or AMX),
    float32 elsewhere; a GPU trains float32. By measurement (``make bench-steps``, the 3D step):
    1.45x on AMD Zen 5, about 1.1x on Zen 4 and 2.7x on AMX, while without the units it
    crawls. Not in the paper: our choice."""
    from repro.core.cpu import read_cpu
    from repro.nn.backend import gpu_names

    if gpu_names():
        return "float32"
    return "mixed_bfloat16" if read_cpu().bfloat16_units else "float32"


def switch_precision(
    saved: keras.Model, precision: str, config: PaperConfig = PAPER, network: str = "fcn"
) -> keras.Model:
    """The saved model's weights and optimizer state in a network computing at ``precision``."""
    model = compile_model(build_model(config, precision=precision, network=network), config)
    model.set_weights(saved.get_weights())
    model.optimizer.build(model.trainable_variables)
    for target, source in zip(model.optimizer.variables, saved.optimizer.variables, strict=True):
        target.assign(source)
    return model


def path_weights(y: np.ndarray, weight: float | None) -> np.ndarray | None:
    """Per-cell weights of the MSE: ``weight`` on path cells, 1 elsewhere (None: unweighted)."""
    if weight is None:
        return None
    return (1.0 + (weight - 1.0) * y[..., 0]).astype(np.float32)


def resumed_model(run_dir: Path, state: dict) -> keras.Model:
    """The last checkpoint, else the backup within the next epoch: where the first epoch never
    finished, or a run carried as its backup (``carried_as_backup``)."""
    checkpoint = run_dir / "checkpoint.keras"
    return keras.saving.load_model(
        checkpoint if state["epoch"] > 0 and checkpoint.is_file() else run_dir / PARTIAL
    )


def carried_as_backup(run_dir: Path, state: dict) -> bool:
    """Whether a run comes without its checkpoint but with its backup within the next epoch and
    its best weights: a session's partial epoch carried over as one model file (the backup holds
    the optimizer state too; the checkpoint would only repeat it an epoch earlier)."""
    files = [run_dir / PARTIAL, run_dir / BEST_WEIGHTS]
    return bool(state.get("partial")) and all(f.is_file() for f in files)


def start_from(model: keras.Model, path: Path, state: dict) -> None:
    """Give a new run the weights of the model at ``path``; its state records which (name, digest).

    A 2D ``fcn`` model starting a 3D run of the same widths is inflated: each 3x3 kernel becomes
    a 3x3x3 one, spread evenly over the three z taps, so on a map alike on every floor the 3D
    network answers as the 2D one (Carreira and Zisserman's inflation, I3D; not in the paper:
    our choice, so the 3D network starts from a planner rather than from noise)."""
    source = load_model(path)
    inflate = network_of(source) == "fcn" and dims_of(network_of(model)) == 3
    if network_of(source) != network_of(model) and not inflate:
        raise InputError(f"--init {path} is not a {network_of(model)} model (it is {network_of(source)})")
    weights = [inflated(w) for w in source.get_weights()] if inflate else source.get_weights()
    try:
        model.set_weights(weights)
    except ValueError:  # same network name, other widths (a tiny test config, the release's 3D)
        raise InputError(f"--init {path}: its layers do not match this run's network") from None
    state["init"] = {
        "model": path.name,
        "sha256": sha256_file(path),
        **({"inflated": True} if inflate else {}),
    }
    how = "inflated to 3D" if inflate else "as they are"
    print(f"run {state['run']}: starting from the weights of {path.name}, {how}", flush=True)


def inflated(weight: np.ndarray) -> np.ndarray:
    """A 2D kernel (3, 3, in, out) as a 3D one (3, 3, 3, in, out), a third on each z tap; any
    other weight (biases, batch normalisation) as it is."""
    if weight.ndim != 4:
        return weight
    return np.repeat(weight[None], weight.shape[0], axis=0) / weight.shape[0]


def train_run(
    run_dir: Path,
    run: int,
    data,
    options: TrainOptions,
    dataset_sha256: str | None,
    config: PaperConfig,
    pause_at: float | None = None,
    score=None,
) -> dict:
    """Train (or resume) one run to early stopping, or to a pause after ``pause_at``; return its state."""
    run_dir.mkdir(parents=True, exist_ok=True)
    state_file = run_dir / "state.json"
    state = None
    if state_file.exists():
        if not options.resume:
            raise InputError(f"{run_dir} already holds a run; pass --resume to continue it")
        state = read_json(state_file, "training state")
        if state.get("dataset_sha256") != dataset_sha256:
            raise InputError(f"{run_dir} was trained on another dataset; give its own --data or a new --out")
        started = (state.get("init") or {}).get("sha256")
        if options.init is not None and started != sha256_file(options.init):
            raise InputError(
                f"{run_dir} holds a run that did not start from {options.init}; give a new --out"
            )
        if state["finished"]:
            if state.get("stopped_by") == "epoch cap" and options.epochs > state["epoch"]:
                raise InputError(
                    f"run {run} in {run_dir} stopped at the epoch cap of {state['epoch']}; a finished "
                    f"run keeps no optimizer state, so --epochs {options.epochs} cannot extend it: "
                    "use a new --out"
                )
            print(f"run {run} already finished at epoch {state['epoch']}; skipped", flush=True)
            return state
        if state["epoch"] > 0 and not (run_dir / "checkpoint.keras").is_file():
            if not carried_as_backup(run_dir, state):
                raise InputError(
                    f"{run_dir} has {state['epoch']} epochs in state.json but no checkpoint.keras "
                    f"(nor a backup within the next epoch, {PARTIAL}, with {BEST_WEIGHTS})"
                )
        if state.get("partial") and not (run_dir / PARTIAL).is_file():
            if state["epoch"] == 0:
                raise InputError(
                    f"{run_dir}: state.json names a backup within epoch 1 but {PARTIAL} is absent"
                )
            state.pop("partial")  # carried without its backup: the epoch starts from its checkpoint
    set_seed((state or {}).get("seed", options.seed + run) + (state or {}).get("epoch", 0))
    (x_train, y_train), (x_val, y_val) = data
    network = (state or {}).get("network") or options.network or "fcn"
    with distribution_strategy().scope():
        if state is not None and (state["epoch"] > 0 or state.get("partial")):
            model = resumed_model(run_dir, state)
            print(f"run {run}: resuming after epoch {state['epoch']} on {device()}", flush=True)
            checkpointed = state["epoch"] > 0 and (run_dir / "checkpoint.keras").is_file()
            if checkpointed and state["best_epoch"] == state["epoch"]:
                # The best epoch is the checkpointed one: its weights, whatever a kill after the
                # commit point left in best.weights.npz (or a carry of the checkpoint alone).
                save_best_weights(model, run_dir / BEST_WEIGHTS)
            elif state["epoch"] > 0 and not (run_dir / BEST_WEIGHTS).is_file():
                # A run carried as its checkpoint alone: its best epoch must be the last one.
                if state["best_epoch"] != state["epoch"]:
                    raise InputError(
                        f"{run_dir} lacks {BEST_WEIGHTS}, and its best epoch {state['best_epoch']} "
                        f"is not the checkpointed epoch {state['epoch']}"
                    )
                save_best_weights(model, run_dir / BEST_WEIGHTS)
            if state.get("partial"):  # after the best weights: those are the checkpoint's
                if state["epoch"] > 0 and (run_dir / "checkpoint.keras").is_file():
                    model = keras.saving.load_model(run_dir / PARTIAL)
                partial = state["partial"]
                print(
                    f"run {run}: epoch {partial['epoch']} again from its backup after batch "
                    f"{partial['batches']}",
                    flush=True,
                )
            if options.precision not in (None, state["precision"][-1][1]):
                model = switch_precision(model, options.precision, config, network)
                state["precision"].append([state["epoch"] + 1, options.precision])
                print(f"run {run}: {options.precision} from epoch {state['epoch'] + 1}", flush=True)
        else:
            state = new_state(run, options.seed + run, options.precision or "float32", dataset_sha256)
            if network != "fcn":
                state["network"] = network
            if options.path_weight is not None:
                state["path_weight"] = float(options.path_weight)
            print(
                f"run {run}: {network}, seed {state['seed']}, {state['precision'][0][1]}, on {device()}",
                flush=True,
            )
            model = compile_model(
                build_model(config, precision=state["precision"][0][1], network=network), config
            )
            if options.init is not None:
                start_from(model, Path(options.init), state)
    replicas = distribution_strategy().num_replicas_in_sync
    if replicas > 1:
        # MirroredStrategy splits each batch across replicas and refuses unequal halves; a set
        # whose length is a multiple of the replicas ends in such a batch (64 is one already).
        keep = len(x_train) - len(x_train) % replicas
        x_train, y_train = x_train[:keep], y_train[:keep]
        keep = len(x_val) - len(x_val) % replicas
        x_val, y_val = x_val[:keep], y_val[:keep]
    stopper = ResumableEarlyStopping(
        run_dir,
        config.patience,
        state,
        pause_at,
        options.backup_seconds,
        score=score,
        plateau=options.plateau,
    )
    flat = plateaued(state["history"], options.plateau)
    if state["wait"] < config.patience and state["epoch"] < options.epochs and not flat:
        model.fit(
            x_train,
            y_train,
            sample_weight=path_weights(y_train, state.get("path_weight")),
            batch_size=config.batch_size,
            epochs=options.epochs,
            initial_epoch=state["epoch"],
            validation_data=(x_val, y_val),
            shuffle=True,
            callbacks=[stopper],
            verbose=options.verbose,
        )
    if stopper.paused:
        return state  # unfinished: --resume continues from its checkpoint
    if stopper.nonfinite is not None:  # the epoch it happened in is dropped; the last good one stays
        state["stopped_by"] = f"non-finite loss in epoch {stopper.nonfinite}"
        if state["epoch"] == 0 or not (run_dir / BEST_WEIGHTS).is_file():
            state["finished"] = False
            atomic_write_json(state_file, state)
            raise InputError(
                f"{run_dir}: the loss became non-finite in epoch {stopper.nonfinite}, before any good epoch"
            )
    state["finished"] = True
    state["stopped_by"] = (
        state.get("stopped_by")
        if stopper.nonfinite is not None
        else (
            "early stopping"
            if state["wait"] >= config.patience
            else "plateau"
            if plateaued(state["history"], options.plateau)
            else "epoch cap"
        )
    )
    atomic_write_json(state_file, state)
    (run_dir / "checkpoint.keras").unlink(missing_ok=True)
    return state


def train(data_path, out_dir, options: TrainOptions = TrainOptions(), config: PaperConfig = PAPER) -> dict:
    """Run ``options.runs`` runs on a dataset file; write the best as ``fcn_{n}.keras``."""
    pause_at = None if options.pause_after is None else time.perf_counter() + options.pause_after
    if options.runs < 1 or options.epochs < 1:
        raise InputError("runs and epochs must be positive")
    if options.path_weight is not None and not 0 < options.path_weight < math.inf:
        raise InputError(f"--path-weight must be a positive finite number, got {options.path_weight}")
    for name, value in (("--pause-after", options.pause_after), ("--plateau", options.plateau)):
        if value is not None and not math.isfinite(value):
            raise InputError(f"{name} must be a finite number, got {value}")
    if options.precision not in (None, *PRECISIONS):
        raise InputError(f"precision must be one of {', '.join(PRECISIONS)}, not {options.precision!r}")
    out_dir = Path(out_dir)
    check_output_folder(out_dir, "--out")  # a file, or a read-only place, before anything is read
    dataset = load(data_path)
    size = dataset.maps.shape[1]
    dims = dataset.maps.ndim - 1
    network = options.network or ("fcn3d" if dims == 3 else "fcn")
    if dims_of(network) != dims:
        raise InputError(f"{data_path} holds {dims}D maps; network {network} plans in {dims_of(network)}D")
    options = dataclasses.replace(options, network=network)
    if options.init is not None:
        given = network_of(load_model(options.init))
        if given != network and not (given == "fcn" and dims == 3):  # a 2D model inflates (start_from)
            raise InputError(f"--init {options.init} is not a {network} model (this set trains {network})")
    train_split, validation_split = dataset.split("train"), dataset.split("validation")
    if len(train_split) == 0 or len(validation_split) == 0:
        raise InputError(
            f"{data_path} has {len(train_split)} training and {len(validation_split)} validation maps; "
            "early stopping needs both (use at least 15 samples)"
        )
    data = (arrays(train_split), arrays(validation_split))
    digest = dataset.manifest.get("sha256")
    if options.only_run is not None and not 0 <= options.only_run < options.runs:
        raise InputError(f"--only-run must be in 0..{options.runs - 1}, got {options.only_run}")
    if options.score_maps is not None and options.score_maps < 1:
        raise InputError(f"--score-maps must be at least 1, got {options.score_maps}")
    score = None
    if options.score_maps:
        from repro.nn.epoch_score import EpochScore

        test = dataset.split("test")
        if len(test) == 0:
            raise InputError(f"{data_path} has no test maps for --score-maps")
        score = EpochScore(test, options.score_maps)
    chosen = range(options.runs) if options.only_run is None else [options.only_run]
    for r in chosen:
        run_dir = out_dir / f"run_{r}"
        if not train_run(run_dir, r, data, options, digest, config, pause_at, score)["finished"]:
            break  # paused: the later runs wait for the next --resume
    states = [finished_state(out_dir / f"run_{r}", digest) for r in range(options.runs)]
    if any(s is None for s in states):
        waiting = [r for r, s in enumerate(states) if s is None]
        return {"finished": False, "waiting_for": waiting, "runs": [s for s in states if s is not None]}
    best = max(states, key=lambda s: s["best_val_accuracy"])
    model = build_model(config, network=network)
    load_best_weights(model, out_dir / f"run_{best['run']}" / BEST_WEIGHTS)
    final = out_dir / f"{model_name(size) if dims == 2 else model_name_3d(size, network)}.keras"
    atomic_save_model(strip_optimizer(model, config), final)
    summary = {
        "finished": True,
        "size": size,
        "network": network,
        "dataset": str(data_path),
        "dataset_sha256": dataset.manifest.get("sha256"),
        "tie_break": tie_break_of(dataset.manifest),
        "runs": states,
        "best_run": best["run"],
        "best_val_accuracy": best["best_val_accuracy"],
        "best_of": len(states),
        "init": best.get("init"),
        "path_weight": best.get("path_weight"),
        "model": final.name,
        "hardware": hardware(),
    }
    atomic_write_json(out_dir / "summary.json", summary)
    return summary
