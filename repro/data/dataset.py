"""Dataset preparation of section 2.2: maps, start/goal draws and A* ground truth, on disk.

Data preparation is its own stage: it writes an ``.npz`` plus a JSON manifest, and training and
evaluation only read them. Sample ``i`` is drawn from ``default_rng([seed, i])``, so a file is
byte-identical whatever the number of worker processes. Sample order is split order: train,
then validation, then test (26000 / 2000 / 2000 of 30000, the authors' split).
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import io
import math
import os
import signal
import zipfile
from dataclasses import dataclass, field
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from tqdm import tqdm

from repro import __version__
from repro.config import DIMS, GENERATORS, MAX_STARTS, OURS, PAPER, SPLITS, TIE_BREAKS
from repro.core.astar import path_length
from repro.core.grid import path_map
from repro.core.memory import available_memory
from repro.data.generators import make_chunk
from repro.files import (
    InputError,
    atomic_write_bytes,
    atomic_write_json,
    check_output_path,
    read_json,
    sha256_file,
)

ARRAYS = {"maps": np.uint8, "starts": np.int64, "goals": np.int64, "paths": np.uint8, "lengths": np.float64}


@dataclass
class Dataset:
    """Samples in memory: maps (M,n,n), starts (M,k,2), goals (M,2), paths (M,k,n,n), lengths (M,k);
    a 3D set: maps (M,n,n,n), starts (M,1,3), goals (M,3), paths (M,1,n,n,n)."""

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
            raise InputError(f"split must be one of {SPLITS}, got {name!r}")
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


def default_seed(
    size: int, multi: bool = False, generator: str = "text", max_starts: int = 1, dims: int = 2
) -> int:
    """The seed ``make data`` uses for each kind of set; the paper job regenerates test splits from it."""
    if dims == 3:
        return OURS.seed_3d_offset + size
    if multi:
        return OURS.multi_seed
    if generator == "general":
        return OURS.general_seed
    # matched shares released's seeds: its sample i is released's wherever the weights keep it
    offset = OURS.released_seed_offset if generator in ("released", "matched") else 0
    if max_starts > 1:
        return OURS.mixed_seed + offset
    return OURS.seed_for(size) + offset


# The tie-break of the sets ``make data`` builds (the Makefile says so to ``repro data``): the
# shipped models trained on them came before the authors' rule became the default. The test sets
# keep it too: a score reads a test map's optimal length, the same under either rule.
MAKE_DATA_TIE_BREAK = "ours"


@functools.cache
def test_split(size: int, generator: str = "text", limit: int | None = None) -> Dataset:
    """The test split of the single-path set ``make data`` builds for ``size`` and ``generator``.

    Sample i depends on (seed, i) alone, so the 2000 test maps are drawn without the 28000
    before them; ``limit`` keeps the first maps of the split (smoke runs).
    """
    low, high = split_bounds(PAPER.samples)["test"]
    high = low + limit if limit else high
    seed = default_seed(size, generator=generator)
    return build(
        size,
        PAPER.samples,
        seed,
        indices=range(low, high),
        generator=generator,
        tie_break=MAKE_DATA_TIE_BREAK,
    )


def multi_set(limit: int | None = None) -> Dataset:
    """The generated multi-path test set (section 2.2's second dataset), or its first maps."""
    count = limit or PAPER.multi_samples
    return build(
        PAPER.multi_size,
        PAPER.multi_samples,
        OURS.multi_seed,
        multi=True,
        indices=range(count),
        tie_break=MAKE_DATA_TIE_BREAK,
    )


def _worker_start(parent: int) -> None:
    """Each pool worker: leave Ctrl-C to the parent, and die with it.

    Without this a worker outlives a killed ``data`` command, drawing maps for nobody, and
    prints a BrokenPipeError traceback when it finds the parent gone (Linux: PR_SET_PDEATHSIG).
    A parent killed before the worker asked for that signal sends none: the worker has been
    handed to another process by then, so it checks and leaves.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the parent's pool still ends its workers on exit
        return
    if os.getppid() != parent:
        os._exit(1)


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
    tie_break: str = PAPER.tie_break,
    dims: int = 2,
) -> Dataset:
    """Draw ``samples`` samples in parallel; the result does not depend on ``workers``.

    ``dims=3``: the release's 3D maps of columns (``repro.data.maps3d``), one path each.

    ``indices`` draws only those samples of the full set (e.g. its test split), identical to
    the same positions of the whole file, since sample i depends on (seed, i) alone.
    """
    if size < 5:
        raise InputError(f"size must be at least 5, got {size}")
    if samples < 1:
        raise InputError(f"samples must be positive, got {samples}")
    if generator not in GENERATORS:
        raise InputError(f"generator must be one of {GENERATORS}, got {generator!r}")
    if not 1 <= max_starts <= MAX_STARTS:
        raise InputError(f"--max-starts must be 1 to {MAX_STARTS}, got {max_starts}")
    if tie_break not in TIE_BREAKS:
        raise InputError(f"--tie-break must be one of {', '.join(TIE_BREAKS)}, got {tie_break!r}")
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    if dims not in DIMS:
        raise InputError(f"--dims must be one of {', '.join(map(str, DIMS))}, got {dims}")
    if dims == 3 and (multi or max_starts > 1 or generator != "text"):
        raise InputError(
            "3D sets have one start a map on the release's maps: no --multi, --max-starts or --generator"
        )
    indices = list(range(samples) if indices is None else indices)
    workers = workers or os.cpu_count() or 1
    check_build_memory(size, len(indices), MAX_STARTS if max_starts > 1 or multi else 1, workers, dims=dims)
    chunk = max(1, min(250, len(indices) // (4 * workers) or 1))
    if multi and max_starts > 1:
        raise InputError("--multi (fixed corners) and --max-starts (random starts) exclude each other")
    jobs = [
        (size, multi, seed, indices[i : i + chunk], generator, max_starts, tie_break, dims)
        for i in range(0, len(indices), chunk)
    ]
    drawn = []
    shape = (size,) * dims
    with tqdm(
        total=len(indices), desc=f"data {'x'.join(map(str, shape))}", unit="map", mininterval=1.0
    ) as bar:
        pool = Pool(workers, _worker_start, (os.getpid(),)) if workers > 1 else _Serial()
        with pool:
            for part in pool.imap(make_chunk, jobs):
                drawn.extend(part)
                bar.update(len(part))
    k = len(drawn[0][1])
    maps = np.stack([s[0] for s in drawn]).astype(np.uint8)
    starts = np.array([s[1] for s in drawn], dtype=np.int64).reshape(len(drawn), k, dims)
    goals = np.array([s[2] for s in drawn], dtype=np.int64)
    empty = np.zeros(shape, np.uint8)
    paths = np.stack([[path_map(shape, p) if p else empty for p in s[3]] for s in drawn]).astype(np.uint8)
    lengths = np.array([[path_length(p) if p else math.nan for p in s[3]] for s in drawn], dtype=np.float64)
    manifest = {
        "seed": seed,
        "size": size,
        "dims": dims,
        "samples": samples,
        "multi": multi,
        "generator": generator,
        "max_starts": max_starts,
        "tie_break": tie_break,
        "starts_per_map": k,
        **(
            {
                "generator": "columns",
                "column_probability": PAPER.column_probability_3d,
                "min_start_goal_distance": size * PAPER.min_start_goal_fraction_3d,
            }
            if dims == 3
            else {
                "obstacle_probability": PAPER.obstacle_probability,
                "min_start_goal_distance": PAPER.min_start_goal_distance,
            }
        ),
        "splits": split_bounds(samples),
    }
    dataset = Dataset(maps, starts, goals, paths, lengths, manifest)
    dataset.manifest.update(statistics(dataset))
    return dataset


# Bytes a map cell costs while a set is built: the drawing's float64 noise and masks in each
# worker, the maps and path maps twice over in the parent (lists, then stacked arrays).
WORKER_BYTES_PER_CELL, PARENT_BYTES_PER_CELL = 64, 2


def check_build_memory(
    size: int, samples: int, starts: int, workers: int, available=None, dims: int = 2
) -> None:
    """Refuse, before any map is drawn, a set whose maps would not fit in the memory free here."""
    cells = size**dims
    need = workers * cells * WORKER_BYTES_PER_CELL + samples * cells * (1 + starts) * PARENT_BYTES_PER_CELL
    available = available_memory() if available is None else available
    if available is not None and need > 0.8 * available:
        raise InputError(
            f"{samples} maps of {size}x{size} need about {need / 2**30:.1f} GiB to build, more than the "
            f"{0.8 * available / 2**30:.1f} GiB free to use here: fewer --samples or a smaller --size"
        )


def statistics(dataset: Dataset) -> dict:
    """Obstacle density and path-length figures recorded in the manifest."""
    cells = tuple(range(2, dataset.paths.ndim))
    used = dataset.paths.any(axis=cells)  # padding slots of mixed sets hold no path
    steps = dataset.paths.sum(axis=cells)[used] - 1
    lengths = dataset.lengths[used]
    return {
        "obstacle_density": float(dataset.maps.mean()),
        "path_length_mean": float(lengths.mean()),
        "path_length_max": float(lengths.max()),
        "path_steps_mean": float(steps.mean()),
        "path_steps_max": int(steps.max()),
    }


def tie_break_of(manifest: dict) -> str:
    """The A* tie-break a set's targets were drawn with; sets built before the choice existed
    (no ``tie_break`` in their manifest) used ours, the only rule there was."""
    return manifest.get("tie_break", "ours")


def tie_break_of_file(path) -> str | None:
    """``tie_break_of`` the manifest beside dataset ``path``, or None where there is none."""
    manifest = manifest_path(path)
    return tie_break_of(read_json(manifest, "dataset manifest")) if manifest.is_file() else None


def manifest_path(path) -> Path:
    return Path(path).with_suffix(".json")


def check_dataset_path(path) -> None:
    """A dataset is written as NAME.npz with NAME.json beside it; refuse names that would clash."""
    path = Path(path)
    if path.suffix != ".npz":
        raise InputError(
            f"a dataset file name ends in .npz (its manifest is NAME.json beside it), got {path}"
        )
    if path.is_dir():
        raise InputError(f"{path} is a directory, not a dataset file name")
    check_output_path(path, (".npz",), "--out")  # a read-only place is said before any map is drawn


def save(dataset: Dataset, path) -> dict:
    """Write the ``.npz`` (no pickles, fixed zip timestamps) and its JSON manifest atomically."""
    check_dataset_path(path)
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
        raise InputError(f"dataset {path} does not exist")
    manifest = {}
    if verify:
        if not manifest_path(path).is_file():
            raise InputError(f"dataset {path} has no manifest {manifest_path(path).name}")
        manifest = read_json(manifest_path(path), "dataset manifest")
        actual = sha256_file(path)
        if actual != manifest.get("sha256"):
            raise InputError(f"dataset {path} sha256 {actual[:12]} does not match its manifest")
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in ARRAYS}
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, EOFError):  # numpy's many kinds
        names = ", ".join(ARRAYS)
        raise InputError(f"dataset {path} is truncated or not a dataset (an .npz of {names})") from None
    check_shapes(arrays, path)
    check_points(arrays, path)
    return Dataset(**arrays, manifest=manifest)


def check_points(arrays: dict, origin) -> None:
    """Every start (but the (-1, -1) padding) and goal on the grid, on a free cell."""
    maps = arrays["maps"]
    if len(maps) == 0:
        raise InputError(f"dataset {origin} holds no maps")
    shape = np.array(maps.shape[1:])
    starts, goals = arrays["starts"], arrays["goals"]
    used = starts[..., 0] >= 0
    for name, points in (("start", starts[used]), ("goal", goals)):
        inside = ((points >= 0) & (points < shape)).all(axis=1)
        if not inside.all():
            bad = tuple(int(v) for v in points[np.argmin(inside)])
            raise InputError(
                f"dataset {origin}: a {name} {bad} lies outside the {'x'.join(map(str, shape))} grid"
            )


def check_shapes(arrays: dict, origin) -> None:
    if arrays["maps"].ndim not in (3, 4) or arrays["starts"].ndim != 3:
        raise InputError(f"dataset {origin}: maps must be (M, n, m) or (M, n, n, n) and starts (M, k, dims)")
    count, *cells = arrays["maps"].shape
    k = arrays["starts"].shape[1]
    expected = {
        "starts": (count, k, len(cells)),
        "goals": (count, len(cells)),
        "paths": (count, k, *cells),
        "lengths": (count, k),
    }
    for name, shape in expected.items():
        if arrays[name].shape != shape:
            found, wanted = [int(v) for v in arrays[name].shape], [int(v) for v in shape]
            raise InputError(f"dataset {origin}: {name} has shape {found}, expected {wanted}")
