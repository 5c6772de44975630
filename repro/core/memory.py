"""Whether a map's forward pass fits (not in the paper: our choice): the memory free here and
LiteRT's 32-bit tensor sizes, checked before a pass that would fail half-way. numpy only.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from repro.config import OURS
from repro.files import InputError

# LiteRT sizes tensors with 32-bit byte counts; the float32 unfolded 3x3 x 64 input is the largest.
LITERT_TENSOR_BYTES = 2**31 - 1


def available_memory() -> int | None:
    """Bytes of memory available now (Linux ``MemAvailable``), or None where unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(shape, backend: str, available: int | None = None, maps: int = 1, views: int = 1) -> None:
    """Refuse a pass whose batch (``maps`` maps of ``shape``, each seen in ``views`` views, all in
    one batch) would not fit: in memory, or in LiteRT's tensor sizes. A backend without a
    measured budget is not checked. The message names the batch where it is more than one map.
    A 3D ``shape`` (z, rows, cols) is checked against LiteRT's sizes only (its unfolded 3x3x3
    input); the memory budgets were measured on the 2D network."""
    budget = dict(OURS.bytes_per_cell).get(backend)
    if budget is None:
        return
    sides = [int(v) for v in shape]
    count = int(maps) * int(views)
    cells = int(np.prod(sides)) * count
    taps = 3 ** len(sides)
    need = cells * budget
    size = "x".join(map(str, sides))
    what = f"a {size} map"
    if count > 1:
        parts = [f"{maps} maps" if maps > 1 else "", f"{views} views" if views > 1 else ""]
        what = f"{' x '.join(p for p in parts if p)} of {size} in one batch"
    hint = "; use fewer --symmetries" if views > 1 else ""
    if backend == "litert" and cells * taps * 64 * 4 > LITERT_TENSOR_BYTES:
        raise InputError(
            f"{what} is too large for LiteRT: its largest tensor would pass 2 GiB "
            f"(at most {LITERT_TENSOR_BYTES // (taps * 64 * 4):,} cells a batch, this is {cells:,}){hint}"
        )
    if len(sides) != 2:
        return
    if available is None and need < OURS.memory_check_floor:
        return  # reading the free memory costs more than a small map's pass risks
    available = available_memory() if available is None else available
    if available is not None and need > 0.8 * available:
        raise InputError(
            f"{what} needs about {need / 2**30:.1f} GiB for one {backend} forward pass, "
            f"more than the {0.8 * available / 2**30:.1f} GiB free to use here{hint}"
        )
