"""Section 2.3's training on several machines: ``tf.distribute``'s MultiWorkerMirroredStrategy
(not in the paper: our choice, for the 3D network, whose epochs are hours on one CPU).

Keras 3's ``model.fit`` refuses this strategy's per-replica values (keras-team/keras#20585), so
the run is a plain loop under it: each worker reads its own shard of the training set (every
``workers``-th map from its index), takes ``batch_size / workers`` maps a step, and the strategy
sums the gradients over the workers, so a step sees the paper's batch of 32 across the cluster
and the same maps one process would. The paper's loss (MSE), optimiser (Adam, Keras defaults)
and early stopping on validation accuracy (patience 10) hold; batch normalisation keeps each
worker's statistics of its own half-batch (``tf.distribute``'s default). The chief (worker 0)
writes the record and the model after each epoch, atomically; the others write nothing.

A cluster is ``TF_CONFIG`` (TensorFlow's own variable) or ``--workers host:port,...`` with
``--worker-index`` (written into ``TF_CONFIG`` before TensorFlow starts).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from repro.config import PAPER, PaperConfig
from repro.files import InputError, atomic_write_json


def join_cluster(workers: str | None, index: int | None) -> dict | None:
    """The cluster this process joins, from ``--workers``/``--worker-index`` (then written into
    ``TF_CONFIG``) or from ``TF_CONFIG``; None where neither names one."""
    if workers is None and index is None:
        if not os.environ.get("TF_CONFIG"):
            return None
        try:
            spec = json.loads(os.environ["TF_CONFIG"])
            hosts, index = list(spec["cluster"]["worker"]), int(spec["task"]["index"])
        except (ValueError, KeyError, TypeError):
            raise InputError(
                'TF_CONFIG must be {"cluster": {"worker": [...]}, "task": {"index": i}}'
            ) from None
    else:
        if workers is None or index is None:
            raise InputError("--workers and --worker-index go together")
        hosts = [h.strip() for h in workers.split(",") if h.strip()]
    if len(hosts) < 2 or not all(h.rpartition(":")[2].isdigit() for h in hosts):
        raise InputError(f"a cluster is two or more workers as host:port, got {hosts}")
    if not 0 <= index < len(hosts):
        raise InputError(f"--worker-index must be in 0..{len(hosts) - 1}, got {index}")
    spec = {"cluster": {"worker": hosts}, "task": {"type": "worker", "index": index}}
    os.environ["TF_CONFIG"] = json.dumps(spec)
    return spec


def shard(x: np.ndarray, y: np.ndarray, workers: int, index: int, batch: int):
    """Worker ``index``'s maps: whole batches of the set only, every ``workers``-th map of them."""
    keep = len(x) - len(x) % batch
    return x[index:keep:workers], y[index:keep:workers]


def train_cluster(
    data_path, out_dir, epochs: int, seed: int = 0, init=None, config: PaperConfig = PAPER
) -> dict:
    """Train one run on the cluster of ``TF_CONFIG`` (or, without one, in this process alone: the
    same loop, the reference the cluster's loss is held to), from random weights or those of the
    model ``init`` (``repro.nn.train.start_from``: a 2D model inflated for a 3D run). Returns the
    run's record."""
    import keras
    import tensorflow as tf

    from repro.data.dataset import load
    from repro.nn.model import build_model, compile_model
    from repro.nn.resumable import atomic_save_model
    from repro.nn.train import arrays, set_seed, start_from

    spec = json.loads(os.environ.get("TF_CONFIG") or "null")
    workers = len(spec["cluster"]["worker"]) if spec else 1
    index = spec["task"]["index"] if spec else 0
    if config.batch_size % workers:
        raise InputError(f"the batch of {config.batch_size} does not split over {workers} workers")
    strategy = tf.distribute.MultiWorkerMirroredStrategy() if spec else tf.distribute.get_strategy()
    dataset = load(data_path)
    dims = dataset.maps.ndim - 1
    network = "fcn3d" if dims == 3 else "fcn"
    (x, y), (x_val, y_val) = arrays(dataset.split("train")), arrays(dataset.split("validation"))
    x, y = shard(x, y, workers, index, config.batch_size)
    local = config.batch_size // workers
    set_seed(seed)  # every worker builds the same initial weights
    with strategy.scope():
        model = compile_model(build_model(config, network=network), config)
        started = {"run": 0}
        if init is not None:
            start_from(model, Path(init), started)
        optimizer = model.optimizer
        optimizer.build(model.trainable_variables)

    @tf.function
    def step(inputs, targets):
        def replica(inputs, targets):
            with tf.GradientTape() as tape:
                output = model(inputs, training=True)
                error = tf.square(targets - tf.cast(output, targets.dtype))
                per_map = tf.reduce_mean(error, axis=list(range(1, dims + 2)))
                loss = tf.nn.compute_average_loss(per_map, global_batch_size=config.batch_size)
            weights = model.trainable_variables
            optimizer.apply_gradients(zip(tape.gradient(loss, weights), weights))
            return loss

        losses = strategy.run(replica, args=(inputs, targets))
        return strategy.reduce(tf.distribute.ReduceOp.SUM, losses, axis=None)

    out_dir = Path(out_dir)
    history, best, wait = [], -1.0, 0
    for epoch in range(1, epochs + 1):
        clock, order = time.perf_counter(), np.random.default_rng([seed, epoch]).permutation(len(x) // local)
        losses = [float(step(x[b * local : (b + 1) * local], y[b * local : (b + 1) * local])) for b in order]
        predicted = np.concatenate(  # eager calls: Keras's predict, like fit, refuses this strategy
            [
                np.asarray(model(x_val[i : i + config.batch_size], training=False))
                for i in range(0, len(x_val), config.batch_size)
            ]
        )
        accuracy = float(np.mean((predicted > config.accuracy_threshold) == (y_val > 0.5)))
        history.append(
            {
                "epoch": epoch,
                "loss": float(np.mean(losses)),
                "val_loss": float(np.mean((predicted - y_val) ** 2)),
                "val_accuracy": accuracy,
                "seconds": time.perf_counter() - clock,
            }
        )
        wait = 0 if accuracy > best else wait + 1
        if accuracy > best and index == 0:
            out_dir.mkdir(parents=True, exist_ok=True)
            atomic_save_model(model, out_dir / "best.keras")
        best = max(best, accuracy)
        record = {"workers": workers, "history": history, "best_val_accuracy": best, "network": network}
        record["init"] = started.get("init")
        if index == 0:  # the chief alone writes
            atomic_write_json(out_dir / "cluster.json", record)
        print(f"epoch {epoch}: loss {history[-1]['loss']:.5f}, val accuracy {accuracy:.5f}", flush=True)
        if wait >= config.patience:
            break
    keras.backend.clear_session()
    return record
