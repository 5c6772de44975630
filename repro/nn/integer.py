"""An integer-ready copy of the section 2.3 network: exact rewrites that let int8 run it whole.

The paper's head is Conv2DTranspose, sigmoid, batch norm: y = a * sigmoid(z) + b. Quantized, it
fails twice: the logits z span tens of units, and an int8 sigmoid has a fixed step of 1/256 in
its saturated tail, where the path cells sit. The walk of section 2.4 does not need y itself:
it compares neighbours (their order) and a cell against the walk's zero (visited cells are set
to 0, and a step needs a value above it). With a > 0, y is increasing in z, so the same walk
runs on any increasing function of z that keeps y's ties and y's zero. ``integer_ready`` ends
the network at such a function instead, a clipped, scaled logit:

    out = relu6(k * (z - low)) [+ one step]       k = 6 / (high - low)

- ``high``: where float32 y stops changing (sigmoid rounds to 1), so cells above it tie as in y;
- ``low``: where y crosses 0, z0 = logit(-b / a), so cells at or below it are never stepped on;
  if b >= 0 every cell has y > 0, and ``low`` is where float32 y reaches its floor b instead
  (cells below tie there). Then a final shift keeps those floor cells above 0.

The transposed convolution takes k and the bias shift, and TFLite fuses the relu6 into it.

The 20 blocks are conv, ReLU, batch norm: s * relu(u) + t per channel. relu(|s| u) = |s| relu(u),
so |s| folds into the conv's kernel and bias, and the sign of s into the next layer's input
channels (their zero padding stays zero). What remains is one per-channel add of t * sign(s):
it cannot go into the next conv's bias, because the padded border would then see t where the
original sees 0. The rewrites are exact in real arithmetic and change float32 by rounding only;
``tests/test_integer.py`` checks that the walk takes the same steps on both.

One change is not exact, and only the int8 export makes it: ``caps`` clip each block's
activations per channel at a high quantile of the calibration maps' (``activation_caps``),
rescaled so that relu6 does the clipping. Without them fcn_15's int8 file found 64% of the paths
(its deep blocks' rare peaks set the int8 scale); with them, float32's share. ``make parity``
counts the paths that change.
"""

from __future__ import annotations

import keras
import numpy as np

from repro.files import InputError

# relu6's ceiling: the clipped logit is scaled into [0, 6] so that one fused op clips both ends.
CEILING = 6.0


@keras.saving.register_keras_serializable(package="repro")
class ChannelShift(keras.layers.Layer):
    """x + shift, one value per channel: what is left of a batch norm after its scale is folded."""

    def __init__(self, channels: int, **kwargs):
        super().__init__(**kwargs)
        self.channels = channels
        self.shift = self.add_weight(shape=(channels,), initializer="zeros", name="shift")

    def call(self, x):
        return x + self.shift

    def get_config(self):
        return {**super().get_config(), "channels": self.channels}


def batch_norm_affine(layer) -> tuple[np.ndarray, np.ndarray]:
    """(scale, offset) of an inference-mode batch norm: y = scale * x + offset, per channel."""
    gamma, beta, mean, variance = (w.astype(np.float64) for w in layer.get_weights())
    scale = gamma / np.sqrt(variance + layer.epsilon)
    return scale, beta - scale * mean


def head_window(a: float, b: float) -> dict:
    """The logit window [low, high] of ``out`` for the head y = a * sigmoid(z) + b (float32).

    ``floor_shift`` is True when every cell has y > 0 (b >= 0): ``out`` then gets one step added,
    so that cells at the floor stay above the walk's zero.
    """
    if not a > 0:
        raise InputError(f"the output batch norm's scale is {a:.3g}: the head is not increasing")
    if -b / a >= 1:
        raise InputError("the output batch norm puts every cell at or below 0: no path can be walked")
    z = np.arange(-80.0, 40.0, 1e-4).astype(np.float32)
    with np.errstate(over="ignore"):
        y = np.float32(a) * (np.float32(1) / (np.float32(1) + np.exp(-z))) + np.float32(b)
    high = float(z[np.argmax(y >= y.max())])
    if b < 0:
        ratio = -b / a
        return {"low": float(np.log(ratio / (1 - ratio))), "high": high, "floor_shift": False}
    return {"low": float(z[np.argmax(y > y.min())]), "high": high, "floor_shift": True}


