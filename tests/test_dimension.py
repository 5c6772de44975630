"""A model of the other dimension (issue 65): one line before any pass, naming the model's
dimension and the map's, in every runtime; exit 2 in the CLI."""

from __future__ import annotations

import numpy as np
import pytest

from repro.core.planner import Planner
from repro.files import InputError
from tests.conftest import ROOT
from tests.plan_cli import run

EXPORT = ROOT / "export"
FLAT, TALL = np.zeros((6, 6), np.uint8), np.zeros((5, 5, 5), np.uint8)


def opened(name: str, runtime: str):
    from repro.api import open_predictor

    return open_predictor(EXPORT / name, runtime=runtime)


@pytest.mark.parametrize("runtime", ["litert", "keras"])
def test_a_3d_model_on_a_2d_map_and_a_2d_model_on_a_3d_map_are_one_line(runtime):
    suffix = ".keras" if runtime == "keras" else "_float32_resizable.tflite"
    three, two = opened(f"fcn3d_10{suffix}", runtime), opened(f"fcn_10{suffix}", runtime)
    assert (three.dims, two.dims) == (3, 2)
    with pytest.raises(InputError, match=r"plans 3D maps \(z, row, col\), and this map is 2D \(6, 6\)"):
        Planner(three).plan(FLAT, [(0, 0)], (5, 5))
    with pytest.raises(InputError, match=r"plans 2D maps \(row, col\), and this map is 3D \(5, 5, 5\)"):
        Planner(two).plan(TALL, [(0, 0, 0)], (4, 4, 4))


def test_openvino_and_tflm_know_their_dimension():
    pytest.importorskip("openvino", reason="the openvino extra")
    assert opened("fcn_20_float32_resizable.tflite", "openvino").dims == 2
    pytest.importorskip("tflite_micro", reason="the micro extra")
    from repro.core.micro import MicroPredictor

    assert MicroPredictor(EXPORT / "fcn_10_int8.tflite").dims == 2


def test_the_cli_says_it_in_one_line_with_exit_2(tmp_path, capsys):
    (tmp_path / "m.txt").write_text("....\n....\n....\n....\n")
    code, _, err = run(
        capsys, "--map", str(tmp_path / "m.txt"), "--start", "0,0", "--goal", "3,3", "--model", "fcn3d_10"
    )
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "plans 3D maps" in lines[0] and "fcn_20_general" in lines[0]
