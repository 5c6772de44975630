"""What lets ``make paper`` / ``make beyond`` resume: the scored cells kept on disk, and the
views predicted once for both readings (issue 54's chosen column beside the averaged one).

A cell is one model scored on one set in one variant. The costly ones (several views, or
section 4's re-prediction) keep their tables' part (a single set's ``summary``, a multi-path or
goals set's ``rows``) in ``<out>/.cells/``, named by a digest of everything the score depends
on: the model files' sha256, the set's arrays, the variant and the source of the code that
scores (``repro/core``, ``repro/data``, ``repro/paper/evaluate.py`` and ``three_d.py``, whose 3D
columns are cells too). An interrupted job run
again reads them back, and counts the minutes the interrupted one had spent up to its last
kept cell; a finished one removes the folder, so a later job scores afresh. The cells the walk
study and the figures read (one view, the paper's walk) keep their paths and are always
scored: they cost seconds.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import shutil
import time
from pathlib import Path

import numpy as np

from repro.files import atomic_write_bytes, atomic_write_json, sha256_file

CELLS = ".cells"
# the code whose change changes a score: a threshold in config.py, a reading in scoring.py too (issue 66)
SCORED_BY = (
    "core",
    "data",
    "config.py",
    "paper/evaluate.py",
    "paper/three_d.py",
    "paper/scoring.py",
    "paper/cells.py",
)
KEPT = ("summary", "rows")  # what the tables read of a cell kept on disk


def code_digest(root: Path | None = None) -> str:
    """sha256 over the source that scores a cell (``SCORED_BY``, under the ``repro`` package or
    ``root``)."""
    root = root or Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for part in SCORED_BY:
        files = [root / part] if part.endswith(".py") else sorted((root / part).rglob("*.py"))
        for path in files:
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def model_digest(model_path: Path) -> str:
    """sha256 of the ``.keras`` file and of the float32 TFLite file the scorer runs beside it."""
    lite = model_path.with_name(f"{model_path.stem}_float32_resizable.tflite")
    return "+".join(sha256_file(p) for p in (model_path, lite) if p.is_file())


def data_digest(data) -> str:
    """sha256 of a test set's arrays (maps, starts, goals, lengths), whatever its name."""
    digest = hashlib.sha256()
    for name in ("maps", "starts", "goals", "lengths"):
        array = np.ascontiguousarray(getattr(data, name))
        digest.update(f"{name}{array.shape}{array.dtype}".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


class CellStore:
    """The scored cells of one job in ``folder`` (``None``: kept in memory only)."""

    def __init__(self, folder: Path | None):
        self.folder = None if folder is None else Path(folder)
        self._code = code_digest() if folder is not None else ""
        self._models: dict[Path, str] = {}
        self.read_back = 0  # cells an interrupted job had scored (a test counts them)
        self._opened = time.perf_counter()
        spent = self.folder / "spent.json" if self.folder is not None else None
        self._before = json.loads(spent.read_text())["seconds"] if spent and spent.is_file() else 0.0

    @property
    def seconds(self) -> float:
        """The job's seconds so far: this process's, and those of the runs it resumes."""
        return self._before + time.perf_counter() - self._opened

    def _file(self, model_path: Path, data, variant: tuple) -> Path:
        if model_path not in self._models:
            self._models[model_path] = model_digest(model_path)
        key = repr((self._code, self._models[model_path], data_digest(data), variant))
        return self.folder / f"{hashlib.sha256(key.encode()).hexdigest()[:32]}.pickle"

    def get(self, model_path: Path, data, variant: tuple) -> dict | None:
        if self.folder is None:
            return None
        path = self._file(model_path, data, variant)
        if not path.is_file():
            return None
        self.read_back += 1
        return pickle.loads(path.read_bytes())

    def put(self, model_path: Path, data, variant: tuple, outcome: dict) -> None:
        if self.folder is not None:
            kept = {k: outcome[k] for k in KEPT if k in outcome}
            atomic_write_bytes(self._file(model_path, data, variant), pickle.dumps(kept))
            atomic_write_json(self.folder / "spent.json", {"seconds": self.seconds})

    def finish(self) -> None:
        """The job is done: its cells served their one purpose, resuming it."""
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)
