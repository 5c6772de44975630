"""The best of five run by run (``repro runs``, ``repro.paper.runs``): section 2.3's runs scored."""

from __future__ import annotations

import json

import numpy as np
import pytest

from repro.files import InputError, sha256_file
from tests.conftest import ROOT

SHIPPED = ROOT / "export" / "fcn_10_released.keras"
MAPS = 12  # the first maps of the authors' 10x10 figure set: enough to tell two networks apart


def fake_runs(out):
    """run 0: the shipped model's weights, finished; run 1: a seeded untrained network, unfinished
    but with the better validation accuracy (an unfinished run is never the one shipped)."""
    from repro.files import atomic_write_json
    from repro.nn.model import build_model, load_model
    from repro.nn.record import BEST_WEIGHTS, new_state, save_best_weights
    from repro.nn.train import set_seed

    for run, model, finished, accuracy in ((0, None, True, 0.95), (1, "fresh", False, 0.99)):
        run_dir = out / f"run_{run}"
        run_dir.mkdir(parents=True)
        if model is None:
            network = load_model(SHIPPED)
        else:
            set_seed(5)
            network = build_model()
        save_best_weights(network, run_dir / BEST_WEIGHTS)
        state = new_state(run, run, "float32", "digest")
        state.update(
            epoch=30 + run,
            best_epoch=20 + run,
            best_val_accuracy=accuracy,
            finished=finished,
            seconds=7200.0,
            stopped_by="early stopping" if finished else None,
        )
        if not finished:  # its epochs name their CPU; run 0's history predates that record
            state["history"] = [{"epoch": e, "cpu": "Some CPU (AVX2)"} for e in range(1, 32)]
        atomic_write_json(run_dir / "state.json", state)
    return out


def test_each_run_is_scored_by_its_own_weights_and_the_best_finished_one_is_shipped(tmp_path):
    from repro.nn.model import load_model
    from repro.nn.predict import keras_predictor
    from repro.paper import evaluate
    from repro.paper.authors10 import figure_maps
    from repro.paper.runs import runs_table, score_runs

    # run 0 is the shipped model's training: its targets' rule is the one its manifest records
    rule = json.loads((ROOT / "export" / "MANIFEST.json").read_text())["models"]["fcn_10_released"][
        "tie_break"
    ]
    runs = fake_runs(tmp_path / "fcn_10_released")
    scored = score_runs(runs, limit=MAPS, tie_break=rule, beside=("fcn_10_released",))
    # run 0 carries the shipped weights: its scores are the shipped model's, scored the other way
    data = figure_maps(MAPS)[0]
    shipped = evaluate.evaluate_single(keras_predictor(load_model(SHIPPED)), data)["summary"]
    first, second = scored["runs"]
    assert scored["maps"] == MAPS and scored["name"] == "fcn_10_released"
    assert first["op"] == pytest.approx(shipped["op"]) and first["sr"] == pytest.approx(shipped["sr"])
    # an untrained network finds next to nothing: its row is its own
    assert second["sr"] < first["sr"]
    assert scored["best_run"] == 0  # run 1's accuracy is higher, but it has not finished
    cleaned = evaluate.evaluate_single(keras_predictor(load_model(SHIPPED)), data, cleanup=True)["summary"]
    assert first["op_cleanup"] == pytest.approx(cleaned["op"]) and scored["tie_break"] == rule
    assert 0 <= first["agreement"] <= 100 and first["tied_maps"] > 0 and first["uncertain"] >= 0
    # beside them, the shipped file scored the same way equals run 0, which holds its weights
    authors_row, beside = scored["references"]
    keys = ("sr", "op", "op_cleanup", "op_views", "agreement", "uncertain", "level")
    assert beside["label"] == "fcn_10_released" and all(beside[k] == pytest.approx(first[k]) for k in keys)
    assert authors_row["tie_break"] == "authors" and "op_views" not in authors_row
    assert authors_row["level"] > 1.0  # the authors' output ends in a batch norm: above 1 on its path
    table = runs_table(scored)
    assert "| *beside: fcn_10_released* | - |" in table
    assert "**0 (0), best**" in table and "31 (21), running" in table and "2.0 h, float32" in table
    # shipped only where a manifest ships that run of that dataset
    manifest = {"fcn_10_released": {"dataset_sha256": scored["dataset_sha256"], "best_run": 0}}
    assert "**0 (0), shipped as fcn_10_released**" in runs_table(scored, manifest)
    other = {"fcn_10_released": {"dataset_sha256": "another set", "best_run": 0}}
    assert "**0 (0), best**" in runs_table(scored, other)
    # the beside row keeps the file it scored: once another is shipped under its name, it says so
    assert beside["sha256"] == sha256_file(SHIPPED) and "| *beside: fcn_10_released* |" in runs_table(
        scored, other
    )
    replaced = {"fcn_10_released": {**other["fcn_10_released"], "files": {"fcn_10_released.keras": "0" * 64}}}
    label = f"fcn_10_released as shipped before ({rule} tie-break, sha256 {beside['sha256'][:8]})"
    assert f"| *beside: {label}* |" in runs_table(scored, replaced)
    assert "| 2.0 h, float32 | not recorded |" in table and "| 2.0 h, float32 | Some CPU (AVX2) |" in table


