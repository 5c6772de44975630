"""--runtime auto's int8 rule (issue 67): a shipped model's own-size map from its int8 file on a
CPU with VNNI and no AMX, the float files elsewhere. Each test names the CPU it runs as."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from repro import api
from repro.core.cpu import CPUINFO_VARIABLE, read_cpu

CPUINFO = Path(__file__).parent / "cpuinfo"
EXPORT = Path(__file__).resolve().parents[1] / "export"


def as_cpu(monkeypatch, name: str) -> None:
    monkeypatch.setenv(CPUINFO_VARIABLE, str(CPUINFO / name))


@pytest.mark.parametrize(
    "flags, int8",
    [
        ("avx2 fma", False),  # Zen 2 and Zen 3: int8 no faster (results/latency_zen3.md)
        ("avx2 avx512f avx512bw", False),  # a Xeon without VNNI: slower (results/latency.md)
        ("avx2 avx512f avx512_vnni avx512_bf16", True),  # Zen 4 and 5 (results/latency_zen5.md)
        ("avx2 avx_vnni", True),  # VNNI on 256-bit vectors
        ("avx512f avx512_vnni avx512_bf16 amx_bf16 amx_tile amx_int8", False),  # AMX: not measured
    ],
)
def test_int8_is_planned_on_a_cpu_with_vnni_and_without_amx(flags, int8):
    cpu = read_cpu(f"model name\t: Some CPU\nflags\t\t: {flags}\n")
    assert api.int8_planning(cpu=cpu) is int8


def test_int8_is_not_planned_where_a_runtime_or_precision_is_asked_for_or_the_choice_is_off(monkeypatch):
    vnni = read_cpu("model name\t: Some CPU\nflags\t\t: avx2 avx512f avx512_vnni\n")
    assert api.int8_planning("auto", "auto", vnni)
    assert not api.int8_planning("litert", "auto", vnni)
    assert not api.int8_planning("openvino", "auto", vnni)
    assert not api.int8_planning("auto", "bf16", vnni)
    monkeypatch.setattr(api, "OURS", dataclasses.replace(api.OURS, int8_on_vnni=False))
    assert not api.int8_planning("auto", "auto", vnni)


def open_default(shape, **kwargs):
    predictor = api.open_model(shape=shape, **kwargs)
    return Path(predictor.path).name, predictor.precision


def test_auto_opens_the_int8_file_for_a_map_of_the_models_own_size_on_a_vnni_cpu(monkeypatch):
    as_cpu(monkeypatch, "with_bf16.txt")  # Zen 4: AVX-512 VNNI
    general = api.OURS.general_size
    assert open_default((general, general)) == (f"fcn_{general}_general_int8.tflite", "int8")
    assert open_default((15, 15), model="fcn_15") == ("fcn_15_int8.tflite", "int8")
    assert open_default((15, 15), model="fcn_15_multi") == ("fcn_15_multi_int8.tflite", "int8")
    # not its own size: int8 is measured there only, so the resizable float32 file as before
    assert open_default((15, 15))[0] == f"fcn_{general}_general_float32_resizable.tflite"
    assert open_default((12, 30), model="fcn_10")[0] == "fcn_10_float32_resizable.tflite"
    # a runtime asked for, or a file given by its path, runs as asked
    assert open_default((15, 15), model="fcn_15", runtime="litert") == ("fcn_15_float32.tflite", "f32")
    assert open_default((15, 15), model=str(EXPORT / "fcn_15_float32.tflite"), runtime="litert")[1] == "f32"


@pytest.mark.parametrize("cpuinfo", ["without_bf16.txt", "with_amx.txt"])
def test_auto_keeps_the_float_files_on_a_cpu_without_vnni_or_with_amx(monkeypatch, cpuinfo):
    from repro.core import openvino_runtime

    as_cpu(monkeypatch, cpuinfo)
    monkeypatch.setattr(openvino_runtime, "installed", lambda: False)  # LiteRT: no bf16 emulated here
    assert open_default((15, 15), model="fcn_15") == ("fcn_15_float32.tflite", "f32")
    general = api.OURS.general_size
    assert open_default((general, general))[0] == f"fcn_{general}_general_float32.tflite"


def test_a_plan_by_the_int8_rule_is_the_int8_files_plan(monkeypatch):
    from repro.data import dataset

    as_cpu(monkeypatch, "with_bf16.txt")
    data = dataset.build(15, 6, seed=5, workers=1)
    int8 = api.open_predictor(EXPORT / "fcn_15_int8.tflite")
    for grid, starts, goal in zip(data.maps, data.starts, data.goals, strict=True):
        start, goal = tuple(int(v) for v in starts[0]), tuple(int(v) for v in goal)
        chosen = api.plan(grid, [start], goal, model="fcn_15", symmetries=8)
        by_file = api.plan(grid, [start], goal, predictor=int8, symmetries=8)
        assert Path(chosen.model).name == "fcn_15_int8.tflite" and chosen.precision == "int8"
        assert [p.path for p in chosen.paths] == [p.path for p in by_file.paths]
        assert chosen.paths[0].path is not None
        assert np.array_equal(chosen.prediction, by_file.prediction)


def test_an_unknown_runtime_is_refused_in_the_apis_words():
    with pytest.raises(ValueError, match="runtime must be one of auto, litert, openvino"):
        api.open_model(shape=(15, 15), runtime="fast")
