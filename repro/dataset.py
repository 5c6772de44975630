"""Dataset preparation of section 2.2: maps, start/goal draws and A* ground truth, on disk.

Data preparation is its own stage: it writes an ``.npz`` plus a JSON manifest, and training and
evaluation only read them. Sample ``i`` is drawn from ``default_rng([seed, i])``, so a file is
byte-identical whatever the number of worker processes. Sample order is split order: train,
then validation, then test (26000 / 2000 / 2000 of 30000, the authors' split).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import zipfile
from dataclasses import dataclass, field
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from tqdm import tqdm

from repro import __version__
from repro.astar import astar, path_length
from repro.config import PAPER
from repro.files import atomic_write_bytes, atomic_write_json, sha256_file
from repro.grid import path_map, random_map, sample_pair

ARRAYS = {"maps": np.uint8, "starts": np.int64, "goals": np.int64, "paths": np.uint8, "lengths": np.float64}
SPLITS = ("train", "validation", "test")


@dataclass
class Dataset:
    """Samples in memory: maps (M,n,n), starts (M,k,2), goals (M,2), paths (M,k,n,n), lengths (M,k)."""

    maps: np.ndarray
    starts: np.ndarray
    goals: np.ndarray
    paths: np.ndarray
    lengths: np.ndarray
    manifest: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.maps)

    def subset(self, index) -> Dataset:
        return Dataset(*(getattr(self, name)[index] for name in ARRAYS), manifest=self.manifest)

    def split(self, name: str) -> Dataset:
        """The ``train``, ``validation`` or ``test`` part, by position (section 2.3)."""
        if name not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, got {name!r}")
        bounds = split_bounds(len(self))
        return self.subset(slice(*bounds[name]))


def split_bounds(count: int) -> dict[str, tuple[int, int]]:
    """Start and end of each split for ``count`` samples, in the paper's proportions."""
    train = round(count * PAPER.train_fraction)
    validation = round(count * PAPER.validation_fraction)
    return {
        "train": (0, train),
        "validation": (train, train + validation),
        "test": (train + validation, count),
    }


GENERATORS = ("text", "released")


def draw_map(size: int, rng: np.random.Generator, generator: str = "text", table: str = "multi") -> np.ndarray:
    """The text's i.i.d. p_o = 0.6 maps (default), or maps fitted to the authors' ``table`` set."""
    if generator == "released":
        from repro.released import released_map

        return released_map(size, rng, table)
    return random_map(size, rng)


def make_single_sample(size: int, rng: np.random.Generator, generator: str = "text"):
    """One single-path sample: map, start, goal and the A* path (section 2.2).

    The text's generator draws start and goal uniformly; the released-style one draws maps and
    pairs like the authors' 10x10 test maps (``repro.placement``).
    """
    while True:
        grid = draw_map(size, rng, generator, table="single")
        for _ in range(PAPER.pair_attempts):
            pair = _draw_pair(grid, rng, generator)
            if pair is None:
                continue
            path = astar(grid, *pair)
            if path is not None:
                return grid, [pair[0]], pair[1], [path]


def _draw_pair(grid: np.ndarray, rng: np.random.Generator, generator: str):
    if generator == "released":
        from repro.placement import draw_pair
        from repro.released import placement_table

        return draw_pair(grid, rng, placement_table(), PAPER.min_start_goal_distance)
    return sample_pair(grid, rng, PAPER.min_start_goal_distance)


