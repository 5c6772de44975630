"""The extra tables of ``make paper`` (issue 7's released-style comparison, section 4's proposals).

They only appear once their models are shipped, so without this test a broken table would first
show up after hours of training. Untrained models stand in: the plumbing, not the numbers, is
what is checked here.
"""

from __future__ import annotations

import json


def test_paper_job_adds_released_and_beyond_tables_when_their_models_exist(tmp_path):
    from repro.config import PaperConfig
    from repro.nn.model import build_model
    from repro.paper.job import run_paper
    from repro.paper.report import BEGIN, END

    models = tmp_path / "export"
    models.mkdir()
    model = build_model(PaperConfig(conv_layers=2, filters=8))  # the tables' wiring, not a model's quality
    shipped = ["fcn_10", "fcn_10_released", "fcn_15", "fcn_15_released"]
    for name in shipped + ["fcn_15_multi", "fcn_15_multi_released"]:
        model.save(models / f"{name}.keras")
    reproduction = tmp_path / "REPRODUCTION.md"
    reproduction.write_text(f"# Prose stays\n\n{BEGIN}\nold numbers\n{END}\n\nMore prose.\n")

    paper = run_paper(models, tmp_path / "results", limit=4, reproduction=reproduction, parts=("paper",))
    assert "views" not in paper and "released_comparison" not in paper  # make paper: the paper's alone
    results = run_paper(models, tmp_path / "results", limit=4, reproduction=reproduction, parts=("beyond",))
    kept = results["single"]["10"]["10"]  # make beyond keeps make paper's results (read back as JSON)
    assert (
        kept["paths"] == paper["single"][10][10]["paths"]
        and kept["found"] == paper["single"][10][10]["found"]
    )

    released = results["released_comparison"]
    assert set(released["single"]) == {"fcn_10", "fcn_10_released", "fcn_15", "fcn_15_released"}
    assert set(released["single"]["fcn_10_released"]) == {"text", "released-style"}
    assert released["single"]["fcn_10"]["released-style"]["paths"] == 4
    # Only the 15x15 models meet the multi-path sets.
    assert set(released["multi"]) == {"fcn_15", "fcn_15_released"}

    from repro.paper.authors10 import AUTHORS_NETWORK

    ten = results["authors_10"]
    assert ten["rows"][AUTHORS_NETWORK]["paths"] == 4 and ten["rows"]["fcn_15_multi + clean-up"]["paths"] == 4
    # Untrained models on 4 maps may find no path at all: then no model is best.
    assert AUTHORS_NETWORK in ten["op_by_length"]
    assert set(ten["op_by_length"]) <= {ten["best_model"], AUTHORS_NETWORK}
    assert results["authors_views"]["fcn_10_released, 8 views"]["paths"] == 4  # beside the one view
    assert results["authors_views"]["fcn_10_released, 8 views chosen"]["paths"] == 4  # issue 54
    from repro.paper.faithful import CHOSEN_ROW

    assert ten["rows"][CHOSEN_ROW]["paths"] == 4  # README's headline row
    assert "fcn_10_released" in ten["rows"] and ten["best_model"] in (None, *ten["rows"])

    views = results["views"]
    assert views["single"][10][20]["paths"] == 4 and set(views["single"]) == {10, 15}
    assert {"ms_one_view", "ms_views", "chosen"} <= set(views["single"][15][10])
    assert list(views["multi"]) == [
        f"{name}{row}"
        for name in ("fcn_15", "fcn_15_released", "fcn_15_multi", "fcn_15_multi_released")
        for row in ("", ", 8 views", ", 8 views chosen")
    ]
    assert views["multi"]["fcn_15, 8 views"]["released"][3]["paths"] == 12  # 4 maps x 3 searched paths

    goals = results["goals"]  # issue 30: one start to 1-3 goals, both sets read in reverse
    assert list(goals)[:3] == ["fcn_15", "fcn_15, 8 views", "fcn_15, 8 views chosen"]
    assert set(goals["fcn_15"]) == {"generated", "released"}
    assert goals["fcn_15_multi_released, 8 views"]["released"][3]["paths"] == 12
    assert {"near_optimal_all", "nearest_right"} <= set(goals["fcn_15"]["generated"][2])

    beyond = results["beyond"]
    assert list(beyond["multi"]) == [
        "paper model",
        "paper model + re-prediction (K=3)",
        "multi-trained model",
        "multi-trained + re-prediction (K=3)",
        "released-style model",
        "released-style model + re-prediction (K=3)",
        "released-style multi-trained model",
        "released-style multi-trained + re-prediction (K=3)",
    ]
    assert set(beyond["multi"]["multi-trained model"]) == {"generated", "released"}
    assert beyond["single"]["paper model"]["paths"] == 4
    assert beyond["single"]["released-style multi-trained model"]["paths"] == 4

    text = reproduction.read_text()
    assert text.startswith("# Prose stays") and text.endswith("More prose.\n") and "old numbers" not in text
    assert "| 10x10 | 20x20 | 4 |" in text and "](results/bars_single.png)" in text
    assert "| 10x10, 8 views | 20x20 | 4 |" in text and "| fcn_15_released, 8 views |" in text
    assert "| fcn_15_released, 8 views chosen |" in text and "SR / OP %, the shortest walk kept" in text
    assert "No 3D table: fcn3d_10 is not shipped yet" in text  # issue 56: said, not left out
    assert "## One start to several goals" in text and "released multi-path set read in reverse" in text
    for figure in (
        "examples_single",
        "bars_single",
        "bars_multi",
        "runtime",
        "examples_multi_generated",
        "maps",
    ):
        assert (tmp_path / "results" / f"{figure}.png").stat().st_size > 1000
    assert "## The authors' 10x10 test maps" in text and f"| {AUTHORS_NETWORK} | 4 |" in text
    assert "## Released-style maps" in text and "| fcn_10_released |" in text
    assert "## Beyond the paper" in text and "| multi-trained + re-prediction (K=3) |" in text
    assert json.loads((tmp_path / "results" / "results.json").read_text())["beyond"]["single"]
    # The join study re-walks every cell scored without clean-up or re-prediction, once each.
    joins = results["joins"]
    assert "fcn_10 on text 10" in joins and "fcn_15 on multi released, 3 path(s)" in joins
    assert f"{AUTHORS_NETWORK} on the authors' 10x10 figure maps" in joins
    assert not any("re-prediction" in label for label in joins)
    assert joins["fcn_15 on multi released, 3 path(s)"]["found"] <= 12
    assert "## Where the walk's non-optimal paths lose length" in text


