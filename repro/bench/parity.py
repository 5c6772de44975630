"""Do the deployed files plan like the trained model? (``make parity``; the export stage of 2.3.)

Per shipped model with TFLite variants, on the text generator's test maps of its size (and, for
15x15 models, the authors' multi-path set, first start only):

- LiteRT float32 and float16 against the Keras model's output map;
- LiteRT int8, fully integer, against the Keras integer-ready copy (``repro.nn.integer``), whose
  walk score it computes; its paths against the Keras model's paths;
- TensorFlow Lite for Microcontrollers on the int8 file, on the first ``micro_maps`` maps (its
  reference kernels are slow on a PC), in int8 steps against LiteRT with and without XNNPACK,
  with its flash (model bytes) and RAM (tensor arena) needs;
- OpenVINO (where installed; not in the paper) on the same files: f32 and, on a CPU with
  bfloat16 units, bf16 on the float32 file, and the int8 file as it is.

SR and OP beside every row, and the targets: int8 SR within 1 point and OP within 2 of LiteRT
float32; an OpenVINO precision, to be a default, the same paths as Keras on 99% of the maps, SR
within 0.5 and OP within 1 of Keras. A benchmark: it prints, it asserts nothing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from ai_edge_litert.interpreter import Interpreter, OpResolverType
from tqdm import tqdm

from repro.config import VARIANTS
from repro.core.grid import encode_batch
from repro.core.metrics import summarize
from repro.core.micro import MicroPredictor
from repro.core.openvino_runtime import OpenVINOPredictor, measurable_precisions
from repro.core.runtime import LiteRTPredictor, quantize
from repro.data.authors import multi_set
from repro.data.dataset import test_split
from repro.nn.integer import integer_ready
from repro.nn.model import load_model
from repro.nn.predict import keras_predictor
from repro.paper.evaluate import score_paths
from repro.paper.tables import markdown_table
from repro.registry import shipped

SR_MARGIN, OP_MARGIN = 1.0, 2.0  # issue targets for int8 against float32, in points
# What a runtime and precision must reach to be a default (issue 28): same paths as Keras on 99%
# of the maps, SR within 0.5 and OP within 1 point of Keras.
DEFAULT_SAME_PATHS, DEFAULT_SR_MARGIN, DEFAULT_OP_MARGIN = 0.99, 0.5, 1.0


def _scored(data, output) -> tuple[list, dict]:
    scored = score_paths(data, output, 1)
    return scored["paths"], summarize(scored["fcn_lengths"][:, 0], scored["astar_lengths"][:, 0])


def _int8_steps(content: bytes, x: np.ndarray, resolver) -> np.ndarray:
    """Raw int8 outputs of LiteRT with the given op resolver (XNNPACK or built-in kernels)."""
    interpreter = Interpreter(model_content=content, experimental_op_resolver_type=resolver)
    interpreter.allocate_tensors()
    into, out = interpreter.get_input_details()[0], interpreter.get_output_details()[0]
    scale, zero = into["quantization"]
    outputs = []
    for sample in x:
        interpreter.set_tensor(into["index"], quantize(sample, scale, zero)[None])
        interpreter.invoke()
        outputs.append(interpreter.get_tensor(out["index"])[0, ..., 0].astype(np.int32))
    return np.stack(outputs)


def _sets(n: int, maps: int) -> list[tuple[str, object]]:
    sets = [(f"test ({maps})", test_split(n, limit=maps))]
    if n == 15:
        sets.append(("authors' multi-path set", multi_set()))
    return sets


def parity(models_dir="export", maps: int = 2000, micro_maps: int = 100) -> list[dict]:
    """One row per shipped model, map set and runtime (see the module docstring)."""
    rows, cache = [], {}
    for shipped_model in tqdm(list(shipped(models_dir).values()), desc="parity", unit="model"):
        if not shipped_model.has_tflite():
            continue
        source, n = shipped_model.keras, shipped_model.size
        lite = {v: shipped_model.tflite(v) for v in VARIANTS}
        model = load_model(source)
        keras_out, keras_score = keras_predictor(model), keras_predictor(integer_ready(model)[0])
        for label, data in cache.setdefault(n, _sets(n, maps)):
            x = encode_batch(data.maps, data.starts[:, :1], data.goals)
            reference = keras_out(x)
            keras_paths, summary = _scored(data, reference)
            base = {"model": source.stem, "n": n, "maps": label}
            rows.append(
                {**base, "runtime": "Keras", "sr": summary["sr"], "op": summary["op"], "same_paths": 1.0}
            )
            keras = {"paths": keras_paths, "sr": summary["sr"], "op": summary["op"]}
            for variant, path in lite.items():
                against = keras_score(x) if variant == "int8" else reference
                rows.append(_row(base, f"LiteRT {variant}", LiteRTPredictor(path)(x), against, data, keras))
            for precision in measurable_precisions():
                variant = "int8" if precision == "int8" else "float32"
                output = OpenVINOPredictor(lite[variant], precision=precision)(x)
                against = keras_score(x) if variant == "int8" else reference
                row = _row(base, f"OpenVINO {precision}", output, against, data, keras)
                row["target_met"] = bool(
                    row["same_paths"] >= DEFAULT_SAME_PATHS
                    and abs(row["sr"] - keras["sr"]) <= DEFAULT_SR_MARGIN
                    and abs(row["op"] - keras["op"]) <= DEFAULT_OP_MARGIN
                )
                rows.append(row)
            here = {r["runtime"]: r for r in rows if r["model"] == source.stem and r["maps"] == label}
            float32, int8 = here["LiteRT float32"], here["LiteRT int8"]
            int8["target_met"] = bool(
                int8["sr"] >= float32["sr"] - SR_MARGIN and int8["op"] >= float32["op"] - OP_MARGIN
            )
            if label.startswith("test") and micro_maps:
                rows.append(_micro_row(base, lite["int8"], data.subset(slice(0, micro_maps)), x[:micro_maps]))
    return rows + parity_3d(models_dir, maps)


def _walked_3d(data, output) -> tuple[list, dict]:
    """The 3D walk on each map's output: its paths, and SR / OP against the set's A* lengths."""
    from repro.core.grid import path_length
    from repro.core.reconstruct import reconstruct_path

    paths = [
        reconstruct_path(output[i], data.maps[i], tuple(data.starts[i, 0]), tuple(data.goals[i]))
        for i in range(len(data))
    ]
    lengths = np.array([path_length(p) if p else np.inf for p in paths])
    return paths, summarize(lengths, data.lengths[:, 0])


def parity_3d(models_dir, maps: int) -> list[dict]:
    """Each shipped 3D model (issue 56): LiteRT's float files against Keras on its own test maps."""
    from repro.nn.export import VARIANTS_3D
    from repro.paper.three_d import test_split_3d

    rows = []
    for shipped_model in shipped(models_dir, dims=3).values():
        files = {v: shipped_model.tflite(v) for v in (*VARIANTS_3D, "float32_resizable")}
        if not all(path.is_file() for path in files.values()):
            continue
        data = test_split_3d(shipped_model.size, limit=maps)
        x = encode_batch(data.maps, data.starts, data.goals)
        reference = keras_predictor(load_model(shipped_model.keras))(x)
        paths, summary = _walked_3d(data, reference)
        base = {"model": shipped_model.name, "n": shipped_model.size, "maps": f"test ({len(data)})"}
        rows.append({**base, "runtime": "Keras", "sr": summary["sr"], "op": summary["op"], "same_paths": 1.0})
        for variant, path in files.items():
            output = LiteRTPredictor(path)(x)
            lite_paths, lite = _walked_3d(data, output)
            rows.append(
                {
                    **base,
                    "runtime": f"LiteRT {variant}",
                    "max_abs_error": float(np.abs(output - reference).max()),
                    "mean_abs_error": float(np.abs(output - reference).mean()),
                    "same_paths": float(np.mean([a == b for a, b in zip(lite_paths, paths)])),
                    "sr": lite["sr"],
                    "op": lite["op"],
                }
            )
    return rows


