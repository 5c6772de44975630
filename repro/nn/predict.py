"""Keras inference as a ``repro.core.predictor.Predictor``, the one convention every runtime follows.

Encoded maps (B, n, m, 3) to output maps (B, n, m). The model is called through a traced
``tf.function``, not ``model.predict``: on one map that is several times faster (``make bench``
prints both), because ``predict`` builds a dataset and a loop for every call. Large batches go in
chunks, so memory stays bounded.
"""

from __future__ import annotations

from pathlib import Path

import keras
import numpy as np
import tensorflow as tf

from repro.core.predictor import Predictor


class KerasPredictor(Predictor):
    """``model(x, training=False)`` (dropout and batch norm in inference) on maps of any shape."""

    backend = "keras"
    precision = "f32"

    def __init__(self, model: keras.Model, path=None, batch_size: int = 256):
        self.model, self.batch_size = model, batch_size
        self.path = Path(path) if path is not None else None

        rank = len(model.input_shape)  # 4: 2D maps, 5: 3D maps (issue 56)
        self.dims = rank - 2

        @tf.function(
            input_signature=[tf.TensorSpec([None] * (rank - 1) + [3], tf.float32)], reduce_retracing=True
        )
        def call(x):
            return model(x, training=False)

        self._call = call

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float32)
        step = self.batch_size
        parts = [self._call(x[i : i + step]).numpy()[..., 0] for i in range(0, len(x), step)]
        return np.concatenate(parts) if parts else np.zeros(x.shape[:-1], np.float32)


def keras_predictor(model: keras.Model, batch_size: int = 256) -> KerasPredictor:
    """An in-memory model as a predictor."""
    return KerasPredictor(model, batch_size=batch_size)
