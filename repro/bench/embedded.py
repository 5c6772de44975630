"""``make embedded`` (issue 67; section 2.4's walk on a device): the C walk of ``device/c``
against the Python walk (``repro.core.reconstruct``) on the same int8 outputs.

The C library is built with the host's C compiler (``cc``), with a harness that reads maps and
outputs and writes paths; each shipped size's int8 file (10, 15, 20) runs on its test maps under
LiteRT, and the authors' 10x10 maps run through ``fcn_10_int8``. Both walks read the same raw
int8 output, with and without the authors' clean-up; a row counts the maps whose paths are the
same cell for cell (any difference is a bug in one of them). A figure, never a timed assertion.
"""

from __future__ import annotations

import shutil
import struct
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from repro.core.reconstruct import Cleanup, reconstruct_path
from repro.files import InputError

SOURCES = Path(__file__).resolve().parents[2] / "device" / "c"
SIZES = (10, 15, 20)


def compiler() -> str | None:
    """The host's C compiler, or None where there is none."""
    return shutil.which("cc") or shutil.which("gcc")


def build(folder: Path) -> Path:
    """The harness, built from ``device/c`` into ``folder`` (C99, warnings as errors)."""
    cc = compiler()
    if cc is None:
        raise InputError("make embedded needs a C compiler (cc or gcc): apt install gcc")
    binary = folder / "rw_harness"
    sources = [str(SOURCES / name) for name in ("repro_walk.c", "harness.c")]
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic"]
    subprocess.run([cc, *flags, *sources, "-o", str(binary)], check=True, capture_output=True, text=True)
    return binary


def raw_outputs(model_path: Path, maps, starts, goals) -> tuple[np.ndarray, int]:
    """Each map's int8 output of an int8 file (LiteRT), and the output's zero point."""
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPredictor

    predictor = LiteRTPredictor(model_path)
    scale, zero = predictor.output["quantization"]
    y = predictor(encode_batch(maps, starts, goals))
    return (np.rint(y / scale) + zero).astype(np.int8), int(zero)


def host(binary: Path):
    """The host harness as a function from its input bytes to its output bytes."""
    return lambda data: subprocess.run([str(binary)], input=data, capture_output=True, check=True).stdout


def c_paths(binary, grids, outputs, zero: int, pairs, cleanup: bool, corner_rule: int = 0) -> list:
    """The C walk's path of each map (None where it found none): ``binary`` is the host harness,
    or a function running it elsewhere (``repro.bench.cortex_m.runner``)."""
    rows, cols = grids.shape[1:]
    chunks = [struct.pack("<6i", len(grids), rows, cols, zero, corner_rule, int(cleanup))]
    for grid, output, (start, goal) in zip(grids, outputs, pairs, strict=True):
        chunks += [grid.astype(np.uint8).tobytes(), output.astype(np.int8).tobytes()]
        chunks.append(struct.pack("<4h", *start, *goal))
    run = binary if callable(binary) else host(binary)  # a board in qemu gives its own (cortex_m)
    out, at, paths = run(b"".join(chunks)), 0, []
    for _ in range(len(grids)):
        (n,) = struct.unpack_from("<i", out, at)
        at += 4
        cells = struct.unpack_from(f"<{2 * n}h", out, at)
        at += 4 * n
        paths.append([(cells[2 * i], cells[2 * i + 1]) for i in range(n)] or None)
    return paths


def compare(binary, model_path: Path, grids, starts, goals) -> dict:
    """Maps whose C and Python paths agree, without and with the clean-up."""
    outputs, zero = raw_outputs(model_path, grids, starts, goals)
    scale = 1.0  # the walk compares q - zero point alone: any positive scale reads the same
    pairs = [(tuple(int(v) for v in s[0]), tuple(int(v) for v in g)) for s, g in zip(starts, goals)]
    row = {"maps": len(grids)}
    for name, cleanup in (("same", False), ("same_cleaned", True)):
        from_c = c_paths(binary, grids, outputs, zero, pairs, cleanup)
        how = Cleanup.PATH if cleanup else Cleanup.NONE
        same = 0
        for grid, output, (start, goal), path in zip(grids, outputs, pairs, from_c, strict=True):
            y = (output.astype(np.float32) - zero) * scale
            same += reconstruct_path(y, grid, start, goal, cleanup=how) == path
        row[name] = same
        row[f"found_{name}"] = sum(p is not None for p in from_c)
    return row


