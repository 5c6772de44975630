"""Map statistics: how a set of maps looks, to compare our generator with the authors' maps.

Section 2.2 says p_o = 0.6 i.i.d.; the authors' released maps (NOTES.md) look different. These
figures say how: densities by row and column, obstacle components by shape, neighbour
correlations, 2x2 window patterns, straight run lengths, free-space connectivity, path lengths,
loops and second corridors (``repro.data.corridors``).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from repro.data import corridors
from repro.data.placement import placement_statistics

RUN_BINS = ("1", "2", "3", "4", "5+")
SHAPES = ("single cells", "1 x k segments (k >= 2)", "rectangles (both sides >= 2)", "other shapes")


def component_shapes(maps: np.ndarray) -> dict:
    """Obstacle components (4-connected) by shape, as fractions, and the segment-length histogram."""
    counts = dict.fromkeys(SHAPES, 0)
    segment_lengths = []
    for grid in maps:
        labels, count = ndimage.label(grid)
        for index, box in enumerate(ndimage.find_objects(labels), start=1):
            piece = labels[box] == index
            h, w = piece.shape
            if piece.size == 1:
                counts[SHAPES[0]] += 1
                segment_lengths.append(1)
            elif min(h, w) == 1:
                counts[SHAPES[1]] += 1
                segment_lengths.append(max(h, w))
            elif piece.all():
                counts[SHAPES[2]] += 1
            else:
                counts[SHAPES[3]] += 1
    total = max(1, sum(counts.values()))
    return {
        "components": sum(counts.values()),
        "shapes": {k: v / total for k, v in counts.items()},
        "segment_lengths": histogram(segment_lengths),
    }


def histogram(lengths) -> dict:
    lengths = np.asarray(lengths)
    if lengths.size == 0:
        return dict.fromkeys(RUN_BINS, 0.0)
    binned = np.minimum(lengths, 5)
    return {label: float((binned == i).mean()) for i, label in enumerate(RUN_BINS, start=1)}


def run_lengths(maps: np.ndarray) -> dict:
    """Lengths of maximal straight obstacle runs along rows and along columns."""
    runs = []
    for grid in maps:
        for lines in (grid, grid.T):
            for line in lines:
                padded = np.concatenate(([0], line, [0]))
                edges = np.flatnonzero(np.diff(padded))
                runs.extend(edges[1::2] - edges[::2])
    return histogram(runs)


def window_patterns(maps: np.ndarray) -> np.ndarray:
    """Frequencies of the 16 2x2 patterns; index = 8*top-left + 4*top-right + 2*bottom-left + bottom-right."""
    a, b, c, d = maps[:, :-1, :-1], maps[:, :-1, 1:], maps[:, 1:, :-1], maps[:, 1:, 1:]
    code = (8 * a + 4 * b + 2 * c + d).astype(np.int64).ravel()
    return np.bincount(code, minlength=16) / code.size


def conditional(maps: np.ndarray) -> dict:
    """P(obstacle | neighbour obstacle) for the left, upper and upper-left neighbours."""

    def p(here, there):
        mask = there.astype(bool)
        return float(here[mask].mean()) if mask.any() else float("nan")

    return {
        "left": p(maps[:, :, 1:], maps[:, :, :-1]),
        "up": p(maps[:, 1:, :], maps[:, :-1, :]),
        "up_left": p(maps[:, 1:, 1:], maps[:, :-1, :-1]),
    }


def free_connectivity(maps: np.ndarray) -> dict:
    """Free space, 8-connected (the paper's moves on maps without forbidden patterns)."""
    largest, counts = [], []
    for grid in maps:
        labels, count = ndimage.label(grid == 0, structure=np.ones((3, 3)))
        sizes = np.bincount(labels.ravel())[1:]
        counts.append(count)
        largest.append(sizes.max() / sizes.sum() if sizes.size else 0.0)
    return {"largest_component_share": float(np.mean(largest)), "components_per_map": float(np.mean(counts))}


def total_variation(p, q) -> float:
    p, q = (
        np.asarray(list(p.values()) if isinstance(p, dict) else p),
        np.asarray(list(q.values()) if isinstance(q, dict) else q),
    )
    return float(0.5 * np.abs(p - q).sum())


# A* path length bins (10x10 units) of the per-length tables: optimality falls with length.
LENGTH_EDGES = (7, 9, 11, 13, 15)
LENGTH_BINS = ("<7", "7-9", "9-11", "11-13", "13-15", ">=15")


def length_bin(lengths) -> np.ndarray:
    """Index into ``LENGTH_BINS`` of each path length."""
    return np.searchsorted(LENGTH_EDGES, np.asarray(lengths, float), side="right")


def map_statistics(maps: np.ndarray, lengths=None, starts=None, goals=None) -> dict:
    maps = np.asarray(maps, dtype=np.uint8)
    stats = {
        "maps": len(maps),
        "size": list(maps.shape[1:]),
        "density": float(maps.mean()),
        "row_density": maps.mean(axis=(0, 2)).round(4).tolist(),
        "column_density": maps.mean(axis=(0, 1)).round(4).tolist(),
        **component_shapes(maps),
        "run_lengths": run_lengths(maps),
        "conditional": conditional(maps),
        "windows": window_patterns(maps).round(5).tolist(),
        "free_space": free_connectivity(maps),
    }
    single = starts is not None and np.asarray(starts).shape[1] == 1
    if lengths is not None:
        finite = np.asarray(lengths, float)
        finite = finite[np.isfinite(finite)]
        shares = np.bincount(length_bin(finite), minlength=len(LENGTH_BINS)) / max(1, finite.size)
        stats["path_length"] = {
            "mean": float(finite.mean()),
            "quartiles": np.percentile(finite, [25, 50, 75]).round(3).tolist(),
            "max": float(finite.max()),
            "bins": dict(zip(LENGTH_BINS, shares.round(4).tolist(), strict=True)),
        }
    if single:
        stats["placement"] = placement_statistics(maps, np.asarray(starts)[:, 0], goals)
    stats["corridors"] = corridors.statistics(maps, *((np.asarray(starts)[:, 0], goals) if single else ()))
    return stats


def compare(reference: dict, other: dict) -> dict:
    """Distances that the fitted generator's tolerances are stated in."""
    return {
        "density_difference": abs(reference["density"] - other["density"]),
        "segment_length_tv": total_variation(reference["segment_lengths"], other["segment_lengths"]),
        "run_length_tv": total_variation(reference["run_lengths"], other["run_lengths"]),
        "window_tv": total_variation(reference["windows"], other["windows"]),
        "single_cell_share_difference": abs(reference["shapes"][SHAPES[0]] - other["shapes"][SHAPES[0]]),
    }
