"""OpenVINO beside LiteRT (issue 28): the same paths, the runtime rule, and one-line refusals."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest

from repro.core import openvino_runtime
from repro.files import InputError
from tests.conftest import ROOT

EXPORT = ROOT / "export"
needs_openvino = pytest.mark.skipif(
    not openvino_runtime.installed(), reason="openvino is not installed (the Makefile's .venv installs it)"
)


def plan_json(capsys, *extra) -> tuple[int, str, str]:
    from repro.__main__ import main

    argv = ["plan", "--map", str(ROOT / "tests" / "maps" / "rooms.txt"), "--start", "0,0", "--goal", "5,4"]
    code = main([*argv, *extra])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@needs_openvino
@pytest.mark.parametrize("variant", ["float32", "float32_resizable"])
def test_openvino_f32_gives_litert_paths_on_the_shipped_fcn_10(variant):
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPredictor
    from repro.data.dataset import test_split
    from repro.paper.evaluate import score_paths

    data = test_split(10, limit=60)
    x = encode_batch(data.maps, data.starts[:, :1], data.goals)
    file = EXPORT / f"fcn_10_{variant}.tflite"
    ours = openvino_runtime.OpenVINOPredictor(file, precision="f32")
    lite, vino = LiteRTPredictor(file)(x), ours(x)
    assert ours.precision == "f32" and np.abs(lite - vino).max() < 1e-4
    assert score_paths(data, vino, 1)["paths"] == score_paths(data, lite, 1)["paths"]


@needs_openvino
def test_the_int8_file_runs_as_it_is_and_near_litert():
    from repro.core.grid import encode_batch
    from repro.core.runtime import LiteRTPredictor
    from repro.data.dataset import test_split

    data = test_split(10, limit=10)
    x = encode_batch(data.maps, data.starts[:, :1], data.goals)
    file = EXPORT / "fcn_10_int8.tflite"
    ours = openvino_runtime.OpenVINOPredictor(file, precision="bf16")  # an int8 file ignores it
    # walk-score units on [0, 6]; a few int8 steps (0.005 each) of rounding apart
    assert ours.precision == "int8" and np.abs(ours(x) - LiteRTPredictor(file)(x)).max() < 0.3


@pytest.mark.parametrize(
    "installed, bf16, file, expected",
    [
        (True, True, "fcn_10_float32.tflite", "openvino"),
        (True, True, "fcn_10_float32_resizable.tflite", "openvino"),
        (True, True, "fcn_10_int8.tflite", "litert"),  # int8 stays on LiteRT
        (True, True, "fcn3d_10_float32_resizable.tflite", "litert"),  # OpenVINO reads no 3D file
        (True, False, "fcn_10_float32.tflite", "litert"),  # no bfloat16 units
        (False, True, "fcn_10_float32.tflite", "litert"),  # OpenVINO not installed
    ],
)
def test_auto_picks_openvino_bf16_only_for_a_float_file_on_a_cpu_with_bf16_units(
    monkeypatch, installed, bf16, file, expected
):
    from repro.api import choose_runtime

    monkeypatch.setattr(openvino_runtime, "installed", lambda: installed)
    monkeypatch.setattr(openvino_runtime, "cpu_has_bf16", lambda: bf16)
    assert choose_runtime("auto", EXPORT / file) == expected
    assert choose_runtime("litert", EXPORT / file) == "litert"


def test_a_missing_openvino_is_one_line_exit_2(monkeypatch, capsys):
    def missing():
        raise InputError(
            'the OpenVINO runtime is not installed: pip install "repro[openvino]" (or --runtime litert)'
        )

    monkeypatch.setattr(openvino_runtime, "_openvino", missing)
    code, out, err = plan_json(capsys, "--runtime", "openvino")
    assert code == 2 and out == "" and "OpenVINO runtime is not installed" in err
    assert len(err.strip().splitlines()) == 1


@needs_openvino
def test_bf16_is_refused_on_a_cpu_without_bf16_units(monkeypatch, capsys):
    monkeypatch.setattr(openvino_runtime, "cpu_has_bf16", lambda: False)
    code, out, err = plan_json(capsys, "--runtime", "openvino", "--precision", "bf16")
    assert code == 2 and out == "" and "needs a CPU with bfloat16 units" in err
    code, _, err = plan_json(capsys, "--runtime", "litert", "--precision", "f32")
    assert code == 2 and "--precision is OpenVINO's" in err


@needs_openvino
def test_plan_json_names_the_runtime_precision_and_file(capsys):
    code, out, _ = plan_json(capsys, "--runtime", "openvino", "--precision", "f32", "--json")
    record = json.loads(out)
    assert code in (0, 1) and record["runtime"] == "openvino" and record["precision"] == "f32"
    assert record["model"].endswith("fcn_20_general_float32_resizable.tflite")  # plan's default model
    _, out, _ = plan_json(capsys, "--runtime", "litert", "--json")
    assert json.loads(out)["runtime"] == "litert" and json.loads(out)["precision"] == "f32"


@pytest.mark.parametrize(
    "cpuinfo, bf16_units",
    [("with_bf16.txt", True), ("without_bf16.txt", False)],
)
def test_auto_reads_the_bfloat16_units_from_the_cpu_flags_it_is_given(monkeypatch, cpuinfo, bf16_units):
    from repro.api import choose_runtime
    from repro.core.cpu import CPUINFO_VARIABLE, read_cpu

    monkeypatch.setenv(CPUINFO_VARIABLE, str(Path(__file__).parent / "cpuinfo" / cpuinfo))
    monkeypatch.setattr(openvino_runtime, "installed", lambda: True)
    assert read_cpu().bfloat16_units is bf16_units and openvino_runtime.cpu_has_bf16() is bf16_units
    expected = "openvino" if bf16_units else "litert"
    assert choose_runtime("auto", EXPORT / "fcn_10_float32.tflite") == expected
    assert choose_runtime("auto", EXPORT / "fcn_10_int8.tflite") == "litert"


@pytest.mark.parametrize(
    "flags, bf16_units",
    [
        ("avx2 fma", False),
        ("avx512f avx512_vnni", False),
        ("avx512f avx512_bf16", True),
        ("amx_bf16 amx_tile", True),
    ],
)
def test_bfloat16_units_are_amx_or_avx512_bf16(flags, bf16_units):
    from repro.core.cpu import read_cpu

    assert read_cpu(f"model name\t: Some CPU\nflags\t\t: {flags}\n").bfloat16_units is bf16_units


def test_auto_keeps_bf16_only_as_long_as_the_parity_rows_meet_the_defaults_bar(monkeypatch):
    from repro.api import choose_runtime
    from repro.config import OURS

    text = (ROOT / "results" / "parity.md").read_text()
    rows = [line.split(" | ") for line in text.splitlines() if "| OpenVINO bf16 |" in line]
    if rows:  # measured on a CPU with bfloat16 units: the rule follows what they say
        assert OURS.openvino_bf16_default == all(row[-1].strip(" |") == "met" for row in rows)
    monkeypatch.setattr(openvino_runtime, "installed", lambda: True)
    monkeypatch.setattr(openvino_runtime, "cpu_has_bf16", lambda: True)
    import dataclasses

    import repro.api

    missed = dataclasses.replace(OURS, openvino_bf16_default=False)  # rows missed: f32 on LiteRT
    monkeypatch.setattr(repro.api, "OURS", missed)
    monkeypatch.setattr(openvino_runtime, "OURS", missed)
    assert choose_runtime("auto", EXPORT / "fcn_10_float32.tflite") == "litert"
    assert openvino_runtime.choose_precision("auto", int8_file=False) == "f32"


def test_a_3d_file_openvino_cannot_read_is_one_line_exit_2(capsys):
    # OpenVINO's TFLite frontend has no CONV_3D_TRANSPOSE, the 3D network's head
    from repro.__main__ import main

    pytest.importorskip("openvino")
    model = EXPORT / "fcn3d_10_float32_resizable.tflite"
    args = ["plan", "--map", "x", "--start", "0,0,0", "--goal", "1,1,1", "--runtime", "openvino"]
    grid = np.zeros((4, 4, 4), np.uint8)
    with tempfile.TemporaryDirectory() as folder:
        np.save(Path(folder) / "cube.npy", grid)
        args[2] = str(Path(folder) / "cube.npy")
        assert main([*args, "--model", str(model)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "OpenVINO cannot read" in err and "--runtime litert" in err
