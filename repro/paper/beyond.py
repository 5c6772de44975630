"""Extra tables of ``make paper`` beyond the paper's results (section 4's proposals, issue 7's maps).

* Released-style maps: models trained on maps fitted to the authors' release
  (``fcn_{n}_released.keras``) beside the text-generator models, on both map families and on
  the authors' released multi-path set.
* Section 4's two proposals: iterative re-prediction, from the paper's 15x15 model on, and a
  model trained on 1-3 starts (``fcn_15_multi.keras``) once shipped: up to four variants per
  map family on the multi-path sets.
"""

from __future__ import annotations

from pathlib import Path

from repro.config import OURS, PAPER
from repro.data.dataset import test_split
from repro.paper.scoring import Scorer
from repro.registry import find


def released_comparison(scorer: Scorer, models_dir: Path, text_tests: dict, multi_sets: dict, limit=None):
    """Text vs released-style models on both map families and the multi-path sets."""
    sizes = [n for n in PAPER.sizes if find(models_dir, n, "_released")]
    if not sizes:
        return None
    table = {"single": {}, "multi": {}}
    for n in sizes:
        families = {"text": text_tests[n], "released-style": test_split(n, "released", limit)}
        for family in ("", "_released"):
            model = find(models_dir, n, family)
            if model is None:
                continue
            path = model.keras
            table["single"][path.stem] = {
                family: scorer.single(path, f"{family} {n}", data)["summary"]
                for family, data in families.items()
            }
            if n == PAPER.multi_size:
                table["multi"][path.stem] = {
                    set_name: scorer.multi(path, f"multi {set_name}", data)["rows"]
                    for set_name, data in multi_sets.items()
                }
    return table


def beyond_the_paper(scorer: Scorer, models_dir: Path, multi_sets: dict, single_test, limit=None):
    """Paper model, + re-prediction, multi-trained model, + both; multi and single paths.

    The text-generator pair (``fcn_15``, ``fcn_15_multi``) comes first, then the released-style
    pair (``fcn_15_released``, ``fcn_15_multi_released``), whose single paths are scored on
    released-style test maps (each family on its own maps). Each shipped model gives two rows,
    without and with re-prediction; the paper model alone already shows what re-prediction does.
    """
    n, k = PAPER.multi_size, OURS.repredict_rounds
    # (map family, model name suffix, its row label, label stem of its re-prediction row)
    rows = [
        ("text", "", "paper model", "paper model"),
        ("text", "_multi", "multi-trained model", "multi-trained"),
        ("released-style", "_released", "released-style model", "released-style model"),
        (
            "released-style",
            "_multi_released",
            "released-style multi-trained model",
            "released-style multi-trained",
        ),
    ]
    tests = {"text": single_test}
    variants = {}
    for family, name, label, stem in rows:
        model = find(models_dir, n, name)
        if model is None:
            continue
        path = model.keras
        if family not in tests:
            tests[family] = test_split(n, "released", limit)
        variants[label] = (path, 0, family)
        variants[f"{stem} + re-prediction (K={k})"] = (path, k, family)
    if "paper model" not in variants:
        return None
    table = {"multi": {}, "single": {}}
    for label, (path, rounds, family) in variants.items():
        table["multi"][label] = {
            name: scorer.multi(path, f"multi {name}", data, repredict=rounds)["rows"]
            for name, data in multi_sets.items()
        }
        single = scorer.single(path, f"{family} {n}", tests[family], repredict=rounds)
        table["single"][label] = single["summary"]
    return table
