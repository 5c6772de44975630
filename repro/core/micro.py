"""The fully integer FCN under TensorFlow Lite for Microcontrollers (deployment of section 2.3).

The ``tflite-micro`` package runs the same interpreter and reference kernels a microcontroller
build links, on the host, so what it computes and how much memory it asks for carry over: the
model's bytes go to flash, and the tensor arena (activations and the interpreter's own records)
to RAM. numpy and tflite_micro only, like the rest of the device layer.

Its output equals LiteRT's built-in int8 kernels bit for bit. LiteRT's default XNNPACK delegate
rounds its requantization differently and may differ by a few int8 steps (``make parity``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from repro.core.predictor import Predictor
from repro.core.runtime import quantize, silenced
from repro.files import InputError

ALIGNMENT = 16  # TFLM aligns arena allocations to 16 bytes


def _interpreter(content: bytes, arena: int):
    from tflite_micro.python.tflite_micro import runtime

    return runtime.Interpreter.from_bytes(content, arena_size=arena)


def arena_bytes(content: bytes, upper: int = 64 << 20) -> int:
    """The smallest tensor arena (bytes, a multiple of 16) in which the model allocates."""

    def fits(size: int) -> bool:
        try:
            with silenced(1, 2):
                _interpreter(content, size)
            return True
        except RuntimeError as error:
            if "allocate" not in str(error):  # only a too-small arena means "does not fit"
                raise
            return False

    if not fits(upper):
        raise InputError(f"the model does not allocate in a {upper >> 20} MiB arena")
    low, high = 0, upper // ALIGNMENT  # in units of ALIGNMENT: low never fits, high always does
    while high - low > 1:
        middle = (low + high) // 2
        low, high = (low, middle) if fits(middle * ALIGNMENT) else (middle, high)
    return high * ALIGNMENT


class MicroPredictor(Predictor):
    """A fully integer ``.tflite`` FCN under the TFLM interpreter, as a ``Predictor`` (fixed size,
    one map a call), so ``repro.core.planner.Planner`` plans with it as with LiteRT."""

    backend = "tflite-micro"
    batches = False
    precision = "int8"

    def __init__(self, model_path):
        model_path = Path(model_path)
        if not model_path.is_file():
            raise InputError(f"model file {model_path} does not exist")
        self.path = model_path
        self.content = model_path.read_bytes()
        self.arena = arena_bytes(self.content)
        self.interpreter = _interpreter(self.content, self.arena)
        self.input = self.interpreter.get_input_details(0)
        self.output = self.interpreter.get_output_details(0)
        if self.input["dtype"] != np.int8 or self.output["dtype"] != np.int8:
            raise InputError(f"{model_path.name} is not a fully integer model (int8 input and output)")
        self.map_shape = tuple(int(v) for v in self.input["shape"][1:3])
        self.dims = len(self.input["shape"]) - 2

    def infer_raw(self, x: np.ndarray) -> np.ndarray:
        """One encoded map (n, m, 3) float32 to the int8 output map (n, m), not dequantized."""
        (scale,), (zero,) = (
            self.input["quantization_parameters"]["scales"],
            self.input["quantization_parameters"]["zero_points"],
        )
        self.interpreter.set_input(quantize(x, scale, zero)[None], 0)
        self.interpreter.invoke()
        return self.interpreter.get_output(0)[0, ..., 0]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """(B, n, m, 3) to dequantized (B, n, m): the ``Predictor`` convention."""
        params = self.output["quantization_parameters"]
        scale, zero = float(params["scales"][0]), int(params["zero_points"][0])
        return np.stack([(self.infer_raw(s).astype(np.float32) - zero) * scale for s in x])
