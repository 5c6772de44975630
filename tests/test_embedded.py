"""The walk in C for a device (``device/c``, issue 67): the same path as the Python walk
(``repro.core.reconstruct``) on the same int8 outputs, with and without the clean-up."""

from __future__ import annotations

import numpy as np
import pytest

from repro.bench import embedded

pytestmark = pytest.mark.skipif(embedded.compiler() is None, reason="needs a C compiler (cc or gcc)")


def test_the_c_walk_draws_the_python_walks_path_on_every_map(tmp_path):
    binary = embedded.build(tmp_path)
    from repro.data.dataset import test_split

    for n in embedded.SIZES:
        data = test_split(n, limit=60)
        row = embedded.compare(
            binary,
            embedded.SOURCES.parents[1] / "export" / f"fcn_{n}_int8.tflite",
            data.maps,
            data.starts,
            data.goals,
        )
        assert row["same"] == row["same_cleaned"] == 60 and row["found_same"] >= 55, (n, row)


def test_the_c_walk_on_a_hand_drawn_output_and_its_corner_rules(tmp_path):
    binary = embedded.build(tmp_path)
    grid = np.zeros((1, 3, 3), np.uint8)
    grid[0, 0, 1] = grid[0, 1, 0] = 1  # the squeeze from (0, 0) to (1, 1)
    output = np.zeros((1, 3, 3), np.int8)
    output[0, 1, 1] = output[0, 2, 2] = 100
    pairs = [((0, 0), (2, 2))]
    # the paper's rule refuses only the squeeze: no way out of (0, 0) at all here
    assert embedded.c_paths(binary, grid, output, 0, pairs, cleanup=False) == [None]
    grid[0, 0, 1] = 0  # one side free: the paper's rule takes the diagonal, no corner cutting does not
    assert embedded.c_paths(binary, grid, output, 0, pairs, cleanup=False) == [[(0, 0), (1, 1), (2, 2)]]
    none = embedded.c_paths(binary, grid, output, 0, pairs, cleanup=False, corner_rule=1)
    assert none != [[(0, 0), (1, 1), (2, 2)]]


def test_vela_compiles_every_operator_of_an_int8_file_for_the_npu(tmp_path):
    pytest.importorskip("ethosu.vela", reason="Arm's Vela is the npu extra (make npu installs it)")
    from repro.bench.npu import CONFIGS, compile_file

    row = compile_file(embedded.SOURCES.parents[1] / "export" / "fcn_10_int8.tflite", CONFIGS[0], tmp_path)
    assert row["npu_ops"] > 0 and row["cpu_ops"] == 0  # the whole network on the NPU
    assert row["sram_kib"] > 0 and row["ms"] > 0 and abs(row["per_second"] * row["ms"] / 1000 - 1) < 0.01


def test_the_c_walk_on_emulated_cortex_m_boards_draws_the_same_paths_in_under_8_kb(tmp_path):
    from repro.bench import cortex_m
    from repro.data.dataset import test_split

    why = cortex_m.missing()
    if why is not None:
        pytest.skip(f"the Cortex-M part {why}")
    data = test_split(10, limit=12)
    model = embedded.SOURCES.parents[1] / "export" / "fcn_10_int8.tflite"
    for target in cortex_m.TARGETS:
        image, size = cortex_m.build(tmp_path, target)
        assert 0 < size["library"]["flash"] < 8 * 1024 and size["library"]["ram"] == 0  # issue 67's bound
        row = embedded.compare(
            cortex_m.runner(image, target, tmp_path), model, data.maps, data.starts, data.goals
        )
        assert row["same"] == row["same_cleaned"] == 12, (target, row)
