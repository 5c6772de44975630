"""``make embedded``'s microcontroller part (issue 67): the same C walk of ``device/c`` built
for a Cortex-M4F and a Cortex-M55 by Debian's ``gcc-arm-none-eabi`` (newlib's semihosting
start-up, ``device/c/mcu``), sized by ``arm-none-eabi-size``, and run under ``qemu-system-arm``
on an MPS2 board (AN386, the M4F) and an MPS3 one (AN547, the M55), reading the maps and
outputs from a host file and writing the paths to another by semihosting. Installs nothing:
where the tools are absent, ``missing`` says which packages to install.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from repro.bench.embedded import SOURCES

PACKAGES = "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm"
# name: (the compiler's flags, qemu's board and CPU, the board's linker script in device/c/mcu)
TARGETS = {
    "Cortex-M4F": (["-mcpu=cortex-m4", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"], "mps2-an386", "cortex-m4"),
    "Cortex-M55": (["-mcpu=cortex-m55", "-mfloat-abi=hard"], "mps3-an547", "cortex-m55"),
}
FLAGS = ["-std=c99", "-Os", "-Wall", "-Wextra", "-Werror", "-pedantic", "-mthumb"]
MCU_CELLS = 400  # the harness's buffers on the board: maps up to 20 x 20, the shipped sizes


def missing() -> str | None:
    """Why the Cortex-M part cannot run here, in one line; None where it can."""
    tools = ("arm-none-eabi-gcc", "arm-none-eabi-size", "qemu-system-arm")
    absent = [t for t in tools if shutil.which(t) is None]
    if not absent:
        specs = subprocess.run(
            ["arm-none-eabi-gcc", "-print-file-name=rdimon.specs"], capture_output=True, text=True
        ).stdout.strip()
        absent = [] if Path(specs).is_file() else ["newlib's rdimon.specs"]
    if absent:
        return f"needs {', '.join(absent)}: apt install {PACKAGES}"
    return None


def sizes(path: Path) -> dict:
    """``arm-none-eabi-size`` of an object or image: flash (text + data) and RAM (data + bss)."""
    line = subprocess.run(["arm-none-eabi-size", str(path)], capture_output=True, text=True, check=True)
    text, data, bss = (int(v) for v in line.stdout.splitlines()[1].split()[:3])
    return {"flash": text + data, "ram": data + bss}


def build(folder: Path, target: str) -> tuple[Path, dict]:
    """The harness image for ``target``, and the sizes of the library alone and of the image."""
    flags, board, _ = TARGETS[target]
    mcu = SOURCES / "mcu"
    library = folder / f"repro_walk_{board}.o"
    compile_ = ["arm-none-eabi-gcc", *FLAGS, *flags]
    subprocess.run([*compile_, "-c", str(SOURCES / "repro_walk.c"), "-o", str(library)], check=True)
    image = folder / f"harness_{board}.elf"
    sources = [str(SOURCES / "repro_walk.c"), str(SOURCES / "harness.c"), str(mcu / "vectors.c")]
    link = [
        "--specs=rdimon.specs",
        "-T",
        str(mcu / f"{board}.ld"),
        "-L",
        str(mcu),
        f"-DMAX_CELLS={MCU_CELLS}",
    ]
    subprocess.run([*compile_, *link, *sources, "-o", str(image)], check=True, capture_output=True, text=True)
    return image, {"library": sizes(library), "image": sizes(image)}


def runner(image: Path, target: str, folder: Path):
    """A function from the harness's input bytes to its output bytes, run on the board in qemu."""
    _, board, cpu = TARGETS[target]

    def run(data: bytes) -> bytes:
        given, taken = folder / f"in_{board}.bin", folder / f"out_{board}.bin"
        given.write_bytes(data)
        taken.unlink(missing_ok=True)
        semihosting = f"enable=on,target=native,arg=harness,arg={given},arg={taken}"
        command = ["qemu-system-arm", "-machine", board, "-cpu", cpu, "-nographic", "-monitor", "none"]
        command += ["-serial", "none", "-semihosting-config", semihosting, "-kernel", str(image)]
        subprocess.run(command, check=True, capture_output=True, timeout=600)
        return taken.read_bytes()

    return run
