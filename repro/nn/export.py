"""Export to TFLite for LiteRT (deployment of the section 2.3 network).

For ``fcn_{n}.keras`` it writes ``fcn_{n}_float32.tflite``, ``fcn_{n}_float16.tflite`` and
``fcn_{n}_int8.tflite``, each with a fixed input ``[1, n, n, 3]``, plus
``fcn_{n}_float32_resizable.tflite`` and ``fcn_{n}_int8_resizable.tflite`` whose batch and spatial
size are resized at run time (views in one batch). Each file gets a JSON sidecar. Only TFLite
builtin ops are allowed: a Select-TF (Flex) op fails the export, because standalone LiteRT cannot
run it.

int8 is fully integer (post-training quantization of ``repro.nn.integer.integer_ready``, with
each block's activations capped at the ``OURS.activation_quantile`` of the calibration maps':
every op on int8 tensors, checked by ``check_integer_only``), so NPU delegates and TensorFlow
Lite for Microcontrollers run it whole. Its output is the walk score of that module, not the paper's
output map: the walk takes the same steps on it. It calibrates on ``calibration`` encoded maps
from the train split of ``data`` (the model's training set when shipped), else generated maps.
"""

from __future__ import annotations

import hashlib
import json
import tempfile
from pathlib import Path

import numpy as np
import tensorflow as tf
from ai_edge_litert.interpreter import Interpreter

from repro.config import OURS, PAPER, RESIZABLE_VARIANTS, VARIANTS
from repro.core.grid import encode, encode_batch
from repro.data.dataset import load
from repro.data.grids import random_map, sample_pair
from repro.files import InputError, atomic_write_bytes, atomic_write_json, check_output_folder, sha256_file
from repro.nn.integer import activation_caps, integer_ready
from repro.nn.model import load_model
from repro.registry import planning_record, size_from_name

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
    size = size_from_name(model_path.name)
    if size:
        return size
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


def convert(saved_model: str, variant: str, calibration: np.ndarray | None) -> bytes:
    """One TFLite variant of a saved model (int8: of the integer-ready copy, calibrated)."""
    converter = tf.lite.TFLiteConverter.from_saved_model(saved_model)
    # Builtins only (the default): an op outside them makes convert() fail rather than emit Flex.
    converter.target_spec.supported_ops = [tf.lite.OpsSet.TFLITE_BUILTINS]
    if variant == "float16":
        converter.optimizations = [tf.lite.Optimize.DEFAULT]
        converter.target_spec.supported_types = [tf.float16]
    elif variant == "int8":
        # Fully integer: int8 input, output and every op; convert() fails on an op it cannot
        # quantize instead of leaving it float. The saved model is the integer-ready copy.
        converter.optimizations = [tf.lite.Optimize.DEFAULT]
        converter.representative_dataset = lambda: ([x[None]] for x in calibration)
        converter.target_spec.supported_ops = [tf.lite.OpsSet.TFLITE_BUILTINS_INT8]
        converter.inference_input_type = tf.int8
        converter.inference_output_type = tf.int8
    return converter.convert()


INTEGER_TYPES = ("int8", "int16", "int32")  # int32: biases and shape tensors


def check_integer_only(content: bytes, name: str) -> None:
    """Raise unless every op reads and writes integer tensors (no float op, no (de)quantize)."""
    interpreter = Interpreter(model_content=content)
    dtypes = {t["index"]: np.dtype(t["dtype"]).name for t in interpreter.get_tensor_details()}
    for op in interpreter._get_ops_details():
        tensors = [i for i in (*op["inputs"], *op["outputs"]) if i >= 0]
        floats = sorted({dtypes[i] for i in tensors} - set(INTEGER_TYPES))
        if floats or op["op_name"] in ("QUANTIZE", "DEQUANTIZE"):
            raise RuntimeError(
                f"{name} is not fully integer: {op['op_name']} on {floats or 'a (de)quantize'}"
            )


def check_builtin_ops(content: bytes, name: str) -> list[str]:
    """The op names of a TFLite model; raise if any is a Flex (Select-TF) or custom op."""
    interpreter = Interpreter(model_content=content)
    ops = sorted({op["op_name"] for op in interpreter._get_ops_details()})
    flex = [op for op in ops if op.startswith("Flex") or op == "CUSTOM"]
    if flex:
        raise RuntimeError(f"{name} needs ops standalone LiteRT cannot run: {flex}")
    return ops


def sidecar(
    content: bytes, name: str, size: int, variant: str, source: Path, resizable: bool, ops, extra=None
) -> dict:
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
        "planning": planning_record(Path(source).stem, size),
        **(extra or {}),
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


