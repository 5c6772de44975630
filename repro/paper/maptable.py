"""The map-statistics table: how the authors' maps and ours look (``repro.data.mapstats``).

It backs the first difference REPRODUCTION.md names, the map generator (section 2.2 against the
authors' released maps), and is printed by ``make paper`` and ``repro mapstats``.
"""

from __future__ import annotations

from repro.config import OURS
from repro.data.mapstats import LENGTH_BINS, SHAPES
from repro.paper.tables import markdown_table


def _placement(stats: dict, key: str, digits: int = 2) -> str:
    """A start/goal placement figure; "-" for multi-path sets, whose starts are fixed."""
    return f"{stats['placement'][key]:.{digits}f}" if "placement" in stats else "-"


def _corridors(stats: dict, key: str, spec: str) -> str:
    """A loop or near-tie figure; "-" where the record predates them or has several starts."""
    value = stats.get("corridors", {}).get(key)
    return "-" if value is None else format(value, spec)


def statistics_table(columns: dict[str, dict]) -> str:
    """One column per named ``repro.data.mapstats.map_statistics`` record."""
    names = list(columns)
    rows = [
        ("obstacle density", lambda s: f"{s['density']:.3f}"),
        (
            "first / second / last row density",
            lambda s: f"{s['row_density'][0]:.2f} / {s['row_density'][1]:.2f} / {s['row_density'][-1]:.2f}",
        ),
        (
            "first / second / last column density",
            lambda s: (
                f"{s['column_density'][0]:.2f} / {s['column_density'][1]:.2f} / {s['column_density'][-1]:.2f}"
            ),
        ),
        *[(f"components: {shape}", lambda s, k=shape: f"{s['shapes'][k]:.3f}") for shape in SHAPES],
        ("run lengths 1/2/3/4/5+", lambda s: " / ".join(f"{v:.2f}" for v in s["run_lengths"].values())),
        (
            "P(obst. given left / up / up-left obst.)",
            lambda s: " / ".join(f"{s['conditional'][k]:.2f}" for k in ("left", "up", "up_left")),
        ),
        ("window: free top-left, 3 blocked", lambda s: f"{s['windows'][7]:.4f}"),
        ("free space in largest component", lambda s: f"{s['free_space']['largest_component_share']:.3f}"),
        ("free-cell cycle rank (4-connected)", lambda s: _corridors(s, "cycle_rank", ".2f")),
        (
            f"second corridor within {OURS.near_tie_ratio - 1:.0%} of the optimum",
            lambda s: _corridors(s, "near_tie_share", ".3f"),
        ),
        ("A* path length mean", lambda s: f"{s['path_length']['mean']:.2f}" if "path_length" in s else "-"),
        (
            "A* path length " + " / ".join(LENGTH_BINS),
            lambda s: (
                " / ".join(f"{v:.2f}" for v in s["path_length"]["bins"].values())
                if "path_length" in s
                else "-"
            ),
        ),
        ("start-goal distance mean", lambda s: _placement(s, "distance_mean", 2)),
        (
            "start on border / in corner",
            lambda s: _placement(s, "start_border") + " / " + _placement(s, "start_corner"),
        ),
        (
            "goal on border / in corner",
            lambda s: _placement(s, "goal_border") + " / " + _placement(s, "goal_corner"),
        ),
    ]
    return markdown_table(
        ["statistic", *names], [[label, *(cell(columns[n]) for n in names)] for label, cell in rows]
    )
