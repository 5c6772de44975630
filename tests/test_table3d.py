"""The 3D table (issue 56): scored with an oracle predictor, and said plainly when no model ships."""

from __future__ import annotations

import json

import numpy as np

from repro.core.grid import encode_batch
from repro.core.predictor import FunctionPredictor
from repro.data import dataset
from repro.paper.report import merged_3d
from repro.paper.three_d import evaluate_3d, evaluate_size, table_3d
from tests.oracle import oracle3d


def test_an_oracle_scores_100_and_a_blank_output_scores_nothing():
    data = dataset.build(6, 12, seed=7, workers=1, dims=3)
    oracle = {m.tobytes(): p for m, p in zip(data.maps, data.paths[:, 0])}

    def perfect(x):
        return np.stack([oracle[m[..., 0].astype(np.uint8).tobytes()] for m in x]).astype(np.float32)

    summary = evaluate_size(FunctionPredictor(perfect), data)
    assert summary["paths"] == 12 and summary["sr"] == 100.0 and summary["op"] == 100.0
    assert "views" not in summary  # no maps asked of the chosen reading
    assert summary["within_10"] == 100.0 and summary["astar_ms"] > 0
    blank = evaluate_size(FunctionPredictor(lambda x: np.zeros(x.shape[:-1], np.float32)), data)
    assert blank["found"] == 0 and blank["sr"] == 0.0


def test_the_chosen_reading_scores_what_view_0_alone_misses_on_the_first_maps_and_shares_its_pass():
    data = dataset.build(6, 12, seed=7, workers=1, dims=3)
    calls = []

    def blind(x):  # answers only where its view's start lies right of its goal
        calls.append(len(x))
        return oracle3d(x, when=lambda s, g: s[2] > g[2])

    summary = evaluate_size(FunctionPredictor(blind), data, chosen_maps=8, also_cleaned=True)
    right = data.starts[:, 0, 2] > data.goals[:, 2]
    assert summary["found"] == right.sum()  # one view: the maps it can see
    chosen = summary["views"]
    assert chosen["paths"] == 8 and chosen["symmetries"] == 8 and chosen["reading"] == "best"
    assert chosen["sr"] == 100.0 and chosen["op"] == 100.0 and chosen["within_10"] == 100.0
    # view 0 of each chosen plan is the one-view pass: 12 maps + 8 batches of the other views,
    # and the cleaned readings make none of their own
    assert calls.count(1) == 12 and set(calls) <= {1, 7} and len(calls) <= 12 + 8
    assert summary["cleaned"]["views"]["within_10"] == 100.0
    assert 1.0 <= chosen["passes"] <= 2.0 and chosen["fcn_ms"] > 0
    table = table_3d({"model": "m", "columns": {"6": summary}})
    assert (
        "| 8 views chosen: SR % | 100.0 |" in table
        and "| 8 views chosen: maps (the first of the above) | 8 |" in table
    )


def test_the_authors_clean_up_reaches_both_readings_and_shortens_a_noisy_walk():
    from repro.core.grid import path_length
    from tests.oracle import walk_oracle

    data = dataset.build(6, 12, seed=7, workers=1, dims=3)

    def noisy(x):  # each view's path faint under noise (fixed by the view): the walk loops, zig-zags
        noise = [np.random.default_rng(list(v.astype(np.uint8).tobytes())).random(v.shape[:-1]) for v in x]
        return (0.3 * oracle3d(x) + np.stack(noise)).astype(np.float32)

    def within_10(cleanup):  # independently: the tests' own walk on each map as it is
        lengths = []
        for grid, start, goal, best in zip(data.maps, data.starts, data.goals, data.lengths[:, 0]):
            output = noisy(encode_batch(grid[None], start[None], goal[None]))[0]
            path = walk_oracle(output, grid, tuple(start[0]), tuple(goal), cleanup=cleanup)
            lengths.append(path_length(path) <= 1.1 * best + 1e-9)
        return 100.0 * np.mean(lengths)

    # the planner's branch on one view (8 averaged would wash the noise out): the same walks
    plain = evaluate_size(FunctionPredictor(noisy), data, chosen_maps=12, symmetries=1)
    cleaned = evaluate_size(FunctionPredictor(noisy), data, chosen_maps=12, symmetries=1, cleanup="path")
    assert plain["sr"] == cleaned["sr"] == 100.0 and cleaned["cleanup"] == "path"
    assert plain["within_10"] == within_10(False) < cleaned["within_10"] == within_10(True)
    assert plain["views"]["within_10"] == plain["within_10"]
    assert cleaned["views"]["within_10"] == cleaned["within_10"]
    # the table's cleaned rows: both readings again, from the same passes
    both = evaluate_size(FunctionPredictor(noisy), data, chosen_maps=12, symmetries=1, also_cleaned=True)
    assert both["within_10"] == plain["within_10"] and both["cleaned"]["within_10"] == cleaned["within_10"]
    assert both["cleaned"]["views"]["op"] == cleaned["views"]["op"]
    table = table_3d({"model": "m", "columns": {"6": both, "8": plain}})
    assert f"| the authors' clean-up, one view: OP % | {cleaned['op']:.1f} | - |" in table


def test_without_a_shipped_3d_model_the_table_says_so(tmp_path):
    results = evaluate_3d(tmp_path, (10,))
    assert "not shipped" in results["missing"]
    assert table_3d(merged_3d({"three_d": results})).startswith("No 3D table: fcn3d_10 is not shipped")


