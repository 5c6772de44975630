"""The benchmarks, ``repro bench NAME``: they print figures (a Markdown table) and assert nothing.

One registry: each name's module has ``run(args) -> str``, the text printed and, with ``--out``,
written; a module may add ``written(args)`` for what follows the write (scale drops its partial
rows). Modules load on use, so naming the benchmarks loads no TensorFlow.
"""

from __future__ import annotations

import importlib

BENCHMARKS = {
    "training": "repro.bench.training",  # samples/s of repro train against a bare model.fit
    "steps": "repro.bench.steps",  # s a training batch: float32, mixed bfloat16, XLA (make bench-steps)
    "latency": "repro.bench.latency",  # ms per map of every runtime beside A* (make bench)
    "parity": "repro.bench.parity",  # the TFLite files against Keras (make parity)
    "scale": "repro.bench.scale",  # maps of any size (make bench-scale)
    "views": "repro.bench.views",  # symmetric views through windows (make bench-views)
    "int8": "repro.bench.int8",  # int8 against float32 by OP, one view and 8 chosen (make bench-int8)
    "npu": "repro.bench.npu",  # the int8 files through Arm's Vela for Ethos-U (make npu)
    "embedded": "repro.bench.embedded",  # the C walk of device/c against the Python one (make embedded)
    "mutation": "repro.bench.mutation",  # the rule modules' mutants the tests kill (make mutation)
}


def module(name: str):
    return importlib.import_module(BENCHMARKS[name])