def _row(base: dict, runtime: str, output, against, data, keras: dict) -> dict:
    """One runtime's output against its reference output, its paths against Keras's, SR and OP."""
    paths, summary = _scored(data, output)
    return {
        **base,
        "runtime": runtime,
        "max_abs_error": float(np.abs(output - against).max()),
        "mean_abs_error": float(np.abs(output - against).mean()),
        "same_paths": float(np.mean([a == b for a, b in zip(paths, keras["paths"])])),
        "sr": summary["sr"],
        "op": summary["op"],
    }


def _micro_row(base: dict, path: Path, data, x: np.ndarray) -> dict:
    micro = MicroPredictor(path)
    raw = np.stack([micro.infer_raw(sample).astype(np.int32) for sample in x])
    xnnpack = _int8_steps(micro.content, x, OpResolverType.AUTO)
    builtin = _int8_steps(micro.content, x, OpResolverType.BUILTIN_WITHOUT_DEFAULT_DELEGATES)
    paths, summary = _scored(data, micro(x))
    lite_paths, _ = _scored(data, LiteRTPredictor(path)(x))
    return {
        **base,
        "maps": f"test (first {len(x)})",
        "runtime": "TFLite Micro int8",
        "steps_vs_xnnpack": int(np.abs(raw - xnnpack).max()),
        "steps_vs_builtin": int(np.abs(raw - builtin).max()),
        "same_paths": float(np.mean([a == b for a, b in zip(paths, lite_paths)])),
        "sr": summary["sr"],
        "op": summary["op"],
        "flash_bytes": len(micro.content),
        "arena_bytes": micro.arena,
    }


