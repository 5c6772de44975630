"""One cached scorer for ``make paper``: each model is scored once per test set and variant.

The paper's tables (section 3) and the tables beyond it ask for overlapping cells: fcn_15 on
the multi-path sets appears in the paper's multi-path table, in the released-style comparison
and in the re-prediction table. The scorer loads each model once and keeps each outcome keyed
by (model, set name, kind, clean-up, re-prediction rounds), so a cell is computed once.
"""

from __future__ import annotations

from pathlib import Path

from repro.data.dataset import Dataset
from repro.nn.model import load_model
from repro.nn.predict import keras_predictor
from repro.paper import evaluate


class Scorer:
    """Scores shipped ``.keras`` models on named test sets, each combination once."""

    def __init__(self):
        self._predictors: dict[Path, evaluate.Predictor] = {}
        self._outcomes: dict[tuple, dict] = {}
        self._sets: dict[tuple, Dataset] = {}

    def predictor(self, model_path) -> evaluate.Predictor:
        path = Path(model_path).resolve()
        if path not in self._predictors:
            self._predictors[path] = keras_predictor(load_model(path))
        return self._predictors[path]

    def single(self, model_path, set_name: str, data: Dataset, *, cleanup=False, repredict=0) -> dict:
        """``evaluate.evaluate_single`` of one model on the set called ``set_name``."""
        return self._score("single", model_path, set_name, data, cleanup, repredict)

    def multi(self, model_path, set_name: str, data: Dataset, *, cleanup=False, repredict=0) -> dict:
        """``evaluate.evaluate_multi`` of one model on the multi-path set called ``set_name``."""
        return self._score("multi", model_path, set_name, data, cleanup, repredict)

    def _score(self, kind, model_path, set_name, data, cleanup, repredict) -> dict:
        key = (Path(model_path).resolve(), set_name, kind, cleanup, repredict)
        if key not in self._outcomes:
            evaluate_set = evaluate.evaluate_single if kind == "single" else evaluate.evaluate_multi
            desc = f"{Path(model_path).stem} on {set_name}" + (f", K={repredict}" if repredict else "")
            self._outcomes[key] = evaluate_set(
                self.predictor(model_path), data, cleanup=cleanup, repredict=repredict, desc=desc
            )
            self._sets[key] = data
        return self._outcomes[key]

    def walked(self):
        """(label, set, predictions, k) of every cell scored with the paper's walk alone (no
        clean-up, no re-prediction), multi-path sets once per number of searched paths."""
        for key, outcome in self._outcomes.items():
            path, set_name, kind, cleanup, repredict = key
            if cleanup or repredict:
                continue
            if kind == "single":
                yield f"{path.stem} on {set_name}", self._sets[key], outcome["predictions"], 1
            else:
                for k, detail in outcome["details"].items():
                    yield f"{path.stem} on {set_name}, {k} path(s)", self._sets[key], detail["predictions"], k

    @property
    def evaluations(self) -> int:
        """How many (model, set, variant) cells were computed: a test counts them."""
        return len(self._outcomes)
