"""Extra tables of ``make paper`` once their models are shipped (not in the paper's results).

* Released-style maps: models trained on maps fitted to the authors' release
  (``fcn_{n}_released.keras``) beside the text-generator models, on both map families and on
  the authors' released multi-path set.
* Section 4's two proposals: a model trained on 1-3 starts (``fcn_15_multi.keras``) and
  iterative re-prediction, four variants on the multi-path sets.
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

    The text-generator pair (``fcn_15``, ``fcn_15_multi``) is the table; where the released-style
    pair (``fcn_15_released``, ``fcn_15_multi_released``) is shipped too, its four variants follow,
    their single paths scored on released-style test maps (each family on its own maps).
    """
    from repro.model import load_model

    n, k = PAPER.multi_size, PAPER.repredict_rounds
    families = {
        "": ("paper model", "multi-trained"),
        "_released": ("released-style model", "released-style multi-trained"),
    }
    variants, singles = {}, {}
    for suffix, (base, multi) in families.items():
        base_path = models_dir / f"fcn_{n}{suffix}.keras"
        multi_path = models_dir / f"fcn_{n}_multi{suffix}.keras"
        if not (base_path.is_file() and multi_path.is_file()):
            continue
        variants[base] = (base_path, 0)
        variants[f"{base} + re-prediction (K={k})"] = (base_path, k)
        variants[f"{multi} model"] = (multi_path, 0)
        variants[f"{multi} + re-prediction (K={k})"] = (multi_path, k)
        singles[base_path] = singles[multi_path] = released_test_split(n, limit) if suffix else single_test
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
