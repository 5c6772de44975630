"""Shared fixtures: the ../shared folder beside the repository, and small helpers."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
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
