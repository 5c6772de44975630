"""int8 judged by what users get (``make bench-int8``; issue 54, not in the paper).

For each shipped 2D model with an int8 file, on the test maps ``make parity`` uses (the first
``--samples`` of its size's 2000), under LiteRT, one thread: OP with one view and with 8 views
chosen (``--views best``: each view's walk and the average's, the shortest legal path kept),
float32 beside int8 (the fixed file, a pass a view, and the resizable one, its views in one
batch), and whether every int8 figure comes within ``MARGIN`` points of float32's: what
``--runtime auto`` needs before it plans with int8 where int8 is faster (``repro.api.int8_planning``).
Then ``plan``'s default where ``--runtime auto`` now takes int8 (issue 67): the general model
on a map of its own size, mode auto (its windows), on ``make bench-scale``'s user-map families
at that size, float32 beside int8 (SR, OP, mean length ratio, ms a plan, one thread).
A benchmark: it prints figures and asserts nothing.
"""

from __future__ import annotations

from pathlib import Path

from repro.config import OURS
from repro.core.runtime import LiteRTPredictor
from repro.core.views import Views
from repro.data.dataset import test_split
from repro.paper.evaluate import evaluate_single
from repro.paper.tables import markdown_table
from repro.registry import GENERAL, Model, model_name, shipped

MARGIN = 0.2  # issue 54: int8 within 0.2 points of float32's OP
VIEWS = 8


def op_of(path, data, views: int) -> float:
    scored = evaluate_single(Views(LiteRTPredictor(path), views), data, reading="best")
    return scored["summary"]["op"]


def int8_rows(models_dir="export", maps: int = 2000) -> list[dict]:
    rows, sets = [], {}
    for name, model in shipped(models_dir).items():
        files = {variant: model.tflite(variant) for variant in ("float32", "int8", "int8_resizable")}
        if not all(path.is_file() for path in files.values()):
            continue
        data = sets.setdefault(model.size, test_split(model.size, limit=maps))
        row = {"model": name, "n": model.size, "maps": len(data)}
        for variant, path in files.items():
            if variant != "int8_resizable":
                row[f"{variant} 1 view"] = op_of(path, data, 1)
            row[f"{variant} 8 chosen"] = op_of(path, data, VIEWS)
        row["within"] = within_margin(row)
        rows.append(row)
    return rows


# each int8 figure and the float32 one it is held to
PAIRS = (
    ("int8 1 view", "float32 1 view"),
    ("int8 8 chosen", "float32 8 chosen"),
    ("int8_resizable 8 chosen", "float32 8 chosen"),
)


def within_margin(row: dict) -> bool:
    """Whether each int8 OP of a row is at most ``MARGIN`` points below float32's, view for view."""
    return all(row[int8] >= row[float32] - MARGIN for int8, float32 in PAIRS if int8 in row)


KEYS = ("float32 1 view", "int8 1 view", "float32 8 chosen", "int8 8 chosen", "int8_resizable 8 chosen")


def int8_table(rows: list[dict]) -> str:
    header = ["model", "n", "maps", "OP % float32, 1 view", "OP % int8, 1 view"]
    header += ["OP % float32, 8 chosen", "OP % int8, 8 chosen", "OP % int8 resizable, 8 chosen (one batch)"]
    header += [f"int8 within {MARGIN} points"]
    body = [
        [r["model"], r["n"], r["maps"], *(f"{r[k]:.2f}" for k in KEYS), "yes" if r["within"] else "no"]
        for r in rows
    ]
    return markdown_table(header, body)


def user_map_rows(models_dir="export", maps: int | None = None) -> list[dict]:
    """The default model's plan at its own size on the user-map families (module docstring):
    one row a family, ``maps`` tasks each (``make bench-scale``'s count by default); none where
    the general model or its int8 file is not shipped."""
    from repro.bench.scale import default_maps, family_tasks, score
    from repro.core.planner import Planner
    from repro.core.predictor import Counted
    from repro.data import worlds

    n = OURS.general_size
    model = Model(model_name(n, GENERAL), n, GENERAL, Path(models_dir))
    files = {variant: model.tflite(variant) for variant in ("float32", "int8")}
    if not all(path.is_file() for path in files.values()):
        return []
    planners = {variant: Planner(Counted(LiteRTPredictor(path))) for variant, path in files.items()}
    rows = []
    for family in worlds.FAMILIES:
        tasks = family_tasks(family, n, maps or default_maps(n, family))
        row = {"family": family, "model": model.name, "n": n, "maps": len(tasks)}
        for variant, planner in planners.items():
            row[variant] = score(planner, tasks, f"{family}, {variant}")
        rows.append(row)
    return rows


def user_map_table(rows: list[dict]) -> str:
    header = ["family", "model", "n", "maps"]
    header += [f"{m} {v}" for m in ("SR %", "OP %", "mean ratio", "ms") for v in ("float32", "int8")]
    formats = {"SR": "{:.1f}", "OP": "{:.1f}", "LR": "{:.3f}", "ms": "{:.2f}"}
    body = [
        [r["family"], r["model"], r["n"], r["maps"]]
        + [
            f.format(r[v][k]) if r[v][k] is not None else "-"
            for k, f in formats.items()
            for v in ("float32", "int8")
        ]
        for r in rows
    ]
    return markdown_table(header, body)


def run(args) -> str:
    text = int8_table(int8_rows(args.models, args.samples))
    users = user_map_rows(args.models)
    if users:
        text += (
            "\n\nplan's default on maps of its model's own size (the general model, mode auto: its "
            "windows), on make bench-scale's user-map families, LiteRT, one thread:\n\n"
            + user_map_table(users)
        )
    return text
