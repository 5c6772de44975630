"""One start to several goals in ``make paper``: the journal version's other direction (not in this paper).

The journal version (Kulvicius et al. 2021) plans from a single source to several end-points
with the network trained on single paths, and reports optimal or near-optimal (< 22% longer)
paths in 96.4% of cases for two paths and 83.9% for three. Here the 15x15 models (the paper's,
the released-style one, and the multi-path-trained ones) plan from the centre of each map of
both multi-path sets, read in reverse (``repro.data.goals``), to its first 1, 2 and 3 corners in
one pass, with the paper's walk and with 8 symmetric views; the tables sit beside the
many-to-one ones.
"""

from __future__ import annotations

from pathlib import Path

from repro.config import OURS, PAPER
from repro.paper.numbers import JOURNAL_MULTI
from repro.paper.tables import markdown_table
from repro.registry import FAMILIES, find


def one_to_many(scorer, models_dir: Path, goal_sets: dict) -> dict:
    """{model label: {set name: {goals k: summary}}} for every 15x15 family shipped, 1 and 8 views
    (``scorer``: a ``repro.paper.scoring.Scorer``)."""
    from repro.paper.symmetric import READINGS, label  # the scorer's side

    table = {}
    for family in FAMILIES:
        model = find(models_dir, PAPER.multi_size, family)
        if model is None:
            continue
        for views, reading in ((1, "mean"), *READINGS):
            name = model.name if views == 1 else label(model.name, reading)
            table[name] = {
                set_name: scorer.goals(
                    model.keras, f"goals {set_name}", data, symmetries=views, reading=reading
                )["rows"]
                for set_name, data in goal_sets.items()
            }
    return table


def _num(value, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def goals_tables(table: dict) -> list[str]:
    """Markdown lines: one table per set, one row per model (and views)."""
    near = f"{round(100 * (OURS.near_optimal_ratio - 1))}%"
    header = [
        "model",
        "1 goal SR / OP",
        "2 of 2 found",
        "3 of 3 found",
        f"all optimal or < {near} longer, 2 / 3 goals (journal {JOURNAL_MULTI[2]} / {JOURNAL_MULTI[3]})",
        "OP / LR, 3 goals",
        "shortest path to a nearest goal, 3 goals",
    ]
    lines = []
    for set_name in sorted({name for rows in table.values() for name in rows}):
        cells = []
        for model, by_set in table.items():
            if set_name not in by_set:
                continue
            one, two, three = (by_set[set_name][k] for k in ("1", "2", "3"))
            cells.append(
                [
                    model,
                    f"{_num(one['sr'])} / {_num(one['op'])}",
                    _num(two["found_at_least_2"]),
                    _num(three["found_at_least_3"]),
                    f"{_num(two['near_optimal_all'])} / {_num(three['near_optimal_all'])}",
                    f"{_num(three['op'])} / {_num(three['lr'], 3)}",
                    _num(three["nearest_right"]),
                ]
            )
        lines += [
            f"One start to 1-3 goals, the {set_name} multi-path set read in reverse (the start in the "
            'centre, the goals in the corners, in the order of the many-to-one tables; "8 views" '
            'averaged, "8 views chosen" each goal\'s shortest legal walk kept):',
            "",
            markdown_table(header, cells),
            "",
        ]
    return lines
