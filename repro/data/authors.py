"""The authors' own test sets, carried in the project as compact ``.npz`` files (sections 2.2, 3).

- ``maze_15x15_multi.npz``: their released multi-path set (1000 maps of 15x15, three corner
  starts, the centre goal, their A* path maps), packed from the ``.dat`` files of their release.
- ``maze_10x10_figures.npz``: 1000 of their 2000 single-path 10x10 test maps, read back from
  their prediction figures, with their A* paths and their network's output per cell.

Provenance is in ``data/README.md``. These are test sets: statistics may be fitted on them,
models are never trained on them. ``repro authors`` repacks them from the workspace's
``../shared/paper-data``; everything else reads the packed copies.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from repro.config import OURS, PAPER
from repro.core.astar import astar, path_length, shortest_path_cells
from repro.core.grid import path_map
from repro.data.dataset import Dataset, load, statistics
from repro.files import InputError, atomic_write_bytes

AUTHORS_DIR = Path(__file__).resolve().parents[2] / "data" / "authors"
MULTI_FILE = "maze_15x15_multi.npz"
FIGURES_FILE = "maze_10x10_figures.npz"
RELEASED_FILES = ("outputs.dat", "outputs_2.dat", "outputs_3.dat")
RELEASED_STARTS = PAPER.multi_starts  # the order of the three outputs files
RELEASED_GOAL = (7, 7)


def drawn_length(path_cells: np.ndarray, start, goal) -> float:
    """Length of the path a path map draws: the shortest route that stays on its own cells."""
    own = astar(1 - path_cells, tuple(start), tuple(goal), movement="any")
    return path_length(own) if own is not None else math.nan


def optimum_lengths(maps, starts, goals) -> np.ndarray:
    """Our A* optimum from each start of each map, (M, k): the one reference of every table."""
    return np.array(
        [
            [path_length(astar(grid, tuple(int(v) for v in s), tuple(int(v) for v in goal))) for s in row]
            for grid, row, goal in zip(maps, starts, goals)
        ]
    )


def multi_set(directory=AUTHORS_DIR, reference: str = "ours") -> Dataset:
    """The authors' released 1000 15x15 multi-path maps, as a ``Dataset``. Its lengths are our A*
    optimum (``reference="ours"``, what every table scores against) or the lengths of the
    authors' own A* paths (``"theirs"``, longer on some maps)."""
    with _open(Path(directory) / MULTI_FILE) as archive:
        maps, paths = archive["maps"], archive["paths"]
    count = len(maps)
    starts = np.tile(np.array(RELEASED_STARTS, dtype=np.int64), (count, 1, 1))
    goals = np.tile(np.array(RELEASED_GOAL, dtype=np.int64), (count, 1))
    if reference == "ours":
        lengths = optimum_lengths(maps, starts, goals)
    else:
        lengths = np.array(
            [
                [drawn_length(paths[i, k], s, RELEASED_GOAL) for k, s in enumerate(RELEASED_STARTS)]
                for i in range(count)
            ]
        )
    return _dataset(maps, starts, goals, paths, lengths, "authors' released multi-path set")


def figure_set(directory=AUTHORS_DIR, reference: str = "ours") -> tuple[Dataset, np.ndarray]:
    """The 1000 10x10 figure maps as a single-path ``Dataset``, and the authors' network output.

    The dataset's paths and lengths are the authors' A* ground truth (the crosses of their
    figures); the output is NaN at start and goal, where the figures draw no dot.
    """
    with _open(Path(directory) / FIGURES_FILE) as archive:
        maps, starts, goals = archive["maps"], archive["starts"], archive["goals"]
        paths, output = archive["authors_path"], archive["authors_output"]
    starts = starts.astype(np.int64)[:, None, :]
    goals = goals.astype(np.int64)
    if reference == "ours":
        lengths = optimum_lengths(maps, starts, goals)
    else:
        lengths = np.array([[drawn_length(paths[i], starts[i, 0], goals[i])] for i in range(len(maps))])
    data = _dataset(maps, starts, goals, paths[:, None], lengths, "authors' 10x10 figure maps")
    return data, output.astype(np.float32)