def make_multi_sample(size: int, rng: np.random.Generator, generator: str = "text"):
    """One multi-path sample: fixed corner starts and centre goal, every start reachable."""
    scale = (size - 1) / (PAPER.multi_size - 1)
    starts = [(round(r * scale), round(c * scale)) for r, c in PAPER.multi_starts]
    goal = (size // 2, size // 2)
    while True:
        grid = draw_map(size, rng, generator)
        if grid[goal] or any(grid[s] for s in starts):
            continue
        paths = [astar(grid, s, goal) for s in starts]
        if all(p is not None for p in paths):
            return grid, starts, goal, paths


def make_mixed_sample(size: int, rng: np.random.Generator, generator: str = "text", max_starts: int = 3):
    """1 to ``max_starts`` random starts to one goal (section 4's proposal; not in the paper).

    Starts are distinct free cells at distance >= 5 from the goal, each reaching it; the
    training target is the union of their A* paths. Unused start slots are (-1, -1).
    """
    count = int(rng.integers(1, max_starts + 1))
    while True:
        grid = draw_map(size, rng, generator)
        pair = sample_pair(grid, rng, PAPER.min_start_goal_distance)
        if pair is None:
            continue
        goal, starts, paths = pair[1], [pair[0]], []
        for _ in range(PAPER.pair_attempts):
            if len(starts) == count:
                break
            extra = sample_pair(grid, rng, PAPER.min_start_goal_distance)
            if (
                extra
                and extra[0] not in starts
                and math.dist(extra[0], goal) >= PAPER.min_start_goal_distance
            ):
                starts.append(extra[0])
        paths = [astar(grid, s, goal) for s in starts]
        if len(starts) == count and all(p is not None for p in paths):
            pad = max_starts - count
            return grid, starts + [(-1, -1)] * pad, goal, paths + [None] * pad


def _make_chunk(job):
    size, multi, seed, indices, generator, max_starts = job
    if max_starts > 1:
        return [
            make_mixed_sample(size, np.random.default_rng([seed, i]), generator, max_starts) for i in indices
        ]
    maker = make_multi_sample if multi else make_single_sample
    return [maker(size, np.random.default_rng([seed, i]), generator) for i in indices]


def default_seed(size: int, multi: bool = False, generator: str = "text", max_starts: int = 1) -> int:
    """The seed ``make data`` uses for each kind of set; the paper job regenerates test splits from it."""
    if multi:
        return PAPER.multi_seed
    offset = PAPER.released_seed_offset if generator == "released" else 0
    if max_starts > 1:
        return PAPER.mixed_seed + offset
    return PAPER.seed_for(size) + offset


class _Serial:
    """A stand-in for ``Pool`` that runs in this process (workers=1)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def imap(self, function, jobs):
        return map(function, jobs)


def build(
    size: int,
    samples: int,
    seed: int,
    *,
    multi: bool = False,
    workers: int | None = None,
    indices=None,
    generator: str = "text",
    max_starts: int = 1,
) -> Dataset:
    """Draw ``samples`` samples in parallel; the result does not depend on ``workers``.

    ``indices`` draws only those samples of the full set (e.g. its test split), identical to
    the same positions of the whole file, since sample i depends on (seed, i) alone.
    """
    if size < 5:
        raise ValueError(f"size must be at least 5, got {size}")
    if samples < 1:
        raise ValueError(f"samples must be positive, got {samples}")
    if generator not in GENERATORS:
        raise ValueError(f"generator must be one of {GENERATORS}, got {generator!r}")
    indices = list(range(samples) if indices is None else indices)
    workers = workers or os.cpu_count() or 1
    chunk = max(1, min(250, len(indices) // (4 * workers) or 1))
    if multi and max_starts > 1:
        raise ValueError("--multi (fixed corners) and --max-starts (random starts) exclude each other")
    jobs = [
        (size, multi, seed, indices[i : i + chunk], generator, max_starts)
        for i in range(0, len(indices), chunk)
    ]
    drawn = []
    with tqdm(total=len(indices), desc=f"data {size}x{size}", unit="map", mininterval=1.0) as bar:
        with Pool(workers) if workers > 1 else _Serial() as pool:
            for part in pool.imap(_make_chunk, jobs):
                drawn.extend(part)
                bar.update(len(part))
    k = len(drawn[0][1])
    maps = np.stack([s[0] for s in drawn]).astype(np.uint8)
    starts = np.array([s[1] for s in drawn], dtype=np.int64).reshape(len(drawn), k, 2)
    goals = np.array([s[2] for s in drawn], dtype=np.int64)
    empty = np.zeros((size, size), np.uint8)
    paths = np.stack([[path_map((size, size), p) if p else empty for p in s[3]] for s in drawn]).astype(
        np.uint8
    )
    lengths = np.array([[path_length(p) if p else math.nan for p in s[3]] for s in drawn], dtype=np.float64)
    manifest = {
        "seed": seed,
        "size": size,
        "samples": samples,
        "multi": multi,
        "generator": generator,
        "max_starts": max_starts,
        "starts_per_map": k,
        "obstacle_probability": PAPER.obstacle_probability,
        "min_start_goal_distance": PAPER.min_start_goal_distance,
        "splits": split_bounds(samples),
    }
    dataset = Dataset(maps, starts, goals, paths, lengths, manifest)
    dataset.manifest.update(statistics(dataset))
    return dataset


def statistics(dataset: Dataset) -> dict:
    """Obstacle density and path-length figures recorded in the manifest."""
    used = dataset.paths.any(axis=(2, 3))  # padding slots of mixed sets hold no path
    steps = dataset.paths.sum(axis=(2, 3))[used] - 1
    lengths = dataset.lengths[used]
    return {
        "obstacle_density": float(dataset.maps.mean()),
        "path_length_mean": float(lengths.mean()),
        "path_length_max": float(lengths.max()),
        "path_steps_mean": float(steps.mean()),
        "path_steps_max": int(steps.max()),
    }


def manifest_path(path) -> Path:
    return Path(path).with_suffix(".json")


def save(dataset: Dataset, path) -> dict:
    """Write the ``.npz`` (no pickles, fixed zip timestamps) and its JSON manifest atomically."""
    buffer = io.BytesIO()
    # np.savez stamps the current time into the zip; a fixed date keeps files byte-identical.
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, dtype in ARRAYS.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            member = io.BytesIO()
            np.lib.format.write_array(member, np.ascontiguousarray(getattr(dataset, name), dtype=dtype))
            archive.writestr(info, member.getvalue())
    data = buffer.getvalue()
    atomic_write_bytes(path, data)
    manifest = dict(dataset.manifest, sha256=hashlib.sha256(data).hexdigest(), code_version=__version__)
    manifest["counts"] = {name: list(getattr(dataset, name).shape) for name in ARRAYS}
    atomic_write_json(manifest_path(path), manifest)
    dataset.manifest = manifest
    return manifest


def load(path, *, verify: bool = True) -> Dataset:
    """Read a dataset written by ``save``; check its sha256, keys and shapes."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"dataset {path} does not exist")
    manifest = {}
    if verify:
        if not manifest_path(path).is_file():
            raise ValueError(f"dataset {path} has no manifest {manifest_path(path).name}")
        manifest = json.loads(manifest_path(path).read_text())
        actual = sha256_file(path)
        if actual != manifest.get("sha256"):
            raise ValueError(f"dataset {path} sha256 {actual[:12]} does not match its manifest")
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in ARRAYS}
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, EOFError) as error:
        raise ValueError(f"dataset {path} is truncated or not a dataset: {error}") from None
    check_shapes(arrays, path)
    return Dataset(**arrays, manifest=manifest)


def check_shapes(arrays: dict, origin) -> None:
    count, rows, cols = arrays["maps"].shape
    k = arrays["starts"].shape[1]
    expected = {
        "starts": (count, k, 2),
        "goals": (count, 2),
        "paths": (count, k, rows, cols),
        "lengths": (count, k),
    }
    for name, shape in expected.items():
        if arrays[name].shape != shape:
            raise ValueError(f"dataset {origin}: {name} has shape {arrays[name].shape}, expected {shape}")