@pytest.mark.parametrize("rule, other", [("ours", "authors"), ("authors", "ours")])
def test_a_network_that_draws_its_rules_paths_copies_it_on_every_tied_map(rule, other):
    from repro.core.astar import astar
    from repro.core.grid import path_map
    from repro.paper.authors10 import figure_maps
    from repro.paper.runs import target_agreement

    data = figure_maps(40)[0]
    perfect = np.stack(
        [
            path_map(m.shape, astar(m, tuple(s[0]), tuple(g), tie_break=rule)).astype(np.float32)
            for m, s, g in zip(data.maps, data.starts, data.goals)
        ]
    )
    own = target_agreement(data, perfect, rule)
    assert own["agreement"] == 100.0 and own["uncertain"] == 0.0 and own["tied_maps"] > 20
    assert own["level"] == 1.0
    assert target_agreement(data, perfect, other)["agreement"] < 60  # the rules differ on most tied maps
    # The paper's net: sure path cells near 0.9 (its last dropout), so 0.89 is sure, not unsure.
    plateau = target_agreement(data, 0.89 * perfect, rule)
    assert plateau["uncertain"] == 0.0 and plateau["level"] == pytest.approx(0.89)
    # one cell beside each path at half the level: one unsure cell a map
    unsure = 0.89 * perfect
    for output, grid in zip(unsure, data.maps):
        free = np.argwhere((grid == 0) & (output == 0))
        output[tuple(free[0])] = 0.445
    assert target_agreement(data, unsure, rule)["uncertain"] == 1.0


def test_beside_names_only_a_shipped_model(tmp_path):
    from repro.paper.runs import score_runs

    with pytest.raises(InputError, match="--beside fcn_99: no such shipped model"):
        score_runs(fake_runs(tmp_path / "fcn_10_released"), limit=MAPS, beside=("fcn_99",))


def test_make_paper_tables_carry_every_runs_record_left_in_results(tmp_path):
    from repro.paper.job import write_tables

    record = {
        "name": "fcn_10_released",
        "maps": 2000,
        "views": 8,
        "best_run": 1,
        "runs": [
            {
                "run": r,
                "seed": r,
                "epochs": 60 + r,
                "best_epoch": 50 + r,
                "best_val_accuracy": acc,
                "finished": True,
                "stopped_by": "early stopping",
                "hours": 5.0,
                "precision": "float32",
                "adopted": False,
                "sr": 100.0,
                "op": op,
                "op_views": 98.0,
                "sr_views": 100.0,
            }
            for r, acc, op in ((0, 0.990, 95.0), (1, 0.991, 96.5))
        ],
    }
    # make paper's committed results, drawn again with a runs record beside them
    (tmp_path / "results.json").write_text((ROOT / "results" / "results.json").read_text())
    (tmp_path / "runs_fcn_10_released.json").write_text(json.dumps(record))
    write_tables(tmp_path)
    text = (tmp_path / "tables.md").read_text()
    assert "## fcn_10_released, run by run (2 of section 2.3's 5 runs finished)" in text
    assert "from 95.00 to 96.50 (mean 95.75), a spread of 1.50 points" in text and "**1 (1), best**" in text


def _scored_manifest(tmp_path):
    """The manifest as make paper scored it (one best-of-one model), and an empty models folder."""
    record = {"best_of_runs": 1, "epochs": {"0": 63}, "files": {"fcn_10_released.keras": "aa"}}
    models = tmp_path / "models"
    models.mkdir()
    return {"fcn_10_released": record}, models, record


