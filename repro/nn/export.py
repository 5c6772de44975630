"""Export to TFLite for LiteRT (deployment of the section 2.3 network).

For ``fcn_{n}.keras`` it writes ``fcn_{n}_float32.tflite``, ``fcn_{n}_float16.tflite`` and
``fcn_{n}_int8.tflite`` (post-training quantization: int8 input, output and 19 of the 20 blocks;
the last block and the output head stay float, see ``float_head``), each
with a fixed input ``[1, n, n, 3]``, plus ``fcn_{n}_float32_resizable.tflite`` whose spatial size
is resized at run time. Each file gets a JSON sidecar. Only TFLite builtin ops are allowed: a
Select-TF (Flex) op fails the export, because standalone LiteRT cannot run it.
"""

from __future__ import annotations

import hashlib
import json
import re
import tempfile
from pathlib import Path

import numpy as np
import tensorflow as tf
from ai_edge_litert.interpreter import Interpreter

from repro.config import OURS, PAPER, VARIANTS
from repro.core.grid import encode, encode_batch, random_map, sample_pair
from repro.data.dataset import load
from repro.files import InputError, atomic_write_bytes, atomic_write_json
from repro.nn.model import load_model

CHANNELS = ["obstacles", "start", "goal"]


def model_size(model_path: Path, size: int | None = None) -> int:
    """n from ``--size``, else the training record beside the model, else a ``fcn_{n}`` name."""
    if size:
        return int(size)
    summary = model_path.parent / "summary.json"
    if summary.is_file():
        record = json.loads(summary.read_text())
        if record.get("model") == model_path.name and record.get("size"):
            return int(record["size"])
    match = re.match(r"fcn_(\d+)", model_path.name)
    if match:
        return int(match.group(1))
    raise InputError(f"cannot tell the map size of {model_path.name}: pass --size N")


def calibration_inputs(size: int, count: int, data_path=None, seed: int = 0) -> np.ndarray:
    """Real encoded maps for int8 calibration: from a dataset's train split, else the generator."""
    if data_path:
        data = load(data_path).split("train")
        if data.maps.shape[1] != size:
            raise InputError(
                f"calibration data holds {data.maps.shape[1]}x{data.maps.shape[1]} maps, model is {size}"
            )
        return encode_batch(data.maps[:count], data.starts[:count], data.goals[:count])
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        grid = random_map(size, rng)
        pair = sample_pair(grid, rng, PAPER.min_start_goal_distance)
        if pair:
            out.append(encode(grid, [pair[0]], pair[1]))
    return np.stack(out)


def float_head(float_content: bytes) -> list[str]:
    """Output tensor names of the ops int8 keeps float: the last conv block and the output head.

    The head's sigmoid works in its saturated tail (path cells sit near logit -3, free cells far
    below) and the batch norm after it multiplies by about 20, so int8 ruins it twice: the logits
    span hundreds, too wide for 256 levels, and an int8 sigmoid has a fixed step of 1/256. The
    last block's activations have the heaviest tail (a few calibration maps reach ten times the
    usual peak), so its int8 scale is too coarse for the rest. Measured on the shipped fcn_15,
    full int8 found 63% of the paths; with the head in float, still 63% when calibrated on its
    training maps; with the last block too, 100%, at a fraction of float32's latency.
    """
    interpreter = Interpreter(model_content=float_content)
    names = {t["index"]: t["name"] for t in interpreter.get_tensor_details()}
    ops = [op for op in interpreter._get_ops_details() if op["op_name"] != "DELEGATE"]
    last_block = max(i for i, op in enumerate(ops) if op["op_name"] == "CONV_2D")
    return [names[op["outputs"][0]] for op in ops[last_block:]]


# The head's own op types, kept float by type too: the quantizer renames some fused tensors, so
# names alone can miss them. Neither type occurs in the 20 blocks.
HEAD_OPS = ["TRANSPOSE_CONV", "LOGISTIC"]


