"""Section 2.3's best of five, run by run: each run's best epoch, validation accuracy and what
its best weights do on the authors' 10x10 test maps (their figures' maps, scored against our A*).

The paper ships the run with the best validation accuracy and says nothing of the others; the
spread between runs says how much of a model's OP is the seed's. ``repro runs --run DIR`` scores
every run folder of a training output (``run_*/state.json`` and its best weights) with the
paper's walk and with 8 views (``repro.core.views``, not in the paper), and writes
``results/runs_<name>.json``; ``make paper`` puts each such file into REPRODUCTION.md. The runs
themselves are training state (``runs/`` is not committed), so the scores are kept in results/.
"""

from __future__ import annotations

from pathlib import Path

from repro.core.views import Views
from repro.files import InputError, atomic_write_json, read_json
from repro.paper import evaluate
from repro.paper.authors10 import figure_maps
from repro.paper.tables import markdown_table, segments_text

VIEWS = 8  # the symmetric views of the second score (issue 27's remedy beside the paper's walk)


def score_runs(run_dir, limit: int | None = None, authors_dir=None) -> dict:
    """Every run of ``run_dir`` with best weights: its training record and its SR / OP on the
    authors' 10x10 figure maps, the paper's walk and ``VIEWS`` views."""
    from repro.nn.model import build_model
    from repro.nn.predict import keras_predictor
    from repro.nn.record import BEST_WEIGHTS, cpu_segments, load_best_weights

    run_dir = Path(run_dir)
    if limit is not None and limit < 1:
        raise InputError(f"--limit must be at least 1, got {limit}")
    if not run_dir.is_dir():
        raise InputError(f"{run_dir} does not exist: train it first (repro train --out {run_dir})")
    states = sorted(run_dir.glob("run_*/state.json"), key=lambda p: int(p.parent.name.split("_")[1]))
    states = [s for s in states if (s.parent / BEST_WEIGHTS).is_file()]
    if not states:
        raise InputError(f"{run_dir} holds no run with {BEST_WEIGHTS}: train it first (repro train)")
    data = figure_maps(limit, **({"authors_dir": authors_dir} if authors_dir else {}))[0]
    rows = []
    for state_file in states:
        state = read_json(state_file, "training state")
        model = build_model()
        load_best_weights(model, state_file.parent / BEST_WEIGHTS)
        predict = keras_predictor(model)
        scores = {
            views: evaluate.evaluate_single(
                Views(predict, views), data, desc=f"run {state['run']}, {views} view(s)"
            )["summary"]
            for views in (1, VIEWS)
        }
        rows.append(
            {
                "run": state["run"],
                "seed": state["seed"],
                "epochs": state["epoch"],
                "best_epoch": state["best_epoch"],
                "best_val_accuracy": state["best_val_accuracy"],
                "finished": state["finished"],
                "stopped_by": state.get("stopped_by"),
                "hours": state["seconds"] / 3600,
                "precision": segments_text(state["precision"], state["epoch"]),
                "cpu": segments_text(cpu_segments(state), state["epoch"]),
                "adopted": "adopted_from" in state,
                "sr": scores[1]["sr"],
                "op": scores[1]["op"],
                "op_views": scores[VIEWS]["op"],
                "sr_views": scores[VIEWS]["sr"],
            }
        )
    finished = [r for r in rows if r["finished"]]
    best = max(finished, key=lambda r: r["best_val_accuracy"])["run"] if finished else None
    return {
        "name": run_dir.name,
        "dataset_sha256": read_json(states[0], "training state")["dataset_sha256"],
        "maps": len(data),
        "views": VIEWS,
        "best_run": best,
        "runs": rows,
    }


def write_runs(run_dir, out_dir="results", limit: int | None = None, authors_dir=None) -> tuple[Path, dict]:
    """``score_runs`` written to ``out_dir/runs_<name>.json``."""
    scored = score_runs(run_dir, limit, authors_dir)
    target = Path(out_dir) / f"runs_{scored['name']}.json"
    target.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(target, scored)
    return target, scored


def runs_table(scored: dict) -> str:
    """One row per run; the run section 2.3 ships (best validation accuracy) in bold."""
    header = [
        "run (seed)",
        "epochs (best)",
        "val. accuracy",
        "trained",
        "CPU by epoch",
        f"SR / OP %, paper's walk ({scored['maps']} maps)",
        f"OP %, {scored['views']} views",
    ]
    rows = []
    for r in scored["runs"]:
        state = r["stopped_by"] or ("finished" if r["finished"] else "running")
        label = f"{r['run']} ({r['seed']})" + (" adopted" if r["adopted"] else "")
        if r["run"] == scored["best_run"]:
            label = f"**{label}, shipped**"
        rows.append(
            [
                label,
                f"{r['epochs']} ({r['best_epoch']}), {state}",
                f"{r['best_val_accuracy']:.5f}",
                f"{r['hours']:.1f} h, {r['precision']}",
                r.get("cpu", "not recorded"),
                f"{r['sr']:.2f} / {r['op']:.2f}",
                f"{r['op_views']:.2f}",
            ]
        )
    return markdown_table(header, rows)


def spread(scored: dict) -> str:
    """The spread of OP between the finished runs, in words."""
    ops = [r["op"] for r in scored["runs"] if r["finished"]]
    if len(ops) < 2:
        return f"{len(ops)} run finished; no spread yet."
    return (
        f"{len(ops)} runs finished: OP (paper's walk) from {min(ops):.2f} to {max(ops):.2f}, "
        f"a spread of {max(ops) - min(ops):.2f} points."
    )