def parity_table(rows: list[dict]) -> str:
    header = [
        "model",
        "maps",
        "runtime",
        "max / mean abs error",
        "same paths %",
        "SR %",
        "OP %",
        "target",
    ]
    lines = []
    for r in rows:
        if "max_abs_error" in r:
            error = f"{r['max_abs_error']:.2e} / {r['mean_abs_error']:.2e}"
        elif "steps_vs_xnnpack" in r:
            error = f"{r['steps_vs_xnnpack']} int8 steps (LiteRT built-in kernels: {r['steps_vs_builtin']})"
        else:
            error = "reference"
        target = {True: "met", False: "MISSED"}.get(r.get("target_met"), "")
        lines.append(
            [
                r["model"],
                r["maps"],
                r["runtime"],
                error,
                f"{100 * r['same_paths']:.1f}",
                f"{r['sr']:.2f}",
                f"{r['op']:.2f}",
                target,
            ]
        )
    return markdown_table(header, lines)


def micro_table(rows: list[dict]) -> str:
    """Flash and RAM of each fully integer model under TFLite Micro."""
    header = ["model", "n", "flash (model bytes)", "RAM (tensor arena bytes)"]
    lines = [
        [r["model"], r["n"], f"{r['flash_bytes']:,}", f"{r['arena_bytes']:,}"]
        for r in rows
        if "arena_bytes" in r
    ]
    return markdown_table(header, lines)


def run(args) -> str:
    from repro.files import InputError

    if args.samples < 1 or args.micro_maps < 0:
        raise InputError("parity needs --samples of at least 1 and --micro-maps of 0 or more")
    rows = parity(args.models, maps=args.samples, micro_maps=args.micro_maps)
    if not rows:
        return "no shipped model"
    precisions = measurable_precisions()
    note = (
        'OpenVINO: not installed here (pip install "repro[openvino]"), no rows.'
        if not precisions
        else "OpenVINO bf16: not measured, this CPU has no bfloat16 units."
        if "bf16" not in precisions
        else ""
    )
    return "\n\n".join(part for part in (parity_table(rows), note, micro_table(rows)) if part)
