"""The fully convolutional network of section 2.3 (Kulvicius et al., arXiv 2004.00568, Fig. 1).

20 x [Conv2D 64 3x3 stride 1 'same', ReLU, BatchNormalization], then Conv2DTranspose 1 3x3
'same' with sigmoid, BatchNormalization and Dropout(0.1). No layer fixes the spatial size, so
one set of weights runs on any n x m map. The orthogonal kernel initializer is the authors'
release; the paper is silent on it.

``precision="mixed_bfloat16"`` (not in the paper: our choice, for training on CPUs with bfloat16
matrix units) computes the 20 hidden blocks in bfloat16 over float32 weights; the output head
stays float32 so that the sigmoid map the walk reads keeps full resolution. The weights are the
same variables either way, so a model trained that way loads into the float32 network.

3D (section 4 says the method extends; the journal version and the authors' release do it):
``network="fcn3d"`` is the same network with 3x3x3 kernels, as the text describes it (the one
shipped); ``"fcn3d_release"`` widens the first four layers to 1024, 512, 256 and 128 filters as
the release's ``train_path_planning_conv_3d.py`` does (about ten times the cost).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import keras

from repro.config import NETWORKS_3D, PAPER, PRECISIONS, PaperConfig
from repro.files import InputError

NETWORKS = ("fcn", *NETWORKS_3D)  # the paper's 2D network, then the two 3D configurations


def dims_of(network: str) -> int:
    return 3 if network in NETWORKS_3D else 2


def layer_filters(network: str, config: PaperConfig = PAPER) -> list[int]:
    """Filters of each of the hidden layers: all ``config.filters`` but the release's 3D widths."""
    filters = [config.filters] * config.conv_layers
    if network == "fcn3d_release":
        first = config.release_3d_first_filters
        filters[: len(first)] = first
    return filters


def build_model(config: PaperConfig = PAPER, precision: str = "float32", network: str = "fcn") -> keras.Model:
    """The paper's FCN as a Functional model: input (None, None, 3), output (None, None, 1);
    a 3D ``network``: input (None, None, None, 3), output (None, None, None, 1)."""
    if precision not in PRECISIONS:
        raise InputError(f"precision must be one of {', '.join(PRECISIONS)}, not {precision!r}")
    if network not in NETWORKS:
        raise InputError(f"network must be one of {', '.join(NETWORKS)}, not {network!r}")
    dims = dims_of(network)
    conv, head = (
        (keras.layers.Conv3D, keras.layers.Conv3DTranspose)
        if dims == 3
        else (
            keras.layers.Conv2D,
            keras.layers.Conv2DTranspose,
        )
    )
    inputs = keras.Input(shape=(None,) * dims + (3,), name="maps")
    x = inputs
    for index, filters in enumerate(layer_filters(network, config), start=1):
        x = conv(
            filters,
            config.kernel_size,
            strides=1,
            padding="same",
            activation="relu",
            kernel_initializer=config.kernel_initializer,
            name=f"conv_{index}",
            dtype=precision,
        )(x)
        x = keras.layers.BatchNormalization(name=f"batch_norm_{index}", dtype=precision)(x)
    x = head(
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
    return keras.Model(inputs, outputs, name=network)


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
    if not isinstance(shape, tuple) or len(shape) not in (4, 5) or shape[-1] != 3:
        raise InputError(f"{path}: input {shape} does not take (n, m, 3) maps (nor 3D (n, n, n, 3) ones)")
    output = model.output_shape
    if not isinstance(output, tuple) or len(output) != len(shape) or output[-1] != 1:
        raise InputError(f"{path}: output {output} is not one (n, m, 1) map (nor a 3D (n, n, n, 1) one)")
    return model


def network_of(model: keras.Model) -> str:
    """Which of ``NETWORKS`` a built or loaded model is (by its name; older files say "fcn")."""
    return model.name if model.name in NETWORKS else "fcn"


def strip_optimizer(model: keras.Model, config: PaperConfig = PAPER) -> keras.Model:
    """A fresh uncompiled copy with the same weights: saves without optimizer state."""
    clean = build_model(config, network=network_of(model))
    clean.set_weights(model.get_weights())
    return clean
