"""``make paper`` / ``make beyond`` resume: costly cells kept on disk, both readings predicted once."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def tiny_model(tmp_path):
    from repro.config import PaperConfig
    from repro.nn.model import build_model

    path = tmp_path / "export" / "fcn_10.keras"
    path.parent.mkdir()
    build_model(PaperConfig(conv_layers=2, filters=8)).save(path)
    return path


def counting(monkeypatch):
    from repro.paper import evaluate

    calls, real = [], evaluate.evaluate_single
    monkeypatch.setattr(evaluate, "evaluate_single", lambda *a, **k: calls.append(k) or real(*a, **k))
    return calls


def test_an_interrupted_job_run_again_reads_its_view_cells_back(tmp_path, tiny_model, monkeypatch):
    from repro.data.dataset import test_split
    from repro.paper.scoring import Scorer

    data, cells = test_split(10, limit=3), tmp_path / "results" / ".cells"
    first = Scorer(cells).single(tiny_model, "text 10", data, symmetries=8, reading="best")["summary"]
    calls = counting(monkeypatch)
    again = Scorer(cells)  # the job started again after a kill
    assert again.single(tiny_model, "text 10", data, symmetries=8, reading="best")["summary"] == first
    assert calls == [] and again.cells.read_back == 1
    again.single(tiny_model, "text 10", data, symmetries=8, reading="mean")  # the other one: never kept
    again.single(tiny_model, "text 10", data)  # one view: the walk study reads its paths, scored always
    assert len(calls) == 2 and again.cells.read_back == 1
    again.finish()
    assert not cells.exists()


def test_a_cell_kept_for_another_model_file_or_set_is_not_read_back(tmp_path, tiny_model, monkeypatch):
    from repro.config import PaperConfig
    from repro.data.dataset import test_split
    from repro.nn.model import build_model
    from repro.paper.scoring import Scorer

    data, cells = test_split(10, limit=3), tmp_path / ".cells"
    Scorer(cells).single(tiny_model, "text 10", data, symmetries=8)
    build_model(PaperConfig(conv_layers=2, filters=4)).save(tiny_model)  # shipped over since
    calls = counting(monkeypatch)
    again = Scorer(cells)
    again.single(tiny_model, "text 10", data, symmetries=8)
    other = Scorer(cells)
    other.single(tiny_model, "text 10", test_split(10, limit=2), symmetries=8)  # same name, other maps
    assert len(calls) == 2 and again.cells.read_back + other.cells.read_back == 0


def test_a_resumed_job_counts_the_minutes_of_the_run_it_resumes(tmp_path):
    from repro.files import atomic_write_json
    from repro.paper.cells import CellStore

    atomic_write_json(tmp_path / "spent.json", {"seconds": 600.0})
    assert 600.0 <= CellStore(tmp_path).seconds < 660.0
    assert CellStore(tmp_path / "fresh").seconds < 60.0


def test_both_readings_of_a_batch_predict_its_views_once_and_average_as_views_do():
    from repro.core.predictor import FunctionPredictor, Kept
    from repro.core.views import Views

    calls = []
    weights = np.arange(3, dtype=np.float32)

    def network(x):
        calls.append(len(x))
        return (x @ weights) + x[..., 0] * np.arange(x.shape[2], dtype=np.float32)  # not symmetric

    x = np.random.default_rng(0).random((2, 5, 5, 3), dtype=np.float32)
    views = Views(FunctionPredictor(network), 8)
    expected_mean, expected_each = views(x), views.each_view(x)
    calls.clear()
    remembered = Kept(views)
    assert np.array_equal(remembered.each_view(x), expected_each)
    assert np.array_equal(remembered(x), expected_mean)  # the average of the kept views, bit for bit
    assert calls == [16] and remembered.hits == 1
    remembered(x[:1])  # another batch is predicted
    assert calls == [16, 8]


def test_the_cells_digest_changes_with_the_config_and_the_scoring_code(tmp_path):
    import shutil

    from repro.paper.cells import code_digest
    from tests.conftest import ROOT

    shutil.copytree(ROOT / "repro", tmp_path / "repro", ignore=shutil.ignore_patterns("__pycache__"))
    before = code_digest(tmp_path / "repro")
    assert before == code_digest(ROOT / "repro")
    for name in ("config.py", "paper/scoring.py", "paper/cells.py"):
        path = tmp_path / "repro" / name
        path.write_text(path.read_text() + "\n# changed\n")
        assert code_digest(tmp_path / "repro") != before, name
        before = code_digest(tmp_path / "repro")
