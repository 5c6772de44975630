"""Keras inference in the project's one predictor convention (``repro.core.reconstruct.Predictor``).

Encoded maps (B, n, m, 3) to output maps (B, n, m). The model is called through a traced
``tf.function``, not ``model.predict``: on one map that is several times faster (``make bench``
prints both), because ``predict`` builds a dataset and a loop for every call. Large batches go in
chunks, so memory stays bounded.
"""

from __future__ import annotations

import keras
import numpy as np
import tensorflow as tf

from repro.core.reconstruct import Predictor


def keras_predictor(model: keras.Model, batch_size: int = 256) -> Predictor:
    """A batch predictor around ``model(x, training=False)`` (dropout and batch norm in inference)."""

    @tf.function(input_signature=[tf.TensorSpec([None, None, None, 3], tf.float32)], reduce_retracing=True)
    def call(x):
        return model(x, training=False)

    def predict(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float32)
        parts = [call(x[i : i + batch_size]).numpy()[..., 0] for i in range(0, len(x), batch_size)]
        return np.concatenate(parts) if parts else np.zeros(x.shape[:3], np.float32)

    return predict
