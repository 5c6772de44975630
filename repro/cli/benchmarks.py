"""``repro bench NAME``: the benchmarks of ``repro.bench``, which print figures.

Each stage's options and its handler side by side; the handler is a thin shell over one
function of the pipeline.
"""

from __future__ import annotations

import platform

from repro.bench import BENCHMARKS
from repro.cli import stage
from repro.files import InputError, atomic_write_bytes, check_output_path


def _bench(args) -> int:
    from repro import bench
    from repro.core.cpu import heading, read_cpu
    from repro.nn.backend import hardware

    if args.out:
        check_output_path(args.out, (".md",), "--out")
    check_counts(args)  # before any model is built or converted
    benchmark = bench.module(args.what)
    text = benchmark.run(args)
    print(text, flush=True)
    if args.out:
        cpu = heading(read_cpu())
        header = f"# repro bench {args.what}\n\nOn {hardware()}, {platform.machine()}: {cpu}.\n\n"
        atomic_write_bytes(args.out, (header + text + "\n").encode())
        if hasattr(benchmark, "written"):
            benchmark.written(args)
    return 0


def check_counts(args) -> None:
    """Each count option as the user gave it, refused in its own name where it is out of range."""
    lowest = {"samples": 1, "repeats": 1, "maps": 1, "size": 5, "micro_maps": 0, "batches": 1}
    for name, low in lowest.items():
        value = getattr(args, name)
        if value is not None and value < low:
            raise InputError(f"--{name.replace('_', '-')} must be at least {low}, got {value}")


def add(sub) -> None:
    p = stage(sub, "bench", "benchmarks that print figures", "Example: repro bench latency --repeats 200")
    p.add_argument("what", choices=BENCHMARKS, help="which benchmark")
    p.add_argument("--size", type=int, default=10, help="training, steps: map side n")
    p.add_argument("--dims", type=int, choices=(2, 3), default=3, help="steps: 2D or 3D maps and network")
    p.add_argument("--batches", type=int, default=30, help="steps: timed batches per variant")
    p.add_argument(
        "--samples", type=int, default=4096, help="training: samples; parity and int8: test maps per model"
    )
    p.add_argument("--repeats", type=int, default=200, help="latency: maps timed per size")
    p.add_argument(
        "--maps",
        type=int,
        default=None,
        help="scale: maps per family and size (default: repro.bench.scale.default_maps)",
    )
    p.add_argument(
        "--sizes", default=None, help="scale: map sides, comma-separated (default: repro.bench.scale.SIZES)"
    )
    p.add_argument(
        "--part",
        choices=("all", "families", "robot", "street"),
        default="all",
        help="scale: the map families at each size, a robot's maps at full size (600, 2000), both, or "
        "the street maps with the route by true distances (issue 64: Boston_0_256, city blocks, beside "
        "random 64 x 64 and the robot's maps)",
    )
    p.add_argument("--models", default="export", help="the folder of shipped models (parity, latency)")
    p.add_argument(
        "--micro-maps", type=int, default=100, help="parity: maps run under TFLite Micro per model (0: none)"
    )
    p.add_argument("--out", default=None, help="also write the table to this Markdown file")
    p.set_defaults(handler=_bench)
