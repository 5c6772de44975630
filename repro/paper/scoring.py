"""One cached scorer for ``make paper``: each model is scored once per test set and variant.

Each ``.keras`` model is run through its shipped resizable float32 TFLite file where there is
one (LiteRT, in batches): ``make parity`` shows it gives Keras's paths, in a fraction of the
time. A model without one (a test's, a fresh training's) runs in Keras.

The paper's tables (section 3) and the tables beyond it ask for overlapping cells: fcn_15 on
the multi-path sets appears in the paper's multi-path table, in the released-style comparison
and in the re-prediction table. The scorer loads each model once and keeps each outcome keyed
by (model, set name, kind, clean-up, re-prediction rounds, symmetric views), so a cell is
computed once. The costly cells (several views, re-prediction) are also kept on disk while the
job runs (``repro.paper.cells``): a job run again after an interruption reads them back.
"""

from __future__ import annotations

from pathlib import Path

from repro.config import OURS
from repro.core.choose import DEFAULT_READING
from repro.core.predictor import Kept
from repro.core.views import Views
from repro.data.dataset import Dataset
from repro.paper import evaluate
from repro.paper.cells import CellStore

THREADS = OURS.paper_threads  # LiteRT threads for the batches of make paper (repro.config)


class Scorer:
    """Scores shipped ``.keras`` models on named test sets, each combination once."""

    def __init__(self, cells: Path | None = None):
        """``cells``: the folder that keeps the costly cells until ``finish`` (None: memory only)."""
        self._predictors: dict[Path, evaluate.Predictor] = {}
        self._remembered: dict[tuple, Kept] = {}
        self._outcomes: dict[tuple, dict] = {}
        self._sets: dict[tuple, Dataset] = {}
        self.cells = CellStore(cells)

    def predictor(self, model_path, symmetries: int = 1) -> evaluate.Predictor:
        """The model (opened once), its output averaged over ``symmetries`` views (1: the paper's):
        its float32 resizable TFLite file on LiteRT where shipped beside it, else Keras."""
        path = Path(model_path).resolve()
        if path not in self._predictors:
            lite = path.with_name(f"{path.stem}_float32_resizable.tflite")
            if lite.is_file():
                from repro.core.runtime import LiteRTPredictor

                self._predictors[path] = LiteRTPredictor(lite, num_threads=THREADS)
            else:
                self._predictors[path] = _keras(path)
        return Views(self._predictors[path], symmetries)

    def keras(self, model_path) -> evaluate.Predictor:
        """The ``.keras`` model itself, in Keras (the run-time study times a Keras call)."""
        path = Path(model_path).resolve()
        if ("keras", path) not in self._predictors:
            self._predictors[("keras", path)] = _keras(path)
        return self._predictors[("keras", path)]

    def single(
        self,
        model_path,
        set_name: str,
        data: Dataset,
        *,
        cleanup=False,
        repredict=0,
        symmetries=1,
        reading=DEFAULT_READING,
    ) -> dict:
        """``evaluate.evaluate_single`` of one model on the set called ``set_name``; several views
        read by ``reading`` (``"mean"``: averaged, ``"best"``: chosen, ``repro.core.choose``)."""
        return self._score("single", model_path, set_name, data, cleanup, repredict, symmetries, reading)

    def multi(
        self,
        model_path,
        set_name: str,
        data: Dataset,
        *,
        cleanup=False,
        repredict=0,
        symmetries=1,
        reading=DEFAULT_READING,
    ) -> dict:
        """``evaluate.evaluate_multi`` of one model on the multi-path set called ``set_name``."""
        return self._score("multi", model_path, set_name, data, cleanup, repredict, symmetries, reading)

    def goals(self, model_path, set_name: str, data, *, symmetries=1, reading=DEFAULT_READING) -> dict:
        """``evaluate.evaluate_goals`` (one start, 1-3 goals) of one model on a ``GoalSet``."""
        return self._score("goals", model_path, set_name, data, False, 0, symmetries, reading)

    def _score(
        self, kind, model_path, set_name, data, cleanup, repredict, symmetries, reading=DEFAULT_READING
    ) -> dict:
        reading = reading if symmetries > 1 else "mean"  # one view: one reading
        key = (Path(model_path).resolve(), set_name, kind, cleanup, repredict, symmetries, reading)
        if key in self._outcomes:
            return self._outcomes[key]
        costly = symmetries > 1 or repredict > 0  # kept on disk; the walk study never reads them
        variant = (kind, cleanup, repredict, symmetries, reading)
        outcome = self.cells.get(key[0], data, variant) if costly else None
        if outcome is None:
            evaluate_set = getattr(evaluate, f"evaluate_{kind}")  # single, multi or goals
            desc = f"{Path(model_path).stem} on {set_name}" + (f", K={repredict}" if repredict else "")
            desc += f", {symmetries} views ({reading})" if symmetries > 1 else ""
            outcome = evaluate_set(
                self._views(model_path, symmetries),
                data,
                cleanup=cleanup,
                repredict=repredict,
                desc=desc,
                reading=reading,
            )
            if costly:
                self.cells.put(key[0], data, variant, outcome)
        self._outcomes[key], self._sets[key] = outcome, data
        return outcome

    def _views(self, model_path, symmetries: int):
        """``predictor``, its views remembered: both readings of a set predict once."""
        if symmetries == 1:
            return self.predictor(model_path)
        key = (Path(model_path).resolve(), symmetries)
        if key not in self._remembered:  # the tables ask for one model's readings in a row
            self._remembered = {key: Kept(self.predictor(model_path, symmetries))}
        return self._remembered[key]

    def finish(self) -> None:
        """The job is done: the cells kept for a resume go (``repro.paper.cells.CellStore``)."""
        self.cells.finish()

    def walked(self):
        """(label, set, predictions, k) of every cell scored with the paper's walk alone (no
        clean-up, no re-prediction, one view), multi-path sets once per number of searched paths."""
        for key, outcome in self._outcomes.items():
            path, set_name, kind, cleanup, repredict, symmetries, _ = key
            if cleanup or repredict or symmetries > 1:
                continue
            if kind == "goals":
                continue  # the join study reads many-to-one walks
            if kind == "single":
                yield f"{path.stem} on {set_name}", self._sets[key], outcome["predictions"], 1
            else:
                for k, detail in outcome["details"].items():
                    yield f"{path.stem} on {set_name}, {k} path(s)", self._sets[key], detail["predictions"], k

    @property
    def evaluations(self) -> int:
        """How many (model, set, variant) cells were computed: a test counts them."""
        return len(self._outcomes)


def _keras(path: Path) -> evaluate.Predictor:
    """A ``.keras`` model in Keras: TensorFlow loads here, not when the tables are rendered."""
    from repro.nn.model import load_model
    from repro.nn.predict import keras_predictor

    return keras_predictor(load_model(path))