def test_make_paper_and_make_beyond_columns_join_in_one_table():
    column = {
        "paths": 2000,
        "sr": 99.5,
        "op": 90.0,
        "lr": 1.05,
        "within_10": 99.7,
        "astar_ms": 9.0,
        "fcn_ms": 3.0,
    }
    merged = merged_3d(
        {
            "three_d": {"model": "m", "columns": {"10": column}},
            "three_d_beyond": {"model": "m", "columns": {"15": column}},
        }
    )
    table = table_3d(merged)
    assert "10x10x10" in table and "15x15x15" in table and table.index("10x10x10") < table.index("15x15x15")


def test_the_table_modules_load_without_tensorflow():
    # issue 55: scoring imported TensorFlow at module level, 12 s before any table was rendered
    import subprocess
    import sys

    code = "import sys, repro.paper.scoring, repro.paper.report; print('tensorflow' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.stdout.strip() == "False", done.stderr[-500:]


def test_an_interrupted_job_reads_its_scored_3d_columns_back(tmp_path, monkeypatch):
    from repro.core import runtime
    from repro.paper import three_d
    from repro.paper.cells import CellStore

    shipped = tmp_path / "fcn3d_10_float32_resizable.tflite"
    shipped.write_bytes(b"a model")
    calls = []

    def opened(path, num_threads):
        return FunctionPredictor(lambda x: calls.append(len(x)) or oracle3d(x))

    monkeypatch.setattr(runtime, "LiteRTPredictor", opened)
    first = three_d.evaluate_3d(tmp_path, (10,), limit=3, cells=CellStore(tmp_path / "cells"))
    scored = len(calls)
    assert scored >= 3 and first["columns"]["10"]["sr"] == 100.0
    again = CellStore(tmp_path / "cells")
    read = three_d.evaluate_3d(tmp_path, (10,), limit=3, cells=again)
    assert json.dumps(read, default=float) == json.dumps(first, default=float)  # NaN LR: all optimal
    assert len(calls) == scored and again.read_back == 1  # nothing predicted twice


def test_the_headline_block_gains_the_3d_rows_once_a_3d_model_is_scored():
    from repro.paper.faithful import rows_3d

    assert rows_3d({"three_d": {"missing": "not shipped"}}) == []
    column = {"paths": 2000, "sr": 100.0, "op": 60.0, "within_10": 81.0}
    column["views"] = {"paths": 500, "sr": 100.0, "op": 83.0, "within_10": 99.6}
    rows = rows_3d({"three_d": {"model": "fcn3d_10_float32_resizable.tflite", "columns": {"10": column}}})
    assert [r[1] for r in rows] == [2000, 500] and [r[4] for r in rows] == ["60.0", "83.0"]
    assert rows[0][0].startswith(
        "fcn3d_10, its own 10x10x10 test maps, one view; within 10% of the optimum: 81.0%"
    )
    assert "99.6%" in rows[1][0] and "8 views" in rows[1][0] and rows[1][3] == "-"
    column["cleaned"] = {
        "op": 70.0,
        "within_10": 91.0,
        "views": {"paths": 500, "sr": 100.0, "op": 94.0, "within_10": 99.8},
    }
    rows = rows_3d({"three_d": {"model": "fcn3d_10.keras", "columns": {"10": column}}})
    assert len(rows) == 3 and rows[2][4] == "94.0" and "clean-up" in rows[2][0] and "99.8%" in rows[2][0]


def test_a_part_that_scores_no_3d_size_is_not_stale_when_a_3d_model_ships(tmp_path, monkeypatch):
    from repro.paper import job, three_d

    (tmp_path / "MANIFEST.json").write_text(
        json.dumps(
            {
                "models": {
                    "fcn_10": {"files": {"fcn_10.keras": "a"}},
                    "fcn3d_10": {"files": {"fcn3d_10.keras": "b"}},
                }
            }
        )
    )
    before = {"fcn_10": {"fcn_10.keras": "a"}}
    saved = {"scored_files": {"paper": before, "beyond": before}}
    monkeypatch.setattr(three_d, "SIZES_BEYOND", ())
    assert job.stale_parts(saved, tmp_path)[1] == {"paper": ["fcn3d_10"]}  # make paper scores 10^3
    monkeypatch.setattr(three_d, "SIZES_BEYOND", (15, 20))
    assert job.stale_parts(saved, tmp_path)[1] == {"paper": ["fcn3d_10"], "beyond": ["fcn3d_10"]}


def test_a_size_scores_at_most_its_cap_of_test_maps(tmp_path, monkeypatch):
    from repro.core import runtime
    from repro.paper import three_d

    (tmp_path / "fcn3d_10_float32_resizable.tflite").write_bytes(b"a model")
    monkeypatch.setattr(runtime, "LiteRTPredictor", lambda path, num_threads: FunctionPredictor(oracle3d))
    monkeypatch.setattr(three_d, "MAPS", {10: 2})
    monkeypatch.setattr(three_d, "CHOSEN_MAPS", {})
    assert three_d.evaluate_3d(tmp_path, (10,), limit=3)["columns"]["10"]["paths"] == 2
    assert three_d.evaluate_3d(tmp_path, (10,), limit=1)["columns"]["10"]["paths"] == 1