def _convert(saved_model: str, variant: str, calibration: np.ndarray | None, head=()) -> bytes:
    converter = tf.lite.TFLiteConverter.from_saved_model(saved_model)
    # Builtins only (the default): an op outside them makes convert() fail rather than emit Flex.
    converter.target_spec.supported_ops = [tf.lite.OpsSet.TFLITE_BUILTINS]
    if variant == "float16":
        converter.optimizations = [tf.lite.Optimize.DEFAULT]
        converter.target_spec.supported_types = [tf.float16]
    elif variant == "int8":
        # int8 input, output and body; the nodes named in ``head`` stay float (see float_head).
        converter.optimizations = [tf.lite.Optimize.DEFAULT]
        converter.representative_dataset = lambda: ([x[None]] for x in calibration)
        options = tf.lite.experimental.QuantizationDebugOptions(
            denylisted_ops=HEAD_OPS, denylisted_nodes=list(head), fully_quantize=True
        )
        debugger = tf.lite.experimental.QuantizationDebugger(
            converter=converter,
            debug_dataset=lambda: ([x[None]] for x in calibration[:8]),
            debug_options=options,
        )
        return debugger.get_nondebug_quantized_model()
    return converter.convert()


def check_builtin_ops(content: bytes, name: str) -> list[str]:
    """The op names of a TFLite model; raise if any is a Flex (Select-TF) or custom op."""
    interpreter = Interpreter(model_content=content)
    ops = sorted({op["op_name"] for op in interpreter._get_ops_details()})
    flex = [op for op in ops if op.startswith("Flex") or op == "CUSTOM"]
    if flex:
        raise RuntimeError(f"{name} needs ops standalone LiteRT cannot run: {flex}")
    return ops


def sidecar(content: bytes, name: str, size: int, variant: str, source: Path, resizable: bool, ops) -> dict:
    interpreter = Interpreter(model_content=content)
    tensors = {"input": interpreter.get_input_details()[0], "output": interpreter.get_output_details()[0]}
    record = {
        "file": name,
        "n": size,
        "variant": variant,
        "resizable": resizable,
        "channel_order": CHANNELS,
        "sha256": hashlib.sha256(content).hexdigest(),
        "source": source.name,
        "source_sha256": hashlib.sha256(source.read_bytes()).hexdigest(),
        "ops": ops,
    }
    for role, detail in tensors.items():
        scale, zero = detail["quantization"]
        record[role] = {
            "name": detail["name"],
            "dtype": np.dtype(detail["dtype"]).name,
            "shape": [int(v) for v in detail.get("shape_signature", detail["shape"])],
            "scale": float(scale),
            "zero_point": int(zero),
        }
    return record


def export_model(
    model_path, out_dir, *, size=None, data=None, calibration: int = OURS.calibration_maps
) -> list[Path]:
    """Write the TFLite variants of one ``.keras`` model and their sidecars; return the files."""
    model_path, out_dir = Path(model_path), Path(out_dir)
    if calibration < 1:
        raise InputError(f"--calibration must be at least 1 map, got {calibration}")
    if size is not None and size < 1:
        raise InputError(f"--size must be positive, got {size}")
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {out_dir} is a file; export writes a folder")
    n = model_size(model_path, size)
    model = load_model(model_path)
    stem = model_path.stem
    calibration_maps = calibration_inputs(n, calibration, data)
    written = []
    with tempfile.TemporaryDirectory() as tmp:
        for spatial, suffix in (((n, n), ""), ((None, None), "_resizable")):
            saved = str(Path(tmp) / f"saved{suffix}")
            signature = [tf.TensorSpec([1, *spatial, 3], tf.float32, name="maps")]
            model.export(saved, format="tf_saved_model", input_signature=signature, verbose=False)
            head = ()
            for variant in VARIANTS if not suffix else ("float32",):
                name = f"{stem}_{variant}{suffix}.tflite"
                content = _convert(saved, variant, calibration_maps, head)
                if variant == "float32":
                    head = float_head(content)
                ops = check_builtin_ops(content, name)
                atomic_write_bytes(out_dir / name, content)
                record = sidecar(content, name, n, variant, model_path, bool(suffix), ops)
                atomic_write_json((out_dir / name).with_suffix(".json"), record)
                written.append(out_dir / name)
    return written