def test_tables_only_shows_the_manifest_record_now_where_the_scored_files_are_unchanged(tmp_path):
    from repro.paper.job import current_manifest

    scored, models, record = _scored_manifest(tmp_path)
    now = {**record, "best_of_runs": 5, "epochs": {"0": 63, "1": 79}}
    (models / "MANIFEST.json").write_text(json.dumps({"models": {"fcn_10_released": now}}))
    assert current_manifest(scored, models, tmp_path / "results.json") == {"fcn_10_released": now}
    assert current_manifest(scored, tmp_path / "nowhere", tmp_path) == scored  # no manifest: as scored


@pytest.mark.parametrize("change", ["a file", "a model added"])
def test_tables_only_refuses_when_a_shipped_file_changed_since_it_was_scored(tmp_path, change):
    from repro.paper.job import current_manifest

    scored, models, record = _scored_manifest(tmp_path)
    if change == "a file":
        now = {"fcn_10_released": {**record, "files": {"fcn_10_released.keras": "bb"}}}
    else:
        now = {"fcn_10_released": record, "fcn_20_released": record}
    (models / "MANIFEST.json").write_text(json.dumps({"models": now}))
    stale = "fcn_10_released" if change == "a file" else "fcn_20_released"
    with pytest.raises(InputError, match=f"^{stale} in .*make paper"):
        current_manifest(scored, models, tmp_path / "results.json")


def test_a_variant_added_since_the_scoring_leaves_the_tables_current_and_one_removed_does_not(tmp_path):
    from repro.paper.job import current_manifest, stale_parts

    scored, models, record = _scored_manifest(tmp_path)  # fcn_10_released.keras "aa"
    added = {**record, "files": {**record["files"], "fcn_10_released_int8_resizable.tflite": "ee"}}
    (models / "MANIFEST.json").write_text(json.dumps({"models": {"fcn_10_released": added}}))
    saved = {"manifest": scored, "scored_files": {"paper": networks_of(scored)}}
    assert current_manifest(scored, models, tmp_path / "results.json") == {"fcn_10_released": added}
    assert stale_parts(saved, models)[1] == {}
    removed = {**record, "files": {}}
    (models / "MANIFEST.json").write_text(json.dumps({"models": {"fcn_10_released": removed}}))
    assert stale_parts(saved, models)[1] == {"paper": ["fcn_10_released"]}
    with pytest.raises(InputError, match="^fcn_10_released in .*make paper"):
        current_manifest(scored, models, tmp_path / "results.json")


def test_tables_only_lists_a_shipped_general_model_as_no_table_of_the_paper_scores_it(tmp_path):
    from repro.paper.job import current_manifest

    scored, models, record = _scored_manifest(tmp_path)
    general = {**record, "files": {"fcn_20_general.keras": "cc"}}
    now = {"fcn_10_released": record, "fcn_20_general": general}
    (models / "MANIFEST.json").write_text(json.dumps({"models": now}))
    assert current_manifest(scored, models, tmp_path / "results.json") == now
    now["fcn_20_general"] = {**general, "files": {"fcn_20_general.keras": "dd"}}  # shipped again
    (models / "MANIFEST.json").write_text(json.dumps({"models": now}))
    assert current_manifest(scored, models, tmp_path / "results.json") == now


