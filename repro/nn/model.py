"""The fully convolutional network of section 2.3 (Kulvicius et al., arXiv 2004.00568, Fig. 1).

20 x [Conv2D 64 3x3 stride 1 'same', ReLU, BatchNormalization], then Conv2DTranspose 1 3x3
'same' with sigmoid, BatchNormalization and Dropout(0.1). No layer fixes the spatial size, so
one set of weights runs on any n x m map. The orthogonal kernel initializer is the authors'
release; the paper is silent on it.

``precision="mixed_bfloat16"`` (not in the paper: our choice, for training on CPUs with bfloat16
matrix units) computes the 20 hidden blocks in bfloat16 over float32 weights; the output head
stays float32 so that the sigmoid map the walk reads keeps full resolution. The weights are the
same variables either way, so a model trained that way loads into the float32 network.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import keras

from repro.config import PAPER, PRECISIONS, PaperConfig
from repro.files import InputError


def build_model(config: PaperConfig = PAPER, precision: str = "float32") -> keras.Model:
    """The paper's FCN as a Functional model: input (None, None, 3), output (None, None, 1)."""
    if precision not in PRECISIONS:
        raise InputError(f"precision must be one of {', '.join(PRECISIONS)}, not {precision!r}")
    inputs = keras.Input(shape=(None, None, 3), name="maps")
    x = inputs
    for index in range(1, config.conv_layers + 1):
        x = keras.layers.Conv2D(
            config.filters,
            config.kernel_size,
            strides=1,
            padding="same",
            activation="relu",
            kernel_initializer=config.kernel_initializer,
            name=f"conv_{index}",
            dtype=precision,
        )(x)
        x = keras.layers.BatchNormalization(name=f"batch_norm_{index}", dtype=precision)(x)
    x = keras.layers.Conv2DTranspose(
        1,
        config.kernel_size,
        padding="same",
        activation="sigmoid",
        kernel_initializer=config.kernel_initializer,
        name="deconv",
        dtype="float32",
    )(x)
    x = keras.layers.BatchNormalization(name="batch_norm_out")(x)
    outputs = keras.layers.Dropout(config.dropout, name="dropout")(x)
    return keras.Model(inputs, outputs, name="fcn")


def compile_model(model: keras.Model, config: PaperConfig = PAPER) -> keras.Model:
    """MSE loss, Adam with Keras defaults, per-cell binary accuracy at 0.5 (section 2.3)."""
    model.compile(
        optimizer=keras.optimizers.Adam(),
        loss="mse",
        metrics=[keras.metrics.BinaryAccuracy(name="accuracy", threshold=config.accuracy_threshold)],
    )
    return model


def load_model(path) -> keras.Model:
    """Load a saved FCN without compiling it (inference only); a broken file is an InputError."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"model file {path} does not exist")
    if path.suffix != ".keras":
        raise InputError(f"model file {path} must be a .keras file")
    if not zipfile.is_zipfile(path):  # Keras would call a truncated archive "File not found"
        raise InputError(f"{path} is not a Keras model: not a complete .keras archive (truncated?)")
    try:
        model = keras.saving.load_model(path, compile=False)
    except (ValueError, TypeError, KeyError, OSError, zipfile.BadZipFile) as error:  # a broken archive
        raise InputError(f"{path} is not a Keras model: {str(error).splitlines()[0][:120]}") from None
    shape = model.input_shape
    if not isinstance(shape, tuple) or len(shape) != 4 or shape[-1] != 3:
        raise InputError(f"{path}: input {shape} does not take (n, m, 3) maps")
    output = model.output_shape
    if not isinstance(output, tuple) or len(output) != 4 or output[-1] != 1:
        raise InputError(f"{path}: output {output} is not one (n, m, 1) map")
    return model


def strip_optimizer(model: keras.Model, config: PaperConfig = PAPER) -> keras.Model:
    """A fresh uncompiled copy with the same weights: saves without optimizer state."""
    clean = build_model(config)
    clean.set_weights(model.get_weights())
    return clean