def check_is_fcn(model, model_path) -> None:
    """Refuse a Keras model that is not section 2.3's FCN: the int8 export rewrites its layers."""
    from repro.config import PAPER

    names = {layer.name for layer in model.layers}
    needed = {"deconv", "batch_norm_out", *(f"conv_{i}" for i in range(1, PAPER.conv_layers + 1))}
    missing = sorted(needed - names)
    if missing:
        raise InputError(
            f"{model_path} is not the paper's FCN (repro.nn.model.build_model): "
            f"it lacks {', '.join(missing[:3])}"
        )


def export_model(
    model_path, out_dir, *, size=None, data=None, calibration: int = OURS.calibration_maps
) -> list[Path]:
    """Write the TFLite variants of one ``.keras`` model and their sidecars; return the files."""
    model_path, out_dir = Path(model_path), Path(out_dir)
    if calibration < 1:
        raise InputError(f"--calibration must be at least 1 map, got {calibration}")
    if size is not None and size < 1:
        raise InputError(f"--size must be positive, got {size}")
    check_output_folder(out_dir, "--out")
    model = load_model(model_path)  # a missing or broken file is said first, before its size
    n = model_size(model_path, size)
    if len(model.input_shape) == 5:  # no int8 file, so no layer is rewritten: any depth exports
        return export_3d(model, model_path, out_dir, n)
    check_is_fcn(model, model_path)
    stem = model_path.stem
    calibration_maps = calibration_inputs(n, calibration, data)
    calibration_record = {
        "calibration": {
            "maps": len(calibration_maps),
            "activation_quantile": OURS.activation_quantile,
            "dataset": str(data) if data else "generated (repro.data.grids.random_map, seed 0)",
            "dataset_sha256": sha256_file(data) if data else None,
        }
    }
    written = []
    with tempfile.TemporaryDirectory() as tmp:
        caps = activation_caps(model, calibration_maps, OURS.activation_quantile)
        integer_model, window = integer_ready(model, caps)
        for spatial, suffix in (((n, n), ""), ((None, None), "_resizable")):
            saved, integer_saved = (str(Path(tmp) / f"{kind}{suffix}") for kind in ("saved", "integer"))
            # The resizable files take any batch too; the fixed ones are what devices allocate once.
            batch = 1 if spatial[0] else None
            signature = [tf.TensorSpec([batch, *spatial, 3], tf.float32, name="maps")]
            for network, folder in ((model, saved), (integer_model, integer_saved)):
                network.export(folder, format="tf_saved_model", input_signature=signature, verbose=False)
            for variant in VARIANTS if not suffix else RESIZABLE_VARIANTS:
                name = f"{stem}_{variant}{suffix}.tflite"
                content = convert(integer_saved if variant == "int8" else saved, variant, calibration_maps)
                ops = check_builtin_ops(content, name)
                extra = {"output_meaning": "output map (section 2.3)"}
                if variant == "int8":
                    check_integer_only(content, name)
                    extra = {
                        "output_meaning": "walk score (repro.nn.integer)",
                        "head_window": window,
                        **calibration_record,
                    }
                atomic_write_bytes(out_dir / name, content)
                record = sidecar(content, name, n, variant, model_path, bool(suffix), ops, extra)
                atomic_write_json((out_dir / name).with_suffix(".json"), record)
                written.append(out_dir / name)
    return written


# The 3D files (issue 56): TFLite's CONV_3D and CONV_3D_TRANSPOSE have float kernels only: the
# int8 converter leaves both in float between a QUANTIZE and a DEQUANTIZE, so no int8 file ships.
VARIANTS_3D = ("float32", "float16")


def export_3d(model, model_path: Path, out_dir: Path, n: int) -> list[Path]:
    """A 3D model's float32 and float16 files for (1, n, n, n, 3) and a resizable float32 one."""
    written = []
    with tempfile.TemporaryDirectory() as tmp:
        for spatial, suffix in (((n, n, n), ""), ((None, None, None), "_resizable")):
            saved = str(Path(tmp) / f"saved{suffix}")
            batch = 1 if spatial[0] else None
            signature = [tf.TensorSpec([batch, *spatial, 3], tf.float32, name="maps")]
            model.export(saved, format="tf_saved_model", input_signature=signature, verbose=False)
            for variant in VARIANTS_3D if not suffix else ("float32",):
                name = f"{model_path.stem}_{variant}{suffix}.tflite"
                content = convert(saved, variant, None)
                ops = check_builtin_ops(content, name)
                atomic_write_bytes(out_dir / name, content)
                extra = {"output_meaning": "output map (section 2.3)", "dims": 3}
                record = sidecar(content, name, n, variant, model_path, bool(suffix), ops, extra)
                atomic_write_json((out_dir / name).with_suffix(".json"), record)
                written.append(out_dir / name)
    return written
