"""``make npu`` (issue 67): each shipped fully integer file compiled for Arm's Ethos-U NPU by
Arm's own compiler, Vela (``ethos-u-vela``, the ``npu`` extra), and what Vela estimates of it.

Two configurations: an Ethos-U55 with 128 MACs a cycle in a high-end embedded system whose SRAM
the CPU shares (``Ethos_U55_High_End_Embedded``, ``Shared_Sram``), and an Ethos-U65 with 256 in
a high-end system with SRAM of its own (``Ethos_U65_High_End``, ``Dedicated_Sram``), each at its
configuration's clock. Per file: the operators on the NPU and on the CPU, the SRAM and flash it
takes, Vela's cycles and milliseconds an inference, and inferences a second. These are Vela's
estimates from its performance model, not a board's measurement. The compiled files are build
outputs (a scratch folder), not tracked. A figure, never a timed assertion.
"""

from __future__ import annotations

import csv
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from repro.files import InputError

CONFIGS = (  # (accelerator, system configuration, memory mode)
    ("ethos-u55-128", "Ethos_U55_High_End_Embedded", "Shared_Sram"),
    ("ethos-u65-256", "Ethos_U65_High_End", "Dedicated_Sram"),
)
VELA = "ethos-u-vela==5.2.0"  # pyproject's npu extra


def vela() -> str:
    """The ``vela`` command of this environment, or one line saying how to get it."""
    found = shutil.which("vela", path=str(Path(sys.executable).parent)) or shutil.which("vela")
    if found is None:
        raise InputError(f'make npu needs Arm\'s Vela: pip install "repro[npu]" ({VELA})')
    return found


def compile_file(model: Path, config: tuple, folder: Path) -> dict:
    """Vela's summary of one file in one configuration."""
    accelerator, system, memory = config
    command = [vela(), str(model), "--accelerator-config", accelerator, "--system-config", system]
    command += ["--memory-mode", memory, "--output-dir", str(folder)]
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    npu = int(re.search(r"NPU operators = (\d+)", done.stdout).group(1))
    cpu = int(re.search(r"CPU operators = (\d+)", done.stdout).group(1))
    with open(folder / f"{model.stem}_summary_{system}.csv", newline="") as handle:
        summary = next(csv.DictReader(handle))
    return {
        "file": model.name,
        "accelerator": accelerator,
        "system": f"{system}, {memory}",
        "clock_mhz": float(summary["core_clock"]) / 1e6,
        "npu_ops": npu,
        "cpu_ops": cpu,
        "sram_kib": float(summary["sram_memory_used"]),
        # where the weights live beside the SRAM: flash (U55's system), or DRAM (U65's)
        "flash_kib": sum(
            float(summary[k]) for k in ("off_chip_flash_memory_used", "on_chip_flash_memory_used")
        ),
        "dram_kib": float(summary["dram_memory_used"]),
        "cycles": float(summary["cycles_total"]),
        "ms": 1000.0 * float(summary["inference_time"]),
        "per_second": float(summary["inferences_per_second"]),
    }


def npu(models_dir="export") -> list:
    files = sorted(Path(models_dir).glob("fcn_*_int8.tflite"))
    if not files:
        raise InputError(f"no fully integer file (fcn_*_int8.tflite) in {models_dir}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for model in files:
            for config in CONFIGS:
                folder = Path(tmp) / f"{model.stem}_{config[0]}"
                folder.mkdir()
                rows.append(compile_file(model, config, folder))
    return rows


def run(args) -> str:
    from repro.paper.tables import markdown_table

    rows = npu(args.models)
    header = ["int8 file", "NPU", "system, memory", "clock MHz", "ops on the NPU", "ops on the CPU"]
    header += ["SRAM KiB", "flash KiB", "DRAM KiB", "cycles", "ms an inference", "inferences a second"]
    body = [
        [
            r["file"],
            r["accelerator"],
            r["system"],
            f"{r['clock_mhz']:.0f}",
            r["npu_ops"],
            r["cpu_ops"],
            f"{r['sram_kib']:.2f}",
            f"{r['flash_kib']:.2f}",
            f"{r['dram_kib']:.2f}",
            f"{r['cycles']:.0f}",
            f"{r['ms']:.3f}",
            f"{r['per_second']:.1f}",
        ]
        for r in rows
    ]
    return (
        f"Vela's estimates ({VELA}), not a board's measurement: each shipped int8 file compiled for "
        "two Ethos-U configurations.\n\n" + markdown_table(header, body)
    )
