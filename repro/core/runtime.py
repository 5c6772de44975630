"""The embedded planner: a TFLite model run by the standalone LiteRT runtime, numpy beside it.

It imports only numpy and ``ai_edge_litert`` (plus this package's numpy-only grid and
reconstruction), never TensorFlow or Keras, so it runs where TensorFlow cannot be installed.
Encoding (section 2.2), invocation, dequantization, reconstruction (section 2.4), validation.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import numpy as np
from ai_edge_litert.interpreter import Interpreter

from repro.config import OURS
from repro.core.grid import check_grid, check_point, encode
from repro.core.reconstruct import reconstruct_paths
from repro.core.windows import choose_mode, plan_windows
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


class LiteRTPlanner:
    """Plan one path or several with a ``.tflite`` FCN."""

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
        if len(self.input["shape"]) != 4 or self.input["shape"][-1] != 3:
            raise InputError(f"{model_path}: input {list(self.input['shape'])} is not [1, n, m, 3]")
        if len(self.output["shape"]) != 4 or self.output["shape"][-1] != 1:
            raise InputError(f"{model_path}: output {list(self.output['shape'])} is not one [1, n, m, 1] map")
        signature = np.asarray(self.input.get("shape_signature", self.input["shape"]))
        self.resizable = bool((signature[1:3] < 0).any())
        self.batches = bool(signature[0] < 0)  # a resizable batch: predict_batch runs maps together
        self._shape = None
        self.passes = 0  # network passes of the last plan()

    @property
    def window(self) -> int:
        """The window side of ``--mode windows``: ``OURS.window``, or the side a fixed-size file takes."""
        return OURS.window if self.resizable else min(self.map_shape)

    @property
    def map_shape(self) -> tuple[int, int]:
        return tuple(int(v) for v in self.input["shape"][1:3])

    def _prepare(self, shape: tuple[int, int], batch: int = 1) -> None:
        if self._shape == (batch, *shape):
            return
        if shape != self.map_shape and not self.resizable:
            raise InputError(
                f"{self.path.name} takes {self.map_shape[0]}x{self.map_shape[1]} maps, got {shape}"
            )
        if self._shape is not None or (batch, *shape) != (1, *self.map_shape):
            self.interpreter.resize_tensor_input(self.input["index"], [batch, *shape, 3])
        with silenced(2):
            self.interpreter.allocate_tensors()
        self.input = self.interpreter.get_input_details()[0]
        self.output = self.interpreter.get_output_details()[0]
        self._shape = (batch, *shape)

    def _run(self, x: np.ndarray) -> np.ndarray:
        """Encoded maps (B, n, m, 3) float32 to output maps (B, n, m), dequantized; one invoke."""
        self._prepare(tuple(x.shape[1:3]), len(x))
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

    def predict_batch(self, x: np.ndarray, chunk: int = 64) -> np.ndarray:
        """(B, n, m, 3) to (B, n, m): the ``Predictor`` convention. A model with a resizable
        batch runs ``chunk`` maps per invocation, any other one map at a time."""
        if not len(x):
            return np.zeros(x.shape[:3], np.float32)
        step = chunk if self.batches else 1
        return np.concatenate([self._run(x[i : i + step]) for i in range(0, len(x), step)])

    def plan(
        self,
        grid,
        starts,
        goal,
        *,
        cleanup: bool = False,
        repredict: int = 0,
        mode: str = "auto",
        movement="paper",
    ):
        """Paths from each start to ``goal`` (None where not found) and the output map.

        ``mode`` as in ``repro.plan.plan``: ``"single"`` is section 2.4's one pass,
        ``"windows"`` plans through windows of the side this file takes (a fixed-size file)
        or ``OURS.window``, and ``"auto"`` picks windows where the map's larger side passes it.
        ``movement``: the corner rule (``repro.core.grid.Movement``). ``self.passes`` holds the
        network passes of the last call.
        """
        grid = check_grid(grid)
        starts = [check_point(grid, s, "start") for s in starts]
        goal = check_point(grid, goal, "goal")
        if choose_mode(mode, grid.shape, self.window) == "windows":
            if repredict:
                raise InputError("re-prediction works on the single pass, not with windows")
            planned = plan_windows(
                grid, starts, goal, self.predict_batch, window=self.window, cleanup=cleanup, movement=movement
            )
            self.passes = planned.passes
            return planned.paths, planned.output
        prediction = self.infer(encode(grid, starts, goal))
        paths = reconstruct_paths(
            prediction,
            grid,
            starts,
            goal,
            cleanup=cleanup,
            repredict=repredict,
            predictor=self.predict_batch,
            movement=movement,
        )
        self.passes = 1
        return paths, prediction
