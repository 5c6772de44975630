"""What this CPU is and could do at most: its flags and its peak arithmetic (not in the paper).

``make bench`` prints the peak; ``repro export`` names the CPU in the manifest, and training in
each epoch of ``state.json`` (``describe``), since runs that span sessions change machines.

The runtime's own matrix product says how fast a runtime is; it does not say how much of the
chip is left unused. This module reads the CPU's model name, flags and clock (Linux
``/proc/cpuinfo``) and computes one core's peak from its units, per clock cycle:

- float32 on vector units: lanes (16 with AVX-512F, 8 with AVX2, 4 with SSE) x 2 (a fused
  multiply-add is two operations) x ``FMA_UNITS`` fused multiply-add units;
- bfloat16: AMX tiles (``amx_bf16``) 1024, else AVX-512 BF16 twice the float32 rate, else none;
- int8: AMX tiles (``amx_int8``) 2048; AVX-512 VNNI four times the float32 rate (64 multiply-adds
  an instruction against 16); plain AVX-512BW or AVX2 4/3 of it (three instructions for 64
  multiply-adds: ``vpmaddubsw``, ``vpmaddwd``, ``vpaddd``);

times the clock in GHz: the nominal clock of the model name where it states one, else the
``cpu MHz`` the kernel reports. Turbo clocks go higher and some cores have one FMA unit, so
this is an estimate with its assumptions stated, not a measurement. numpy-free, no TensorFlow.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

# Not measured: two FMA units per core (Skylake-SP Gold/Platinum, Ice Lake, Sapphire Rapids, Zen 4
# on 256-bit halves); a core with one halves the float32 and vector int8 figures.
FMA_UNITS = 2
AMX_BF16_OPS, AMX_INT8_OPS = 1024, 2048  # per core and cycle: 512 and 1024 multiply-adds (TMUL)


@dataclass(frozen=True)
class Cpu:
    model: str
    flags: frozenset
    ghz: float
    clock_source: str  # "nominal (model name)" or "reported (cpu MHz)"

    def has(self, *flags: str) -> bool:
        return all(f in self.flags for f in flags)

    @property
    def lanes(self) -> int:
        """float32 lanes of the widest vector unit."""
        return 16 if self.has("avx512f") else 8 if self.has("avx2") else 4

    def ops_per_cycle(self) -> dict[str, float]:
        """Peak operations per cycle of one core, by arithmetic (the module docstring's rules)."""
        float32 = self.lanes * 2 * FMA_UNITS
        out = {"float32": float(float32)}
        if self.has("amx_bf16", "amx_tile"):
            out["bfloat16"] = float(AMX_BF16_OPS)
        elif self.has("avx512_bf16"):
            out["bfloat16"] = 2.0 * float32
        if self.has("amx_int8", "amx_tile"):
            out["int8"] = float(AMX_INT8_OPS)
        elif self.vnni:
            out["int8"] = 4.0 * float32
        else:
            out["int8"] = 4.0 / 3.0 * float32
        return out

    def peak_gops(self) -> dict[str, float]:
        """Peak GFLOP/s (GOP/s for int8) of one core."""
        return {kind: ops * self.ghz for kind, ops in self.ops_per_cycle().items()}

    @property
    def bfloat16_units(self) -> bool:
        """Whether the CPU computes bfloat16 natively (AMX tiles or AVX-512 BF16)."""
        return self.has("amx_bf16") or self.has("avx512_bf16")

    @property
    def vnni(self) -> bool:
        """Whether the CPU has int8 dot-product instructions (AVX-512 VNNI or AVX-VNNI)."""
        return self.has("avx512_vnni") or self.has("avx_vnni")

    @property
    def amx(self) -> bool:
        """Whether the CPU has AMX tiles."""
        return self.has("amx_tile")

    def units(self) -> str:
        """The units the peak counts, in words."""
        vector = "AVX-512" if self.has("avx512f") else "AVX2" if self.has("avx2") else "SSE"
        extra = [name for flag, name in UNIT_NAMES if flag in self.flags]
        return ", ".join([vector, *extra])


UNIT_NAMES = (
    ("avx512_vnni", "AVX-512 VNNI"),
    ("avx_vnni", "AVX-VNNI"),
    ("avx512_bf16", "AVX-512 BF16"),
    ("amx_tile", "AMX"),
)


# A file that stands in for /proc/cpuinfo: the test suite runs as a CPU with or without
# bfloat16 units this way (tests/cpuinfo/), whatever the machine it runs on.
CPUINFO_VARIABLE = "REPRO_CPUINFO"


def read_cpu(cpuinfo: str | None = None) -> Cpu:
    """This machine's CPU from ``/proc/cpuinfo`` (or the file ``$REPRO_CPUINFO`` names, or the
    given text)."""
    if cpuinfo is None:
        try:
            cpuinfo = Path(os.environ.get(CPUINFO_VARIABLE) or "/proc/cpuinfo").read_text()
        except OSError:
            cpuinfo = ""
    fields = {}
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    model = fields.get("model name", "unknown CPU")
    nominal = re.search(r"@\s*([\d.]+)\s*GHz", model)
    if nominal:
        ghz, source = float(nominal.group(1)), "nominal (model name)"
    else:
        ghz, source = float(fields.get("cpu MHz", 0) or 0) / 1000, "reported (cpu MHz)"
    return Cpu(model, frozenset(fields.get("flags", "").split()), ghz, source)


def heading(cpu: Cpu) -> str:
    """The CPU line of a benchmark's heading: model, clock, units and the flags the peak reads."""
    read = sorted({"avx2", "avx512f", "avx512bw", *(f for f, _ in UNIT_NAMES), "amx_bf16", "amx_int8"})
    present = [f for f in read if f in cpu.flags] or ["none of them"]
    return (
        f"{cpu.model}, {cpu.ghz:.2f} GHz {cpu.clock_source}; units counted: {cpu.units()}; "
        f"flags read: {', '.join(present)}"
    )


def describe(cpu: Cpu | None = None) -> str:
    """The CPU in a few words for a record: model and units, as "AMD EPYC (AVX2)"."""
    cpu = cpu or read_cpu()
    return f"{cpu.model} ({cpu.units()})"