def on_boards(samples: int, models_dir="export") -> tuple[list, list]:
    """The Cortex-M part (``repro.bench.cortex_m``): per board and shipped size, the first
    ``samples`` test maps' paths against Python's; and the sizes of the library and the image."""
    from repro.bench import cortex_m
    from repro.data.dataset import test_split

    rows, built = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for target, (_, board, _) in cortex_m.TARGETS.items():
            image, size = cortex_m.build(Path(tmp), target)
            built.append({"target": target, "board": board, **size})
            run = cortex_m.runner(image, target, Path(tmp))
            for n in SIZES:
                data = test_split(n, limit=samples)
                model = Path(models_dir) / f"fcn_{n}_int8.tflite"
                row = compare(run, model, data.maps, data.starts, data.goals)
                rows.append(
                    {"set": f"{n}x{n} test maps on a {target} ({board}, qemu)", "model": model.name, **row}
                )
    return rows, built


def embedded(samples: int, models_dir="export") -> list:
    """One row per shipped size's test maps and the authors' 10x10 maps."""
    from repro.data.authors import figure_set
    from repro.data.dataset import test_split

    with tempfile.TemporaryDirectory() as tmp:
        binary = build(Path(tmp))
        rows = []
        for n in SIZES:
            data = test_split(n, limit=samples)
            model = Path(models_dir) / f"fcn_{n}_int8.tflite"
            rows.append(
                {
                    "set": f"{n}x{n} test maps",
                    "model": model.name,
                    **compare(binary, model, data.maps, data.starts, data.goals),
                }
            )
        authors, _ = figure_set()
        count = min(samples, len(authors))
        model = Path(models_dir) / "fcn_10_int8.tflite"
        maps, starts, goals = authors.maps[:count], authors.starts[:count], authors.goals[:count]
        rows.append(
            {
                "set": "the authors' 10x10 maps",
                "model": model.name,
                **compare(binary, model, maps, starts, goals),
            }
        )
    return rows


BOARD_MAPS = 300  # maps a size on each emulated board (the host takes every one)


def run(args) -> str:
    from repro.bench import cortex_m
    from repro.paper.tables import markdown_table

    header = ["maps", "int8 file", "maps", "found by C", "same path as Python"]
    header += ["found by C, cleaned", "same path, cleaned"]

    def table(rows):
        keys = ("set", "model", "maps", "found_same", "same", "found_same_cleaned", "same_cleaned")
        return markdown_table(header, [[r[k] for k in keys] for r in rows])

    text = "C walk (device/c) against the Python walk on the same int8 outputs:\n\n"
    text += table(embedded(args.samples, args.models))
    why = cortex_m.missing()
    if why is not None:
        return text + f"\n\nOn a Cortex-M: skipped, {why}.\n"
    rows, built = on_boards(min(BOARD_MAPS, args.samples), args.models)
    sized = [
        [
            b["target"],
            b["board"],
            b["library"]["flash"],
            b["library"]["ram"],
            b["image"]["flash"],
            b["image"]["ram"],
        ]
        for b in built
    ]
    version = subprocess.run(
        ["arm-none-eabi-gcc", "-dumpversion"], capture_output=True, text=True
    ).stdout.strip()
    return (
        text + f"\n\nThe same sources on a Cortex-M (arm-none-eabi-gcc {version}, -Os, qemu-system-arm, "
        "semihosting): the paths against Python's on the first maps of each size:\n\n"
        + table(rows)
        + "\n\nBytes by arm-none-eabi-size: the library (repro_walk.c alone: no static RAM, the "
        f"caller's buffers) and the harness image with newlib (buffers for {cortex_m.MCU_CELLS} cells):\n\n"
        + markdown_table(
            ["target", "board", "library flash", "library RAM", "image flash", "image RAM"], sized
        )
    )
