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

from repro.core.grid import encode_batch
from repro.core.metrics import summarize
from repro.core.views import Views
from repro.files import InputError, atomic_write_json, read_json, sha256_file
from repro.paper import evaluate
from repro.paper.authors10 import AUTHORS_NETWORK, figure_maps
from repro.paper.tables import markdown_table, segments_text

VIEWS = 8  # the symmetric views of the second score (issue 27's remedy beside the paper's walk)


# A cell the network is unsure of: its output between these shares of the network's path level,
# the median output on its target's path cells (issue 47). Relative, not absolute: the paper's
# net ends in a 10% dropout, so MSE puts its sure path cells near 0.9 (each output is scaled by
# 1/0.9 in training), and the authors' own output sits near 1.2 (its batch norm comes last).
UNCERTAIN = (0.1, 0.9)


def target_agreement(data, predictions, tie_break: str) -> dict:
    """How the network's output copies its own training rule on the maps of ``data``.

    ``agreement``: on the maps with several shortest paths, the share whose cells above 0.5 (the
    paper's accuracy threshold) are exactly the path our A* draws under ``tie_break`` (start and
    goal aside: the walk needs no output there); ``level``: the median output on those target
    paths' cells, on every map; ``uncertain``: free cells a map, start and goal aside, with an
    output between the ``UNCERTAIN`` shares of that level."""
    from repro.core.astar import astar
    from repro.core.grid import path_map
    from repro.data.authors import has_ties

    tied = copied = 0
    outputs, free_cells, on_target = [], [], []
    for i in range(len(data)):
        grid, goal = data.maps[i], tuple(int(v) for v in data.goals[i])
        start = tuple(int(v) for v in data.starts[i, 0])
        ends = np.zeros(grid.shape, bool)
        ends[start] = ends[goal] = True
        free = (grid == 0) & ~ends
        y = np.asarray(predictions[i], dtype=float)
        target = path_map(grid.shape, astar(grid, start, goal, tie_break=tie_break)).astype(bool) & free
        outputs.append(y)
        free_cells.append(free)
        on_target.append(target)
        if has_ties(grid, start, goal):
            tied += 1
            copied += bool(np.array_equal((y > 0.5) & free, target))
    y, free, target = np.stack(outputs), np.stack(free_cells), np.stack(on_target)
    level = float(np.median(y[target])) if target.any() else 1.0
    unsure = (y > UNCERTAIN[0] * level) & (y < UNCERTAIN[1] * level) & free
    return {
        "tie_break": tie_break,
        "tied_maps": tied,
        "agreement": 100.0 * copied / tied if tied else None,
        "level": level,
        "uncertain": float(unsure.sum(axis=(1, 2)).mean()),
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


def _output_scores(data, output, tie_break: str) -> dict:
    """SR / OP of one output a map with the paper's walk and with the clean-up, and how it copies
    the rule ``tie_break`` (``target_agreement``)."""
    walked = evaluate.score_paths(data, output, 1)
    cleaned = evaluate.score_paths(data, output, 1, cleanup=True)  # the same output, cleaned up
    summary = summarize(walked["fcn_lengths"][:, 0], walked["astar_lengths"][:, 0])
    agreement = target_agreement(data, output, tie_break)
    return {
        "sr": summary["sr"],
        "op": summary["op"],
        "op_cleanup": summarize(cleaned["fcn_lengths"][:, 0], cleaned["astar_lengths"][:, 0])["op"],
        **{key: agreement[key] for key in ("agreement", "tied_maps", "uncertain", "level")},
    }


def _network_scores(model, data, tie_break: str, desc: str) -> dict:
    """``_output_scores`` of a network's single pass, and its SR / OP with ``VIEWS`` views."""
    from repro.nn.predict import keras_predictor

    predict = keras_predictor(model)
    x = encode_batch(data.maps, data.starts[:, :1], data.goals)
    output = evaluate.predict_in_batches(Views(predict, 1), x, desc=f"{desc}, 1 view")  # walked once, below
    views = evaluate.evaluate_single(Views(predict, VIEWS), data, desc=f"{desc}, {VIEWS} views")["summary"]
    return {**_output_scores(data, output, tie_break), "op_views": views["op"], "sr_views": views["sr"]}


def score_runs(
    run_dir,
    limit: int | None = None,
    authors_dir=None,
    tie_break: str | None = None,
    beside: tuple[str, ...] = (),
    models_dir="export",
) -> dict:
    """Every run of ``run_dir`` with best weights: its training record and its SR / OP on the
    authors' 10x10 figure maps, the paper's walk, with the authors' clean-up and ``VIEWS``
    views; and how its output copies the tie-break of its targets (``target_agreement``).

    Beside them, as references scored the same way: the authors' own network (its output read
    from their figures, against their rule) and each shipped model named in ``beside`` (against
    the rule of its own data, ``export/MANIFEST.json``)."""
    from repro.nn.model import build_model, load_model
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
    shipped = shipped_records(models_dir)
    for name in beside:
        if name not in shipped or not (Path(models_dir) / f"{name}.keras").is_file():
            raise InputError(f"--beside {name}: no such shipped model in {models_dir}/")
    data, _, authors_output = figure_maps(limit, **({"authors_dir": authors_dir} if authors_dir else {}))
    tie_break = tie_break or run_tie_break(read_json(states[0], "training state")["dataset_sha256"])
    rows = []
    for state_file in states:
        state = read_json(state_file, "training state")
        model = build_model()
        load_best_weights(model, state_file.parent / BEST_WEIGHTS)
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
                **_network_scores(model, data, tie_break, f"run {state['run']}"),
            }
        )
    references = [
        {"label": AUTHORS_NETWORK, "tie_break": "authors", **_output_scores(data, authors_output, "authors")}
    ]
    for name in beside:
        rule = shipped[name].get("tie_break", "ours")
        file = Path(models_dir) / f"{name}.keras"
        scores = _network_scores(load_model(file), data, rule, name)
        references.append({"label": name, "tie_break": rule, "sha256": sha256_file(file), **scores})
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
        "references": references,
    }


