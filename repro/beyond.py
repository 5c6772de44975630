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

from repro import evaluate
from repro.config import PAPER
from repro.dataset import build, default_seed, split_bounds


def released_test_split(size: int, limit: int | None = None):
    low, high = split_bounds(PAPER.samples)["test"]
    high = low + limit if limit else high
    seed = default_seed(size, generator="released")
    return build(size, PAPER.samples, seed, indices=range(low, high), generator="released")


def released_comparison(models_dir: Path, text_tests: dict, multi_sets: dict, limit=None) -> dict | None:
    """Text vs released-style models on both map families and the multi-path sets."""
    from repro.model import load_model

    sizes = [n for n in PAPER.sizes if (models_dir / f"fcn_{n}_released.keras").is_file()]
    if not sizes:
        return None
    table = {"single": {}, "multi": {}}
    for n in sizes:
        families = {"text": text_tests[n], "released-style": released_test_split(n, limit)}
        for kind in ("", "_released"):
            path = models_dir / f"fcn_{n}{kind}.keras"
            if not path.is_file():
                continue
            predict = evaluate.keras_predictor(load_model(path))
            name = path.stem
            table["single"][name] = {
                family: evaluate.evaluate_single(predict, data, desc=f"{name} on {family}")["summary"]
                for family, data in families.items()
            }
            if n == PAPER.multi_size:
                table["multi"][name] = {
                    set_name: evaluate.evaluate_multi(predict, data, desc=f"{name} {set_name}")["rows"]
                    for set_name, data in multi_sets.items()
                }
    return table


def beyond_the_paper(models_dir: Path, multi_sets: dict, single_test, limit=None) -> dict | None:
    """Paper model, + re-prediction, multi-trained model, + both; multi and single paths.

    The text-generator pair (``fcn_15``, ``fcn_15_multi``) comes first, then the released-style
    pair (``fcn_15_released``, ``fcn_15_multi_released``), whose single paths are scored on
    released-style test maps (each family on its own maps). Each shipped model gives two rows,
    without and with re-prediction; the paper model alone already shows what re-prediction does.
    """
    from repro.model import load_model

    n, k = PAPER.multi_size, PAPER.repredict_rounds
    # (suffix of the model family, model name, its row label, label stem of its re-prediction row)
    rows = [
        ("", "", "paper model", "paper model"),
        ("", "_multi", "multi-trained model", "multi-trained"),
        ("_released", "_released", "released-style model", "released-style model"),
        (
            "_released",
            "_multi_released",
            "released-style multi-trained model",
            "released-style multi-trained",
        ),
    ]
    tests = {"": single_test}
    variants, singles = {}, {}
    for family, name, label, stem in rows:
        path = models_dir / f"fcn_{n}{name}.keras"
        if not path.is_file():
            continue
        if family not in tests:
            tests[family] = released_test_split(n, limit)
        variants[label] = (path, 0)
        variants[f"{stem} + re-prediction (K={k})"] = (path, k)
        singles[path] = tests[family]
    if "paper model" not in variants:
        return None
    models = {path: evaluate.keras_predictor(load_model(path)) for path, _ in variants.values()}
    table = {"multi": {}, "single": {}}
    for label, (path, rounds) in variants.items():
        predict = models[path]
        table["multi"][label] = {
            name: evaluate.evaluate_multi(predict, data, repredict=rounds, desc=label)["rows"]
            for name, data in multi_sets.items()
        }
        table["single"][label] = evaluate.evaluate_single(predict, singles[path], repredict=rounds)["summary"]
    return table