def test_runs_of_a_folder_without_runs_is_one_line_and_exit_2(tmp_path, capsys):
    from repro.cli import main

    assert main(["runs", "--run", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "holds no run with best.weights.npz" in err
    assert not np.any([p.name.startswith("runs_") for p in tmp_path.iterdir()])


def test_the_papers_ten_by_ten_number_is_read_both_ways_against_its_97_5():
    from repro.paper.faithful import faithful_table

    rows = {
        "fcn_10_released": {"paths": 1000, "sr": 100.0, "op": 94.6, "lr": 1.1},
        "fcn_10_released + clean-up": {"paths": 1000, "sr": 100.0, "op": 95.6, "lr": 1.07},
        "fcn_10": {"paths": 1000, "sr": 99.7, "op": 88.8, "lr": 1.13},
    }
    lines = faithful_table({"rows": rows}).splitlines()
    assert len(lines) == 4  # a header, its rule, and the two readings of the faithful model alone
    assert lines[2].startswith("| the paper's text (the walk alone") and "| 94.6 | 97.5 | -2.9 |" in lines[2]
    assert (
        lines[3].startswith("| the authors' release (the walk, then") and "| 95.6 | 97.5 | -1.9 |" in lines[3]
    )
    # a model that finds no path has no OP, and so no gap (an untrained stand-in in a test)
    rows["fcn_10_released"] = {"paths": 4, "sr": 0.0, "op": None, "lr": None}
    assert "| - | 97.5 | - |" in faithful_table({"rows": rows}).splitlines()[2]


def test_a_part_scored_before_a_ship_is_named_stale(tmp_path):
    from repro.paper.job import stale_parts

    scored, models, record = _scored_manifest(tmp_path)  # fcn_10_released.keras "aa"
    shipped = {**record, "files": {"fcn_10_released.keras": "bb", "fcn_10_released_int8.json": "x"}}
    (models / "MANIFEST.json").write_text(json.dumps({"models": {"fcn_10_released": shipped}}))
    # make paper scored the new file, make beyond the one before
    saved = {
        "manifest": {"fcn_10_released": shipped},
        "scored_files": {
            "paper": {"fcn_10_released": {"fcn_10_released.keras": "bb"}},
            "beyond": networks_of(scored),
        },
    }
    assert stale_parts(saved, models)[1] == {"beyond": ["fcn_10_released"]}
    # a results file from before the per-part record: every part it timed read as its manifest's
    legacy = {"manifest": scored, "timing": {"paper": {}, "beyond": {}}}
    recorded, stale = stale_parts(legacy, models)
    assert set(recorded) == {"paper", "beyond"} and stale == {
        "paper": ["fcn_10_released"],
        "beyond": ["fcn_10_released"],
    }
    assert stale_parts(legacy, tmp_path / "nowhere")[1] == {}  # no manifest: nothing to compare


def networks_of(manifest: dict) -> dict:
    """A manifest's model files and their sha256, by model (the sidecar JSON files aside)."""
    return {
        name: {f: d for f, d in entry["files"].items() if not f.endswith(".json")}
        for name, entry in manifest.items()
    }


def test_make_paper_alone_after_a_ship_warns_that_the_beyond_tables_are_stale_and_tables_only_refuses(
    tmp_path, capsys
):
    from repro.paper.job import write_tables

    results = json.loads((ROOT / "results" / "results.json").read_text())
    manifest = json.loads((ROOT / "export" / "MANIFEST.json").read_text())
    models = tmp_path / "models"
    models.mkdir()
    (models / "MANIFEST.json").write_text(json.dumps(manifest))
    before = json.loads(json.dumps(networks_of(manifest["models"])))
    before["fcn_10_released"]["fcn_10_released.keras"] = "0" * 64  # the file shipped before
    results["scored_files"] = {"paper": networks_of(manifest["models"]), "beyond": before}
    (tmp_path / "results.json").write_text(json.dumps(results))
    with pytest.raises(InputError, match="^the tables of make beyond .* fcn_10_released: run `make beyond`$"):
        write_tables(tmp_path, models_dir=models)
    write_tables(tmp_path, models_dir=models, refuse_stale=False)
    assert (
        "warning: the tables of make beyond were scored with other files of fcn_10_released"
        in capsys.readouterr().err
    )
    assert (tmp_path / "tables.md").is_file()


def test_the_committed_tables_were_scored_with_the_shipped_files():
    from repro.files import read_json
    from repro.paper.job import stale_parts

    saved = read_json(ROOT / "results" / "results.json", "results")
    recorded, stale = stale_parts(saved, ROOT / "export")
    assert set(recorded) == {"paper", "beyond"} and stale == {}


def test_the_spread_waits_for_two_finished_runs_and_says_how_many_there_are():
    from repro.paper.runs import spread

    def run(op, finished=True):
        return {"op": op, "finished": finished}

    assert spread({"runs": [run(95.7, finished=False)]}) == "0 runs finished; no spread yet."
    assert spread({"runs": [run(95.7)]}) == "1 run finished; no spread yet."
    assert "from 94.87 to 96.40 (mean 95.64), a spread of 1.53 points" in spread(
        {"runs": [run(96.4), run(94.87)]}
    )
