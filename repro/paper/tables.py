"""The markdown tables of section 3, ours beside the paper's (``repro.paper.numbers``), one
function per table; ``repro.paper.report`` puts them together into results/tables.md.

Every table of the project, ``make paper``'s and the benchmarks', is drawn by ``markdown_table``.
"""

from __future__ import annotations

from repro.paper import numbers as paper_numbers


def markdown_table(header: list[str], rows: list[list]) -> str:
    """A GitHub markdown table: one header row, a rule, then one line per row of cells."""

    def line(cells) -> str:
        return "|" + "|".join(f" {cell} " if str(cell) else " " for cell in cells) + "|"

    return "\n".join([line(header), "|" + "---|" * len(header), *(line(row) for row in rows)])


def _num(value, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


# Fewer non-optimal paths than this: their mean LR is printed with its count, not an interval.
MIN_LR_PATHS = 10


def _ci(summary: dict, key: str, digits: int = 1) -> str:
    value, interval = summary.get(key), summary.get(f"{key}_ci") or (None, None)
    if value is None:
        return "-"
    if key == "lr":
        count = summary.get("non_optimal", 0)
        if count < MIN_LR_PATHS:
            return f"{value:.{digits}f} (n={count})"
        interval = (max(1.0, interval[0]), interval[1])  # a path is never shorter than A*'s
    if interval[0] is None:
        return _num(value, digits)
    return f"{value:.{digits}f} [{interval[0]:.{digits}f}, {interval[1]:.{digits}f}]"


def segments_text(segments: list, epochs: int) -> str:
    """``[[1, "float32"], [11, "mixed_bfloat16"]]`` over 40 epochs -> "float32 1-10, mixed_bfloat16 11-40".

    Used for a run's arithmetic and its CPUs; a segment without a value (epochs trained before the
    history named the CPU) reads "not recorded", and so does a run without any segment.
    """
    if not segments:
        return "not recorded"
    labels = [label or "not recorded" for _, label in segments]
    if len(segments) == 1:
        return labels[0]
    ends = [start - 1 for start, _ in segments[1:]] + [epochs]
    ranges = zip([start for start, _ in segments], ends, strict=True)
    return ", ".join(f"{label} {start}-{end}" for label, (start, end) in zip(labels, ranges, strict=True))


def per_run(texts: list[str]) -> str:
    """One text per run, "; "-separated, or one for all when every run reads the same."""
    if len(texts) > 1 and len(set(texts)) == 1:
        return f"{texts[0]} (each run)"
    return "; ".join(texts)


def models_table(manifest: dict) -> str:
    """One row per shipped model; a model trained on in stages (``repro.nn.ship.continued_stages``:
    a run that started from the shipped model) one row per stage, the last the shipped one."""
    rows = []
    for model, entry in sorted(manifest.items()):
        stages = entry.get("stages") or [entry]
        for k, stage in enumerate(stages, start=1):
            name = model if len(stages) == 1 else f"{model}, stage {k} of {len(stages)}"
            rows.append(_model_row(name, {**entry, **stage}))
    header = ["model", "best of runs", "epochs per run", "best epoch", "best val. accuracy", "hours"]
    return markdown_table(header + ["hardware", "CPU by epoch", "arithmetic"], rows)


def _model_row(name: str, m: dict) -> list:
    """A models table row of one training record (a manifest entry, or one of its stages)."""
    epochs = ", ".join(str(v) for v in m["epochs"].values())
    arithmetic = per_run([segments_text(m["precision"][run], m["epochs"][run]) for run in m["epochs"]])
    trained_on = m.get("trained_on", {})  # absent from entries shipped before it was recorded
    cpus = per_run([segments_text(trained_on.get(run, []), m["epochs"][run]) for run in m["epochs"]])
    return [
        name,
        m["best_of_runs"],
        epochs,
        m["best_epochs"][str(m["best_run"])],
        f"{m['best_val_accuracy']:.5f}",
        f"{m['wall_seconds'] / 3600:.2f}",
        m["hardware"],
        cpus,
        arithmetic,
    ]


def single_table(single: dict) -> str:
    rows = []
    for trained, row in sorted(single.items(), key=lambda kv: int(kv[0])):
        for tested, s in sorted(row.items(), key=lambda kv: int(kv[0])):
            sr, op, lr = paper_numbers.SINGLE.get(int(trained), {}).get(int(tested), (None, None, None))
            rows.append(
                [
                    f"{trained}x{trained}",
                    f"{tested}x{tested}",
                    s["paths"],
                    _ci(s, "sr"),
                    _num(sr),
                    _ci(s, "op"),
                    _num(op),
                    _ci(s, "lr", 3),
                    _num(lr, 2),
                ]
            )
    header = ["trained", "tested", "maps", "SR % ours [95% CI]", "SR % paper", "OP % ours [95% CI]"]
    return markdown_table(header + ["OP % paper", "LR ours [95% CI]", "LR paper"], rows)


def views_single_table(table: dict, views: int) -> str:
    """The single-path cells with ``views`` views averaged, and the time per map of 1 and of ``views``."""
    rows = []
    chosen = any("chosen" in s for row in table.values() for s in row.values())
    for trained, row in sorted(table.items(), key=lambda kv: int(kv[0])):
        for tested, s in sorted(row.items(), key=lambda kv: int(kv[0])):
            best = [_sr_op(s["chosen"]) if "chosen" in s else "-"] if chosen else []
            rows.append(
                [
                    f"{trained}x{trained}, {views} views",
                    f"{tested}x{tested}",
                    s["paths"],
                    _ci(s, "sr"),
                    _ci(s, "op"),
                    _ci(s, "lr", 3),
                    *best,
                    f"{s['ms_one_view']:.2f} / {s['ms_views']:.2f}",
                ]
            )
    header = ["trained", "tested", "maps", "SR % [95% CI]", "OP % [95% CI]", "LR [95% CI]"]
    header += ["SR / OP %, the shortest walk kept"] if chosen else []
    return markdown_table(header + [f"ms per map, 1 / {views} views"], rows)


def views_multi_table(table: dict) -> str:
    """Per model and multi-path set: 1 path SR / OP, 2 of 2 and 3 of 3 found, OP over 3 searched."""
    sets = sorted({name for row in table.values() for name in row})
    header = ["model"]
    for name in sets:
        header += [f"{name}: 1 path SR / OP", f"{name}: 2 of 2", f"{name}: 3 of 3", f"{name}: OP, 3 searched"]
    lines = []
    for model, by_set in table.items():
        cells = [model]
        for name in sets:
            rows = by_set[name]
            cells += [
                _sr_op(rows["1"]),
                _num(rows["2"]["found_at_least_2"]),
                _num(rows["3"]["found_at_least_3"]),
                _num(rows["3"]["op"]),
            ]
        lines.append(cells)
    return markdown_table(header, lines)


def multi_table(rows: dict) -> str:
    lines = []
    for k, s in sorted(rows.items(), key=lambda kv: int(kv[0])):
        k = int(k)
        paper = paper_numbers.MULTI[k]
        cells = []
        for j in range(1, 4):
            ours = s.get(f"found_at_least_{j}")
            cells.append(f"{_num(ours)} / {_num(paper[j - 1])}" if ours is not None else "-")
        ratio = f"{_ci(s, 'lr', 3)} / {_num(paper[4], 2)}"
        lines.append([k, s["paths"] // k, *cells, f"{_ci(s, 'op')} / {_num(paper[3])}", ratio])
    header = ["searched", "maps", ">=1 found % ours / paper", ">=2 found % ours / paper"]
    return markdown_table(header + ["3 found % ours / paper", "OP % ours / paper", "LR ours / paper"], lines)


def polynomial(coefficients, digits) -> str:
    """Highest power first: ([1.3e-4, 8.7e-3, -0.025], [5, 5, 4]) -> "0.00013 s^2 + 0.00870 s - 0.0250"."""
    terms = []
    for index, (value, places) in enumerate(zip(coefficients, digits, strict=True)):
        power = len(coefficients) - 1 - index
        term = f"{abs(value):.{places}f}" + ("" if power == 0 else " s" if power == 1 else f" s^{power}")
        if index == 0:
            terms.append(f"-{term}" if value < 0 else term)
        else:
            terms.append(f"{'-' if value < 0 else '+'} {term}")
    return " ".join(terms)


def runtime_table(study: dict) -> str:
    a, f = study["astar_fit"], study["fcn_fit"]
    crossing = study["crossing_steps"]
    rows = [
        ["device", f"{study['device']}, {study['threads']} threads", paper_numbers.PAPER_HARDWARE],
        ["A* search, median ms", f"{study['astar_median_ms']:.3f}", "-"],
        ["FCN prediction, median ms", f"{study['fcn_median_ms']:.3f}", "-"],
        ["A* fit (ms), 2nd order", polynomial([1e3 * c for c in a], [5, 5, 4]), "-"],
        ["FCN fit (ms), 1st order", polynomial([1e3 * c for c in f], [5, 4]), "-"],
        [
            "fits cross at (steps)",
            _num(crossing) if crossing is not None else _no_crossing(study),
            f"about {paper_numbers.RUNTIME_CROSSING_STEPS}",
        ],
    ]
    return markdown_table(["", "ours", "paper"], rows)


def _no_crossing(study: dict) -> str:
    low, high = study.get("steps_range") or ("?", "?")
    return f"not within the measured {low}-{high} steps"


def _sr_op(s: dict) -> str:
    return f"{_num(s['sr'])} / {_num(s['op'])}"


def released_table(table: dict) -> str:
    """Text-generator and released-style models on both map families and the multi-path sets."""
    sets = sorted({name for row in table["multi"].values() for name in row})
    header = ["model", "text maps SR / OP", "released-style maps SR / OP"]
    for name in sets:
        header += [f"{name}: 1 path SR / OP", f"{name}: 2 of 2", f"{name}: 3 of 3"]
    lines = []
    for model, families in table["single"].items():
        cells = [model, _sr_op(families["text"]), _sr_op(families["released-style"])]
        for name in sets:
            rows = table["multi"].get(model, {}).get(name)
            if rows:
                cells += [
                    _sr_op(rows["1"]),
                    _num(rows["2"]["found_at_least_2"]),
                    _num(rows["3"]["found_at_least_3"]),
                ]
            else:
                cells += ["-", "-", "-"]
        lines.append(cells)
    return markdown_table(header, lines)


def beyond_table(table: dict) -> str:
    sets = sorted({name for row in table["multi"].values() for name in row})
    header = ["variant", "single SR / OP"]
    for name in sets:
        header += [f"{name}: 2 of 2", f"{name}: 3 searched >=1 / >=2 / 3 found", f"{name}: OP / LR"]
    lines = []
    for label, rows in table["multi"].items():
        cells = [label, _sr_op(table["single"][label])]
        for name in sets:
            r = rows[name]["3"]
            cells.append(_num(rows[name]["2"]["found_at_least_2"]))
            cells.append(" / ".join(_num(r[f"found_at_least_{j}"]) for j in (1, 2, 3)))
            cells.append(f"{_num(r['op'])} / {_num(r['lr'], 3)}")
        lines.append(cells)
    return markdown_table(header, lines)


def authors_table(table: dict) -> str:
    """The authors' 10x10 test maps: every model and their network, beside the paper's numbers."""
    sr, op, lr = paper_numbers.SINGLE[10][10]
    rows = [["paper (10x10 model, its own test maps)", "2000", _num(sr), _num(op), _num(lr, 2)]]
    for name, s in table["rows"].items():
        rows.append([name, s["paths"], _ci(s, "sr"), _ci(s, "op"), _ci(s, "lr", 3)])
    return markdown_table(["model", "maps", "SR % [95% CI]", "OP % [95% CI]", "LR [95% CI]"], rows)


def length_table(table: dict) -> str:
    """OP % by A* path length on the authors' 10x10 maps (our best model and their network)."""
    bins = list(table["maps_per_length"])
    rows = [["maps", *(table["maps_per_length"][b] for b in bins)]]
    for name, ops in table["op_by_length"].items():
        rows.append([f"OP %, {name}", *(_num(ops[b]) for b in bins)])
    return markdown_table(["A* length", *bins], rows)


def join_table(joins: dict) -> str:
    header = [
        "walked on",
        "found",
        "non-optimal",
        "shortened at the join",
        "shortened elsewhere",
        "another route",
        "OP % as walked / join clean-up / whole clean-up",
    ]
    lines = [
        [
            label,
            r["found"],
            r["non_optimal"],
            r["at_the_join"],
            r["elsewhere"],
            r["another_route"],
            " / ".join(_num(r["op"][k]) for k in ("none", "join", "whole")),
        ]
        for label, r in joins.items()
    ]
    return markdown_table(header, lines)
