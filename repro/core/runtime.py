"""The network of section 2.3 on a device: a TFLite file run by the standalone LiteRT runtime.

It imports only numpy and ``ai_edge_litert``, never TensorFlow or Keras, so it runs where
TensorFlow cannot be installed. ``LiteRTPredictor`` is model I/O only (quantization of the input,
invocation, dequantization of the output); planning with it is ``repro.core.planner.Planner``'s.
"""

from __future__ import annotations

import contextlib
import os
import threading
from pathlib import Path

import numpy as np
from ai_edge_litert.interpreter import Interpreter

from repro.core.predictor import Predictor, fixed_shape_error
from repro.files import InputError


@contextlib.contextmanager
def silenced(*fds: int):
    """Send what native code writes to these file descriptors to /dev/null meanwhile.

    LiteRT prints "INFO: Created TensorFlow Lite XNNPACK delegate" on stderr at every first
    allocation, and TFLite Micro each failed allocation on stdout: noise around a one-line CLI.
    Errors still arrive as exceptions with their messages.
    """
    saved = [os.dup(fd) for fd in fds]
    with open(os.devnull, "wb") as null:
        try:
            for fd in fds:
                os.dup2(null.fileno(), fd)
            yield
        finally:
            for fd, copy in zip(fds, saved, strict=True):
                os.dup2(copy, fd)
                os.close(copy)


def quantize(x: np.ndarray, scale: float, zero: int, dtype=np.int8) -> np.ndarray:
    """Encoded maps in float to a quantized input tensor: round(x / scale) + zero, clipped."""
    info = np.iinfo(dtype)
    return np.clip(np.round(x / scale) + zero, info.min, info.max).astype(dtype)


class LiteRTPredictor(Predictor):
    """A ``.tflite`` FCN as a ``Predictor``: opened once, its shape and batching read from the file."""

    backend = "litert"

    def __init__(self, model_path, num_threads: int = 1):
        model_path = Path(model_path)
        if not model_path.is_file():
            raise InputError(f"model file {model_path} does not exist")
        try:
            self.interpreter = Interpreter(model_path=str(model_path), num_threads=num_threads)
        except (ValueError, RuntimeError) as error:
            raise InputError(f"{model_path} is not a TFLite model: {str(error).splitlines()[0]}") from None
        self.path = model_path
        self.input = self.interpreter.get_input_details()[0]
        self.output = self.interpreter.get_output_details()[0]
        rank = len(self.input["shape"])  # 4: a 2D map, 5: a 3D one (repro.core.grid)
        if rank not in (4, 5) or self.input["shape"][-1] != 3:
            shape = self.input["shape"].tolist()
            raise InputError(f"{model_path}: input {shape} is not [1, n, m, 3] or [1, n, n, n, 3]")
        if len(self.output["shape"]) != rank or self.output["shape"][-1] != 1:
            shape = self.output["shape"].tolist()
            raise InputError(f"{model_path}: output {shape} is not one [1, n, m, 1] map")
        self.dims = rank - 2
        signature = np.asarray(self.input.get("shape_signature", self.input["shape"]))
        fixed = tuple(int(v) for v in self.input["shape"][1:-1])
        self.map_shape = None if (signature[1:-1] < 0).any() else fixed
        self.batches = bool(signature[0] < 0)  # a resizable batch: __call__ runs maps together
        self.precision = "f32" if self.input["dtype"] == np.float32 else "int8"
        self._shape = None
        self._lock = threading.Lock()

    def _prepare(self, shape: tuple[int, ...], batch: int = 1) -> None:
        if self._shape == (batch, *shape):
            return
        if not self.resizable and shape != self.map_shape:
            raise fixed_shape_error(self, shape)
        if self._shape is not None or self.resizable or batch != 1:
            self.interpreter.resize_tensor_input(self.input["index"], [batch, *shape, 3])
        with silenced(2):
            self.interpreter.allocate_tensors()
        self.input = self.interpreter.get_input_details()[0]
        self.output = self.interpreter.get_output_details()[0]
        self._shape = (batch, *shape)

    def _run(self, x: np.ndarray) -> np.ndarray:
        """Encoded maps (B, n, m, 3) float32 to output maps (B, n, m), dequantized; one invoke
        (3D: (B, n, n, n, 3) to (B, n, n, n)). One thread at a time: an interpreter holds one
        input and one output, so threads sharing a predictor take turns (issue 55)."""
        with self._lock:
            return self._invoke(x)

    def _invoke(self, x: np.ndarray) -> np.ndarray:
        self._prepare(tuple(x.shape[1:-1]), len(x))
        scale, zero = self.input["quantization"]
        if self.input["dtype"] != np.float32:
            x = quantize(x, scale, zero, self.input["dtype"])
        self.interpreter.set_tensor(self.input["index"], x.astype(self.input["dtype"]))
        self.interpreter.invoke()
        y = self.interpreter.get_tensor(self.output["index"])[..., 0]
        scale, zero = self.output["quantization"]
        if self.output["dtype"] != np.float32:
            y = (y.astype(np.float32) - zero) * scale
        return y.astype(np.float32)

    def infer(self, x: np.ndarray) -> np.ndarray:
        """One encoded map (n, m, 3) float32 to the output map (n, m), dequantized."""
        return self._run(x[None])[0]

    def __call__(self, x: np.ndarray, chunk: int = 64) -> np.ndarray:
        """(B, n, m, 3) to (B, n, m): the ``Predictor`` convention. A model with a resizable
        batch runs ``chunk`` maps per invocation, any other one map at a time."""
        if not len(x):
            return np.zeros(x.shape[:-1], np.float32)
        step = chunk if self.batches else 1
        return np.concatenate([self._run(x[i : i + step]) for i in range(0, len(x), step)])