def test_beyond_table_shows_re_prediction_with_the_paper_model_alone(tmp_path):
    from repro.data.dataset import multi_set, test_split
    from repro.nn.model import build_model
    from repro.paper.beyond import beyond_the_paper
    from repro.paper.scoring import Scorer

    build_model().save(tmp_path / "fcn_15.keras")
    scorer = Scorer()
    table = beyond_the_paper(scorer, tmp_path, {"generated": multi_set(3)}, test_split(15, limit=3), limit=3)
    assert list(table["multi"]) == ["paper model", "paper model + re-prediction (K=3)"]
    assert table["single"]["paper model + re-prediction (K=3)"]["paths"] == 3
    assert beyond_the_paper(scorer, tmp_path / "absent", {}, None) is None


def test_the_scorer_scores_each_model_set_and_variant_once(tmp_path, monkeypatch):
    from repro.data.dataset import test_split
    from repro.nn.model import build_model
    from repro.paper import evaluate
    from repro.paper.scoring import Scorer

    build_model().save(tmp_path / "fcn_10.keras")
    calls = []
    real = evaluate.evaluate_single
    monkeypatch.setattr(evaluate, "evaluate_single", lambda *a, **k: calls.append(k) or real(*a, **k))
    scorer, data = Scorer(), test_split(10, limit=2)
    first = scorer.single(tmp_path / "fcn_10.keras", "text 10", data)
    assert scorer.single(tmp_path / "fcn_10.keras", "text 10", data) is first
    scorer.single(tmp_path / "fcn_10.keras", "text 10", data, repredict=3)
    assert len(calls) == 2 and scorer.evaluations == 2
