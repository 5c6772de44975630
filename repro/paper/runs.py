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

import numpy as np

from repro.core.metrics import summarize
from repro.core.views import Views
from repro.files import InputError, atomic_write_json, read_json
from repro.paper import evaluate
from repro.paper.authors10 import figure_maps
from repro.paper.tables import markdown_table, segments_text

VIEWS = 8  # the symmetric views of the second score (issue 27's remedy beside the paper's walk)


UNCERTAIN = (0.1, 0.9)  # an output between these is a cell the network is unsure of (issue 47)


def target_agreement(data, predictions, tie_break: str) -> dict:
    """How the network's output copies its own training rule on the maps of ``data``.

    ``agreement``: on the maps with several shortest paths, the share whose cells above 0.5 are
    exactly the path our A* draws under ``tie_break`` (start and goal aside: the walk needs no
    output there); ``uncertain``: free cells a map with an output in ``UNCERTAIN``, start and
    goal aside."""
    from repro.core.astar import astar
    from repro.core.grid import path_map
    from repro.data.authors import has_ties

    tied = copied = 0
    uncertain = []
    for i in range(len(data)):
        grid, goal = data.maps[i], tuple(int(v) for v in data.goals[i])
        start = tuple(int(v) for v in data.starts[i, 0])
        ends = np.zeros(grid.shape, bool)
        ends[start] = ends[goal] = True
        free = (grid == 0) & ~ends
        y = np.asarray(predictions[i], dtype=float)
        uncertain.append(int(((y > UNCERTAIN[0]) & (y < UNCERTAIN[1]) & free).sum()))
        if not has_ties(grid, start, goal):
            continue
        target = path_map(grid.shape, astar(grid, start, goal, tie_break=tie_break)).astype(bool)
        tied += 1
        copied += bool(np.array_equal((y > 0.5) & free, target & free))
    return {
        "tie_break": tie_break,
        "tied_maps": tied,
        "agreement": 100.0 * copied / tied if tied else None,
        "uncertain": float(np.mean(uncertain)),
    }


def run_tie_break(dataset_sha256: str, data_dir="data") -> str:
    """The tie-break of a run's training targets, from the manifest of the dataset it names by
    sha256 (``data/*.json``); ours where none is found (the only rule before the choice)."""
    from repro.data.dataset import tie_break_of

    for manifest in sorted(Path(data_dir).glob("*.json")):
        record = read_json(manifest, "dataset manifest")
        if record.get("sha256") == dataset_sha256:
            return tie_break_of(record)
    return "ours"


def score_runs(run_dir, limit: int | None = None, authors_dir=None, tie_break: str | None = None) -> dict:
    """Every run of ``run_dir`` with best weights: its training record and its SR / OP on the
    authors' 10x10 figure maps, the paper's walk, with the authors' clean-up and ``VIEWS``
    views; and how its output copies the tie-break of its targets (``target_agreement``)."""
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
    tie_break = tie_break or run_tie_break(read_json(states[0], "training state")["dataset_sha256"])
    rows = []
    for state_file in states:
        state = read_json(state_file, "training state")
        model = build_model()
        load_best_weights(model, state_file.parent / BEST_WEIGHTS)
        predict = keras_predictor(model)
        walked = evaluate.evaluate_single(Views(predict, 1), data, desc=f"run {state['run']}, 1 view")
        scores = {1: walked["summary"]}
        scores[VIEWS] = evaluate.evaluate_single(
            Views(predict, VIEWS), data, desc=f"run {state['run']}, {VIEWS} views"
        )["summary"]
        cleaned = evaluate.score_paths(data, walked["predictions"], 1, True)  # the same output, cleaned up
        op_cleanup = summarize(cleaned["fcn_lengths"][:, 0], cleaned["astar_lengths"][:, 0])["op"]
        agreement = target_agreement(data, walked["predictions"], tie_break)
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
                "op_cleanup": op_cleanup,
                "agreement": agreement["agreement"],
                "tied_maps": agreement["tied_maps"],
                "uncertain": agreement["uncertain"],
            }
        )
    finished = [r for r in rows if r["finished"]]
    best = max(finished, key=lambda r: r["best_val_accuracy"])["run"] if finished else None
    return {
        "name": run_dir.name,
        "dataset_sha256": read_json(states[0], "training state")["dataset_sha256"],
        "maps": len(data),
        "views": VIEWS,
        "tie_break": tie_break,
        "best_run": best,
        "runs": rows,
    }


def write_runs(
    run_dir, out_dir="results", limit: int | None = None, authors_dir=None, tie_break: str | None = None
) -> tuple[Path, dict]:
    """``score_runs`` written to ``out_dir/runs_<name>.json``."""
    scored = score_runs(run_dir, limit, authors_dir, tie_break)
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
        "OP %, + clean-up",
        f"OP %, {scored['views']} views",
        f"copies its targets' rule ({scored.get('tie_break', 'ours')}), % of tied maps",
        "uncertain cells a map",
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
                _figure(r.get("op_cleanup"), ".2f"),
                f"{r['op_views']:.2f}",
                _figure(r.get("agreement"), ".1f"),
                _figure(r.get("uncertain"), ".2f"),
            ]
        )
    return markdown_table(header, rows)


def _figure(value, spec: str) -> str:
    """A measure a run was scored with, or "not scored" (runs scored before it existed, whose
    weights are gone with their training state)."""
    return "not scored" if value is None else format(value, spec)


def spread(scored: dict) -> str:
    """The spread of OP between the finished runs, in words."""
    ops = [r["op"] for r in scored["runs"] if r["finished"]]
    if len(ops) < 2:
        return f"{len(ops)} run finished; no spread yet."
    return (
        f"{len(ops)} runs finished: OP (paper's walk) from {min(ops):.2f} to {max(ops):.2f}, "
        f"a spread of {max(ops) - min(ops):.2f} points."
    )