def has_ties(grid, start, goal) -> bool:
    """Whether more than one shortest path leads from ``start`` to ``goal``."""
    on_some = shortest_path_cells(grid, start, goal)
    return bool(on_some.sum() > len(astar(grid, start, goal)))


def tie_break_agreement(data: Dataset, tie_break: str) -> dict:
    """How often our A* under ``tie_break`` draws the authors' own A* path cell for cell.

    Counted over the paths of ``data`` (an authors' set read with ``reference="theirs"``) whose
    drawn length is optimal: their few non-optimal paths are a bug of their A*, not a rule;
    ``tied`` counts those of them whose map has several shortest paths, where the rule decides.
    """
    optimal = matched = tied = tied_matched = 0
    for i in range(len(data)):
        goal = tuple(int(v) for v in data.goals[i])
        for k, start in enumerate(data.starts[i]):
            start = tuple(int(v) for v in start)
            path = astar(data.maps[i], start, goal, tie_break=tie_break)
            if path_length(path) < data.lengths[i, k] - OURS.length_tolerance:
                continue  # theirs is longer than the optimum
            same = bool(np.array_equal(path_map(data.maps[i].shape, path), data.paths[i, k]))
            several = has_ties(data.maps[i], start, goal)
            optimal += 1
            matched += same
            tied += several
            tied_matched += same and several
    return {"optimal": optimal, "matched": matched, "tied": tied, "tied_matched": tied_matched}


def read_any(path) -> Dataset:
    """A dataset ``.npz`` of ours, or one of the authors' packed sets (by its file name)."""
    path = Path(path)
    if path.name == MULTI_FILE:
        return multi_set(path.parent)
    if path.name == FIGURES_FILE:
        return figure_set(path.parent)[0]
    return load(path)


def _dataset(maps, starts, goals, paths, lengths, source) -> Dataset:
    manifest = {"source": source, "size": int(maps.shape[1]), "samples": len(maps)}
    data = Dataset(maps.astype(np.uint8), starts, goals, paths.astype(np.uint8), lengths, manifest)
    data.manifest.update(statistics(data))
    return data


def _open(path: Path):
    if not path.is_file():
        raise InputError(f"{path} is missing: the authors' sets ship in data/authors/ (see data/README.md)")
    return np.load(path, allow_pickle=False)


def pack(paper_data, out=AUTHORS_DIR) -> list[Path]:
    """Pack ``../shared/paper-data``'s two authors' sets into ``out`` (``repro authors``)."""
    paper_data, out = Path(paper_data), Path(out)
    released = paper_data / "maze_15x15_multi"
    if paper_data.exists() and not paper_data.is_dir():
        raise InputError(f"--paper-data {paper_data} is a file: give the folder that holds maze_15x15_multi/")
    if not paper_data.is_dir():
        raise InputError(
            f"{paper_data} does not exist: the authors' originals come with the project's workspace "
            "(../shared/paper-data); a clone already has them packed in data/authors/"
        )
    if not (released / "inputs.dat").is_file():
        raise InputError(f"{released} holds no inputs.dat: not the authors' released multi-path set")
    maps = _read_dat(released / "inputs.dat")
    paths = np.stack([_read_dat(released / name) for name in RELEASED_FILES], axis=1)
    written = [_write(out / MULTI_FILE, maps=maps, paths=paths)]
    figures = paper_data / "maze_10x10_figures" / "test_maps_0001-1000.npz"
    with _open(figures) as archive:
        arrays = {
            name: archive[name] for name in ("maps", "starts", "goals", "authors_path", "authors_output")
        }
    written.append(_write(out / FIGURES_FILE, **arrays))
    return written


def _write(path: Path, **arrays) -> Path:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    atomic_write_bytes(path, buffer.getvalue())
    return path


def _read_dat(path) -> np.ndarray:
    values = np.loadtxt(path, dtype=np.float64, ndmin=2)
    side = math.isqrt(values.shape[1])
    if side * side != values.shape[1]:
        raise InputError(f"{path}: rows of {values.shape[1]} numbers are not square maps")
    return values.reshape(len(values), side, side).astype(np.uint8)
