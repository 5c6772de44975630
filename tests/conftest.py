"""Shared fixtures: the ../shared folder beside the repository, and small helpers."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
# The suite runs as one CPU whatever machine it is on, since --runtime auto's rules read the CPU's
# flags (repro.api): an AVX2 EPYC, unless REPRO_CPUINFO names another (make test CPUINFO=...).
os.environ.setdefault("REPRO_CPUINFO", str(ROOT / "tests" / "cpuinfo" / "without_bf16.txt"))


def tiny_dataset(folder, samples: int, seed: int):
    """A tiny 10 x 10 dataset file in ``folder`` for the training tests."""
    from repro.data import dataset

    path = folder / "tiny_10.npz"
    dataset.save(dataset.build(10, samples, seed=seed, workers=1), path)
    return path


def tiny_config():
    """The paper's network shape at a tiny depth and width, where a test checks the training's
    bookkeeping, not a model's quality (the real one is 20 x 64 wide)."""
    from repro.config import PaperConfig

    return PaperConfig(conv_layers=3, filters=8)


SHARED = Path(os.environ.get("REPRO_SHARED", ROOT.parent / "shared"))


def shared_path(*parts: str) -> Path:
    """A path under ../shared, or a skip saying why when this clone has none."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(
            f"{path} is absent: the ../shared folder comes with the project's workspace, not the clone"
        )
    return path


@pytest.fixture
def released_dir() -> Path:
    return shared_path("paper-data", "maze_15x15_multi")


@pytest.fixture
def movingai_dir() -> Path:
    return shared_path("benchmarks", "movingai")


@pytest.fixture(scope="session")
def models(tmp_path_factory):
    """A copy of the paper's network, and two degenerate models with the right and wrong input."""
    import keras

    from repro.nn.model import build_model

    folder = tmp_path_factory.mktemp("models")
    rng = np.random.default_rng(0)
    fcn = build_model()
    fcn.set_weights([w + rng.normal(0, 0.05, w.shape).astype(w.dtype) for w in fcn.get_weights()])
    fcn.save(folder / "fcn_10.keras")
    inputs = keras.Input((None, None, 3))
    blind = keras.layers.Conv2D(
        1, 1, kernel_initializer="zeros", bias_initializer=keras.initializers.Constant(-1)
    )
    keras.Model(inputs, blind(inputs)).save(folder / "blind.keras")  # never finds a path
    inputs = keras.Input((None, None, 4))
    keras.Model(inputs, keras.layers.Conv2D(1, 1)(inputs)).save(folder / "four_channels.keras")
    (folder / "junk.keras").write_bytes(b"not a zip")
    (folder / "truncated.keras").write_bytes((folder / "fcn_10.keras").read_bytes()[:100000])
    return folder


def snapshot(folder: Path) -> dict:
    """Every file of ``folder`` by name, with its bytes: what a refused command must leave as it was."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}
