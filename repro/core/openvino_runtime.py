"""The network of section 2.3 on Intel's OpenVINO runtime (not in the paper): an optional x86 runtime.

OpenVINO reads the shipped ``.tflite`` files as they are (fixed-size, resizable and int8), so a
user's float32 file runs there with nothing converted or retrained. ``OpenVINOPredictor`` is
model I/O only, like ``repro.core.runtime.LiteRTPredictor``: it takes the file's facts (map
shape, batching, the int8 file's input and output quantization) from LiteRT, the base install,
and runs the arithmetic in OpenVINO at a stated precision: ``f32``, or ``bf16`` where the CPU
has bfloat16 units (AMX or AVX-512 BF16; elsewhere OpenVINO would emulate it, slower than f32,
so it is refused). The int8 file runs as it is. ``openvino`` is an extra
(``pip install "repro[openvino]"``); this module imports it only when a predictor is opened.
"""

from __future__ import annotations

import threading

import numpy as np

from repro.config import OPENVINO_PRECISIONS, OURS
from repro.core.cpu import read_cpu
from repro.core.predictor import Predictor, fixed_shape_error
from repro.core.runtime import LiteRTPredictor, quantize
from repro.files import InputError, OptionError


def _openvino():
    try:
        import openvino
    except ImportError:
        raise InputError(
            'the OpenVINO runtime is not installed: pip install "repro[openvino]" (or --runtime litert)'
        ) from None
    return openvino


def installed() -> bool:
    """Whether the ``openvino`` package can be imported here."""
    try:
        _openvino()
    except InputError:
        return False
    return True


def cpu_has_bf16() -> bool:
    """Whether this CPU has bfloat16 units (``repro.core.cpu``: AMX or AVX-512 BF16 in its flags)."""
    return read_cpu().bfloat16_units


def measurable_precisions() -> list[str]:
    """The precisions this machine runs natively: none without OpenVINO; f32 and the int8 file
    everywhere; bf16 only on a CPU with bfloat16 units."""
    if not installed():
        return []
    return ["f32", *(["bf16"] if cpu_has_bf16() else []), "int8"]


def choose_precision(precision: str, int8_file: bool) -> str:
    """``f32``, ``bf16`` or ``int8`` (the int8 file as it is, whatever was asked) for a requested
    precision; ``int8`` may be asked of an int8 file only."""
    if precision not in (*OPENVINO_PRECISIONS, "int8"):
        raise OptionError("precision", f"must be one of {', '.join(OPENVINO_PRECISIONS)}, got {precision!r}")
    if int8_file:
        return "int8"
    if precision == "int8":
        raise InputError("int8 is the int8 file's own arithmetic: open an fcn_*_int8.tflite file for it")
    if precision == "auto":  # bf16 only while make parity's rows keep it a default (repro.config)
        return "bf16" if cpu_has_bf16() and OURS.openvino_bf16_default else "f32"
    if precision == "bf16" and not cpu_has_bf16():
        raise InputError(
            "--precision bf16 needs a CPU with bfloat16 units (AMX or AVX-512 BF16); this one has "
            "none, and emulated bf16 is slower than f32: use --precision f32"
        )
    return precision


class OpenVINOPredictor(Predictor):
    """A ``.tflite`` FCN on OpenVINO's CPU plug-in, compiled once per map shape: a file that
    takes batches gets a dynamic batch dimension, so the windows' batches of any length share
    one compilation (each new length used to cost a compile of 0.1-0.2 s, on every plan's first
    batch of that length; issue 64)."""

    backend = "openvino"

    def __init__(self, model_path, num_threads: int = 1, precision: str = "auto"):
        facts = LiteRTPredictor(model_path)  # the file's shape, batching and quantization
        self.path, self.map_shape, self.batches = facts.path, facts.map_shape, facts.batches
        self.dims = facts.dims
        self.input, self.output = facts.input, facts.output
        self.precision = choose_precision(precision, self.input["dtype"] != np.float32)
        openvino = _openvino()
        self.core = openvino.Core()
        try:
            self.model = self.core.read_model(str(self.path))
        except RuntimeError as error:  # its TFLite frontend lacks an op (the 3D head: CONV_3D_TRANSPOSE)
            reason = (str(error).strip().splitlines() or [type(error).__name__])[-1].rstrip(".")
            raise InputError(
                f"OpenVINO cannot read {self.path.name}: {reason}; use --runtime litert"
            ) from None
        self.config = {
            "INFERENCE_NUM_THREADS": int(num_threads),
            "PERFORMANCE_HINT": "LATENCY",  # one map a call, as a robot calls it
            # Stated, never left to the default: the default has given bf16 in one run, f32 in another.
            "INFERENCE_PRECISION_HINT": "f32" if self.precision == "int8" else self.precision,
        }
        self._compiled: dict[tuple, object] = {}
        self._lock = threading.Lock()

    def _request(self, shape: tuple[int, ...]):
        key = (-1, *shape[1:]) if self.batches else shape  # -1: any batch length
        if key not in self._compiled:
            if not self.resizable and tuple(shape[1:3]) != self.map_shape:
                raise fixed_shape_error(self, shape[1:3])
            model = self.model
            if self.resizable or self.batches:
                model = self.model.clone()
                model.reshape({model.inputs[0]: list(key)})
            compiled = self.core.compile_model(model, "CPU", self.config)
            self._compiled[key] = compiled.create_infer_request()
        return self._compiled[key]

    def _run(self, x: np.ndarray) -> np.ndarray:
        """Encoded maps (B, n, m, 3) float32 to output maps (B, n, m), dequantized; one inference.
        Threads sharing the predictor take turns: an infer request's output tensor is reused by
        the next inference, so each answer is copied out before the next one runs (issue 55)."""
        with self._lock:
            return self._infer(x)

    def _infer(self, x: np.ndarray) -> np.ndarray:
        request = self._request(tuple(x.shape))
        if self.precision == "int8":
            scale, zero = self.input["quantization"]
            x = quantize(x, scale, zero, self.input["dtype"])
        y = request.infer([np.ascontiguousarray(x)])[0][..., 0]
        if self.precision == "int8":
            scale, zero = self.output["quantization"]
            y = (y.astype(np.float32) - zero) * scale
        return np.array(y, dtype=np.float32)  # a copy: the request's tensor is overwritten next time

    def __call__(self, x: np.ndarray, chunk: int = 64) -> np.ndarray:
        """(B, n, m, 3) to (B, n, m): a resizable batch ``chunk`` maps a call, else one map."""
        x = np.asarray(x, dtype=np.float32)
        if not len(x):
            return np.zeros(x.shape[:3], np.float32)
        step = chunk if self.batches else 1
        return np.concatenate([self._run(x[i : i + step]) for i in range(0, len(x), step)])