def integer_ready(model: keras.Model, caps: list[np.ndarray] | None = None) -> tuple[keras.Model, dict]:
    """The folded copy of a ``build_model`` network (same walk, see above) and its head window.

    ``caps`` (one array per block, one value per channel; see ``activation_caps``) also clips
    each block's activations there and rescales every channel to [0, 6] (exact below the cap).
    """
    inputs = keras.Input(shape=(None, None, 3), name="maps")
    x, carry = inputs, np.ones(3)  # carry: what the next layer multiplies each input channel by
    blocks = sum(layer.name.startswith("conv_") for layer in model.layers)
    for index in range(1, blocks + 1):
        original = model.get_layer(f"conv_{index}")
        kernel, bias = original.get_weights()
        scale, offset = batch_norm_affine(model.get_layer(f"batch_norm_{index}"))
        gain = CEILING / caps[index - 1] if caps is not None else np.ones_like(scale)
        kernel = kernel * carry[None, None, :, None] * np.abs(scale) * gain
        conv = keras.layers.Conv2D(
            original.filters,
            original.kernel_size,
            padding="same",
            activation="relu6" if caps is not None else "relu",
            name=f"conv_{index}",
        )
        x = conv(x)
        conv.set_weights([kernel.astype(np.float32), (bias * np.abs(scale) * gain).astype(np.float32)])
        sign = np.where(scale < 0, -1.0, 1.0)
        shift = ChannelShift(original.filters, name=f"shift_{index}")
        x = shift(x)
        shift.set_weights([(sign * offset * gain).astype(np.float32)])
        carry = sign / gain
    head = model.get_layer("deconv")
    kernel, bias = head.get_weights()  # kernel: (h, w, out, in)
    a, b = (float(v[0]) for v in batch_norm_affine(model.get_layer("batch_norm_out")))
    window = head_window(a, b)
    k = CEILING / (window["high"] - window["low"])
    deconv = keras.layers.Conv2DTranspose(
        1, head.kernel_size, padding="same", activation="relu6", name="walk_score"
    )
    x = deconv(x)
    deconv.set_weights(
        [
            (kernel * carry[None, None, None, :] * k).astype(np.float32),
            ((bias - window["low"]) * k).astype(np.float32),
        ]
    )
    if window["floor_shift"]:
        floor = ChannelShift(1, name="floor_shift")
        x = floor(x)
        floor.set_weights([np.full(1, CEILING / 255, np.float32)])  # one int8 step of [0, 6]
    return keras.Model(inputs, x, name="fcn_integer_ready"), {**window, "scale": k}


def activation_caps(model: keras.Model, x: np.ndarray, quantile: float) -> list[np.ndarray]:
    """Per block and channel, the ``quantile`` of the folded network's activations on maps ``x``.

    The deep blocks' activations have a heavy tail: on a few maps a few cells reach ten times
    what the rest ever do, and int8's one scale per tensor, set by that peak, then leaves the
    usual values a handful of levels. Capped there, they keep their resolution.
    """
    folded, _ = integer_ready(model)
    layers = [layer for layer in folded.layers if layer.name.startswith("conv_")]
    probe = keras.Model(folded.input, [layer.output for layer in layers])
    caps = []
    for values in probe.predict(x, batch_size=64, verbose=0):
        flat = values.reshape(-1, values.shape[-1])
        cap = np.quantile(flat, quantile, axis=0).astype(np.float64)
        caps.append(np.where(cap > 1e-6, cap, 1.0))  # a dead channel: any positive cap is exact
    return caps
