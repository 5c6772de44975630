"""int8 judged by what users get (``make bench-int8``; issue 54, not in the paper).

For each shipped 2D model with an int8 file, on the test maps ``make parity`` uses (the first
``--samples`` of its size's 2000), under LiteRT, one thread: OP with one view and with 8 views
chosen (``--views best``: each view's walk and the average's, the shortest legal path kept),
float32 beside int8 (the fixed file, a pass a view, and the resizable one, its views in one
batch), and whether every int8 figure comes within ``MARGIN`` points of float32's: what
``--runtime auto`` needs before it plans with int8 where int8 is faster (``repro.api.int8_planning``).
A benchmark: it prints figures and asserts nothing.
"""

from __future__ import annotations

from repro.core.runtime import LiteRTPredictor
from repro.core.views import Views
from repro.data.dataset import test_split
from repro.paper.evaluate import evaluate_single
from repro.paper.tables import markdown_table
from repro.registry import shipped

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


def within_margin(row: dict) -> bool:
    """Whether each int8 OP of a row is at most ``MARGIN`` points below float32's, view for view."""
    return all(
        row[key] >= row[key.replace(variant, "float32", 1)] - MARGIN
        for variant in ("int8_resizable", "int8")
        for key in (f"{variant} 1 view", f"{variant} 8 chosen")
        if key in row
    )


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


def run(args) -> str:
    return int8_table(int8_rows(args.models, args.samples))
