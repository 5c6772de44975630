"""Evaluation stages (sections 2.5 and 3): score one model, every table of the paper.

Each stage's options and its handler side by side; the handler is a thin shell over one
function of the pipeline.
"""

from __future__ import annotations

import sys

from repro.cli import (
    cleanup_option,
    reconstruction_options,
    runtime_arguments,
    runtime_options,
    stage,
    views_option,
)
from repro.config import SPLITS, TIE_BREAKS
from repro.files import InputError, json_text, read_json


def _evaluate(args) -> int:
    from repro.api import open_predictor
    from repro.core.views import Views
    from repro.data.authors import read_any
    from repro.paper import evaluate

    data = read_any(args.data)
    if args.split:
        data = data.split(args.split)
    if args.limit is not None:
        if args.limit < 1:
            raise InputError(f"--limit must be at least 1, got {args.limit}")
        if args.limit > len(data):
            print(
                f"note: {args.split or 'the whole'} set holds {len(data)} maps, "
                f"fewer than --limit {args.limit}",
                file=sys.stderr,
            )
        data = data.subset(slice(0, args.limit))
    if len(data) == 0:
        raise InputError(f"{args.data} has no maps in the {args.split or 'whole'} split")
    from repro.core.reconstruct import check_reconstruction

    cleanup = check_reconstruction(cleanup_option(args), args.repredict)  # before any pass
    # .keras, or .tflite through LiteRT or OpenVINO
    predictor = open_predictor(args.model, **runtime_options(args))
    check_dims(predictor, data, args.model)
    if data.maps.ndim == 4:  # a 3D set (issue 56): its one pass and 3D walk, the journal's share
        from repro.paper.three_d import evaluate_size

        if args.repredict:  # the 3D table reads each map's one pass (repro plan re-predicts in 3D)
            raise InputError(
                "--repredict does not apply to evaluating a 3D set: its table reads one pass a map"
            )
        # one view on every map, and with --symmetries the views read by --views on every map too
        views = len(data) if args.symmetries > 1 else 0
        scored = evaluate_size(
            predictor, data, views, symmetries=args.symmetries, views=views_option(args), cleanup=cleanup
        )
        print(json_text(scored))
        return 0
    predict = Views(predictor, args.symmetries)
    reading = views_option(args) if args.symmetries > 1 else "mean"
    if data.starts.shape[1] > 1:
        result = evaluate.evaluate_multi(
            predict, data, cleanup=cleanup, repredict=args.repredict, reading=reading
        )
        result = result["rows"]
    else:
        result = evaluate.evaluate_single(
            predict, data, cleanup=cleanup, repredict=args.repredict, reading=reading
        )
        result = result["summary"]
    print(json_text(result))
    return 0


def check_dims(predictor, data, model) -> None:
    """A 2D model on a 3D set, or the other way round, refused in one line before scoring."""
    from repro.core.grid import encode_batch

    try:
        predictor(encode_batch(data.maps[:1], data.starts[:1, :1], data.goals[:1]))
    except (ValueError, RuntimeError, TypeError):
        dims = data.maps.ndim - 1
        raise InputError(
            f"{model} does not take this set's {dims}D maps (a {dims}D set needs a {dims}D model)"
        ) from None


def _paper(args) -> int:
    from repro.nn.backend import hardware
    from repro.paper.job import run_paper

    if args.tables_only:
        from repro.paper.job import write_tables

        write_tables(args.out, args.reproduction, args.models, args.readme)
        print(f"wrote {args.out}/tables.md from {args.out}/results.json (nothing scored again)")
        return 0
    parts = ("beyond",) if args.beyond else ("paper",)
    results = run_paper(
        args.models,
        args.out,
        limit=args.limit,
        reproduction=args.reproduction,
        readme=args.readme,
        parts=parts,
    )
    timing = results["timing"][parts[0]]
    print(
        f"wrote {args.out}/tables.md, {args.out}/results.json and the figures "
        f"in {timing['minutes']} min ({hardware()}, {timing['cpu']})"
    )
    return 0


def _runs(args) -> int:
    from repro.paper.decision import compare, comparison_text
    from repro.paper.runs import record_path, runs_table, shipped_records, spread, write_runs

    beside = tuple(name for name in (args.beside or "").split(",") if name)
    target, scored = write_runs(
        args.run, args.out, limit=args.limit, tie_break=args.tie_break, beside=beside, against=args.against
    )
    print(runs_table(scored, shipped_records()))
    print(f"\n{spread(scored)}")
    if args.against:
        old = read_json(record_path(args.out, args.against), "runs record of repro runs")
        print(comparison_text(compare(scored, old)))
    print(f"wrote {target}")
    return 0


def add(sub) -> None:
    p = stage(
        sub,
        "evaluate",
        "score one model on one dataset (section 2.5)",
        "Example: repro evaluate --model export/fcn_15.keras --data data/authors/maze_15x15_multi.npz",
    )
    p.add_argument("--model", required=True, help="a .keras model, or a .tflite file (LiteRT or OpenVINO)")
    p.add_argument(
        "--data",
        required=True,
        help="dataset .npz (single or multi-path), or one of the authors' sets in data/authors/",
    )
    p.add_argument(
        "--split",
        choices=SPLITS,
        default=None,
        help="score only this split (default: the whole file)",
    )
    p.add_argument("--limit", type=int, default=None, help="score only the first N maps (of the split)")
    reconstruction_options(p)
    runtime_arguments(p)
    p.set_defaults(handler=_evaluate)
    p = stage(
        sub,
        "paper",
        "every table and figure of section 3 from the shipped models",
        "Example: repro paper --reproduction REPRODUCTION.md",
    )
    p.add_argument("--models", default="export", help="folder with fcn_{10,15,20}.keras")
    p.add_argument("--out", default="results", help="output folder of tables, results.json and figures")
    p.add_argument("--limit", type=int, default=None, help="maps per test set (a quick smoke run)")
    p.add_argument(
        "--reproduction", default=None, help="also rewrite the results block of this Markdown file"
    )
    p.add_argument("--readme", default=None, help="also rewrite the headline table of this README")
    p.add_argument(
        "--beyond",
        action="store_true",
        help="the tables beyond the paper instead (views, goals, released-style, re-prediction, joins): "
        "make beyond; each part keeps the other's results",
    )
    p.add_argument(
        "--tables-only",
        action="store_true",
        help="rewrite tables.md (and --reproduction's block) from --out's results.json and the training "
        "record of --models' MANIFEST.json; nothing is scored (refused where a shipped file changed)",
    )
    p.set_defaults(handler=_paper)
    p = stage(
        sub,
        "runs",
        "each run of a best of five: its best epoch, validation accuracy and OP on the authors' 10x10 maps",
        "Example: repro runs --run runs/fcn_10_released (writes results/runs_fcn_10_released.json)",
    )
    p.add_argument("--run", required=True, help="a training output folder (repro train --out) with run_*/")
    p.add_argument("--out", default="results", help="folder of runs_<name>.json, which make paper reads")
    p.add_argument("--limit", type=int, default=None, help="score only the first N maps (a quick smoke run)")
    p.add_argument(
        "--beside",
        default=None,
        help="shipped models to score the same way beside the runs, comma-separated (fcn_10_released)",
    )
    p.add_argument(
        "--tie-break",
        choices=TIE_BREAKS,
        default=None,
        help="the rule of the runs' training targets (default: their dataset manifest's in data/, else ours)",
    )
    p.add_argument(
        "--against",
        default=None,
        help="another runs record in --out to compare OP with (fcn_10_released: issue 47's decision)",
    )
    p.set_defaults(handler=_runs)