def write_runs(
    run_dir,
    out_dir="results",
    limit: int | None = None,
    authors_dir=None,
    tie_break: str | None = None,
    beside: tuple[str, ...] = (),
    against: str | None = None,
) -> tuple[Path, dict]:
    """``score_runs`` written to ``out_dir/runs_<name>.json``; ``against`` names another runs
    record of ``out_dir`` to compare with (``repro.paper.decision``), kept in the record."""
    if against and not (old := record_path(out_dir, against)).is_file():
        raise InputError(f"--against {against}: no {old}: score it first (repro runs)")
    scored = score_runs(run_dir, limit, authors_dir, tie_break, beside)
    if against:
        scored["against"] = against
    target = record_path(out_dir, scored["name"])
    target.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(target, scored)
    return target, scored


def record_path(out_dir, name: str) -> Path:
    """Where ``repro runs`` keeps the record of the runs of ``name``."""
    return Path(out_dir) / f"runs_{name}.json"


def finished_op(scored: dict) -> list[float]:
    """OP with the paper's walk of a runs record's finished runs."""
    return [float(r["op"]) for r in scored["runs"] if r["finished"]]


def shipped_records(models_dir="export") -> dict:
    """``MANIFEST.json``'s records of the shipped models, by name (none where it is absent)."""
    manifest = Path(models_dir) / "MANIFEST.json"
    return read_json(manifest, "manifest")["models"] if manifest.is_file() else {}


def shipped_name(scored: dict, run: int, manifest: dict | None) -> str | None:
    """The shipped model (``export/MANIFEST.json``'s ``models``) that is ``run`` of these runs."""
    for name, record in (manifest or {}).items():
        if record.get("dataset_sha256") == scored.get("dataset_sha256") and record.get("best_run") == run:
            return name
    return None


def runs_table(scored: dict, manifest: dict | None = None) -> str:
    """One row per run; the run section 2.3 ships (best validation accuracy) in bold, named
    where ``manifest`` (``export/MANIFEST.json``'s ``models``) ships it."""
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
        "uncertain cells a map (path level)",
    ]
    rows = []
    for r in scored["runs"]:
        state = r["stopped_by"] or ("finished" if r["finished"] else "running")
        label = f"{r['run']} ({r['seed']})" + (" adopted" if r["adopted"] else "")
        if r["run"] == scored["best_run"]:
            name = shipped_name(scored, r["run"], manifest)
            label = f"**{label}, {f'shipped as {name}' if name else 'best'}**"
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
                _uncertain(r),
            ]
        )
    for r in scored.get("references", []):
        views = f"{r['op_views']:.2f}" if "op_views" in r else "-"
        rows.append(
            [
                f"*beside: {_reference_label(r, manifest)}*",
                "-",
                "-",
                "-",
                "-",
                f"{r['sr']:.2f} / {r['op']:.2f}",
            ]
            + [f"{r['op_cleanup']:.2f}", views, f"{r['agreement']:.1f} ({r['tie_break']})", _uncertain(r)]
        )
    return markdown_table(header, rows)


def _reference_label(reference: dict, manifest: dict | None) -> str:
    """A shipped model scored beside the runs, by name; "as shipped before" where ``manifest``
    ships another file under that name now (a run of these runs may have replaced it)."""
    label = reference["label"]
    files = ((manifest or {}).get(label) or {}).get("files") or {}
    now = files.get(f"{label}.keras")
    if reference.get("sha256") and now and now != reference["sha256"]:
        rule, digest = reference["tie_break"], reference["sha256"][:8]
        return f"{label} as shipped before ({rule} tie-break, sha256 {digest})"
    return label


def _uncertain(r: dict) -> str:
    return _figure(r.get("uncertain"), ".2f") + (f" ({r['level']:.2f})" if "level" in r else "")


def _figure(value, spec: str) -> str:
    """A measure a run was scored with, or "not scored" (runs scored before it existed, whose
    weights are gone with their training state)."""
    return "not scored" if value is None else format(value, spec)


def spread(scored: dict) -> str:
    """The spread of OP between the finished runs, in words."""
    ops = finished_op(scored)
    if len(ops) < 2:
        return f"{len(ops)} {'run' if len(ops) == 1 else 'runs'} finished; no spread yet."
    return (
        f"{len(ops)} runs finished: OP (paper's walk) from {min(ops):.2f} to {max(ops):.2f} "
        f"(mean {np.mean(ops):.2f}), a spread of {max(ops) - min(ops):.2f} points."
    )
