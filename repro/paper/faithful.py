"""The paper's headline numbers read faithfully (issue 47): the 10x10 OP as the paper's text and as
the authors' release walk it, and README's headline table. Drawn from ``make paper``'s results.
"""

from __future__ import annotations

from repro.paper import numbers as paper_numbers
from repro.paper.tables import _ci, _num, markdown_table

FAITHFUL = "fcn_10_released"  # the faithful 10x10 model: the paper's protocol on maps like the authors'
# beyond the paper (issue 54): 8 views, each walked, the shortest legal path kept (repro.core.choose)
CHOSEN_ROW = f"{FAITHFUL}, 8 views, the shortest walk kept"
READINGS = (
    ("the paper's text (the walk alone, section 2.4)", ""),
    ("the authors' release (the walk, then its loop and zig-zag clean-up)", " + clean-up"),
)


def faithful_table(table: dict, model: str = FAITHFUL) -> str:
    """The paper's 10x10 OP read two ways on the authors' maps: as its text describes the
    walk, and as the authors' prediction script (behind their figures) ran it."""
    sr, op, _ = paper_numbers.SINGLE[10][10]
    rows = []
    for reading, suffix in READINGS:
        s = table["rows"].get(model + suffix)
        if s is None:
            continue
        gap = "-" if s["op"] is None else f"{s['op'] - op:+.1f}"  # no path found: no OP
        rows.append([reading, model, _ci(s, "sr"), _ci(s, "op"), _num(op), gap])
    header = ["reading", "model", "SR % [95% CI]", "OP % [95% CI]", "OP % paper", "OP gap"]
    return markdown_table(header, rows)


def headline_table(results: dict) -> str:
    """README's table: each paper model on its own size, and the faithful 10x10 model on the
    authors' maps read both ways, beside the paper's numbers."""
    rows = []
    for trained, row in sorted(results["single"].items(), key=lambda kv: int(kv[0])):
        s = row.get(trained) or row.get(str(trained))
        if s is None:
            continue
        sr, op, _ = paper_numbers.SINGLE[int(trained)][int(trained)]
        rows.append(
            [
                f"fcn_{trained}, its own test maps",
                s["paths"],
                _num(s["sr"]),
                _num(sr),
                _num(s["op"]),
                _num(op),
            ]
        )
    _, paper_op = paper_numbers.SINGLE[10][10][:2]
    for reading, suffix in READINGS:
        s = (results.get("authors_10") or {}).get("rows", {}).get(FAITHFUL + suffix)
        if s is not None:
            label = f"{FAITHFUL}, the authors' 10x10 maps, {reading.split(' (')[0]}"
            rows.append(
                [
                    label,
                    s["paths"],
                    _num(s["sr"]),
                    _num(paper_numbers.SINGLE[10][10][0]),
                    _num(s["op"]),
                    _num(paper_op),
                ]
            )
    chosen = (results.get("authors_10") or {}).get("rows", {}).get(CHOSEN_ROW)
    if chosen is not None:
        rows.append(
            [
                f"{FAITHFUL}, the authors' 10x10 maps, 8 views, the shortest walk kept (not in the paper)",
                chosen["paths"],
                _num(chosen["sr"]),
                _num(paper_numbers.SINGLE[10][10][0]),
                _num(chosen["op"]),
                _num(paper_op),
            ]
        )
    rows += rows_3d(results)
    header = ["model and maps", "maps", "SR % ours", "SR % paper", "OP % ours", "OP % paper"]
    return markdown_table(header, rows)


def rows_3d(results: dict) -> list[list]:
    """The shipped 3D model on its own 10^3 test maps (make paper's 3D column), one view and 8
    views chosen, without and with the authors' clean-up; the journal prints no SR or OP for 3D,
    only its claim of more than 99.5% within 10% of the optimum, so each row says its own share
    beside it."""
    column = ((results.get("three_d") or {}).get("columns") or {}).get("10")
    if column is None:
        return []
    name = (results["three_d"].get("model") or "fcn3d_10").split("_float")[0]
    readings = [("one view", column)]
    if "views" in column:
        readings.append(("8 views, the shortest walk kept (not in the paper)", column["views"]))
    cleaned = (column.get("cleaned") or {}).get("views")
    if cleaned:
        readings.append(("8 views chosen, each walk with the authors' clean-up", cleaned))
    return [
        [
            f"{name}, its own 10x10x10 test maps, {reading}; within 10% of the optimum: "
            f"{_num(s['within_10'])}% (the journal: more than 99.5%)",
            s["paths"],
            _num(s["sr"]),
            "-",
            _num(s["op"]),
            "-",
        ]
        for reading, s in readings
    ]
