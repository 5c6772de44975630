"""Command line: ``python -m repro <stage>``, a thin shell over one function per stage.

Bad input ends with one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")  # TensorFlow's start-up chatter hides real output

# Stages that load TensorFlow; its C++ start-up log lines ignore TF_CPP_MIN_LOG_LEVEL.
TENSORFLOW_STAGES = {"train", "evaluate", "export", "paper", "ship", "bench"}


def _quiet_tensorflow_start() -> None:
    """Import TensorFlow and probe its devices with file descriptor 2 pointed at /dev/null.

    Its start-up lines (oneDNN, CUDA probing) would otherwise bury the one-line errors and the
    progress bars this command prints; errors raised later still reach stderr.
    """
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            import tensorflow as tf

            tf.config.list_physical_devices("GPU")
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _data(args) -> int:
    from repro import dataset

    if args.seed is None:
        args.seed = dataset.default_seed(args.size, args.multi, args.generator, args.max_starts)
    built = dataset.build(
        args.size,
        args.samples,
        args.seed,
        multi=args.multi,
        workers=args.workers,
        generator=args.generator,
        max_starts=args.max_starts,
    )
    manifest = dataset.save(built, args.out)
    print(
        f"wrote {args.out}: {manifest['samples']} maps {args.size}x{args.size}, "
        f"obstacle density {manifest['obstacle_density']:.4f}, "
        f"mean path length {manifest['path_length_mean']:.3f}"
    )
    return 0


def _train(args) -> int:
    from repro import train

    options = train.TrainOptions(
        runs=args.runs,
        epochs=args.epochs,
        seed=args.seed,
        resume=args.resume,
        verbose=args.verbose,
        precision=args.precision,
    )
    summary = train.train(args.data, args.out, options)
    print(
        f"best run {summary['best_run']} of {summary['best_of']}: "
        f"val_accuracy {summary['best_val_accuracy']:.5f} -> {args.out}/{summary['model']}"
    )
    return 0


def _read_data(name: str):
    """A dataset ``.npz`` file, or the authors' released multi-path folder."""
    from pathlib import Path

    from repro.dataset import load
    from repro.released_set import read_released

    return read_released(name) if Path(name).is_dir() else load(name)


def _evaluate(args) -> int:
    import json

    from repro import evaluate
    from repro.model import load_model
    from repro.paper import clean

    data = _read_data(args.data)
    if args.split:
        data = data.split(args.split)
    if args.limit is not None:
        if args.limit < 1:
            raise ValueError(f"--limit must be at least 1, got {args.limit}")
        data = data.subset(slice(0, args.limit))
    predict = evaluate.keras_predictor(load_model(args.model))
    if data.starts.shape[1] > 1:
        result = evaluate.evaluate_multi(predict, data, cleanup=args.cleanup, repredict=args.repredict)[
            "rows"
        ]
    else:
        result = evaluate.evaluate_single(predict, data, cleanup=args.cleanup, repredict=args.repredict)[
            "summary"
        ]
    print(json.dumps(clean(result), indent=2))
    return 0


def _paper(args) -> int:
    from repro.paper import run_paper

    run_paper(args.models, args.out, limit=args.limit, reproduction=args.reproduction)
    print(f"wrote {args.out}/tables.md, {args.out}/results.json and the figures")
    return 0


def _export(args) -> int:
    from repro.export import export_model

    for path in export_model(
        args.model, args.out, size=args.size, data=args.data, calibration=args.calibration
    ):
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return 0


def _point(text: str) -> tuple[int, int]:
    try:
        row, col = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected ROW,COL, got {text!r}") from None
    return row, col


def _plan(args) -> int:
    import json

    from repro.mapio import read_map
    from repro.plan import draw, plan, save_png

    grid = read_map(args.map)
    result = plan(
        grid,
        args.start,
        args.goal,
        model=args.model,
        cleanup=args.cleanup,
        repredict=args.repredict,
        fallback=args.fallback,
        compare=args.compare,
    )
    if args.png:
        save_png(result, args.png)
    print(json.dumps(result.to_json(), indent=2) if args.json else draw(result))
    return 0 if result.complete else 1


def _mapstats(args) -> int:
    from pathlib import Path

    from repro.mapstats import map_statistics, statistics_table

    columns = {}
    for name in args.files:
        data = _read_data(name)
        columns[Path(name).name] = map_statistics(data.maps, data.lengths)
    print(statistics_table(columns))
    return 0


def _fit_released(args) -> int:
    from repro.released import FIT_FILE, write_fit

    table = write_fit(args.released)
    print(f"fitted on {table['maps']} maps -> {FIT_FILE}")
    return 0


def _ship(args) -> int:
    from repro.ship import ship

    record = ship(args.run, args.out, name=args.name)
    print(
        f"shipped {len(record['files'])} files, best run {record['best_run']} of {record['best_of_runs']}, "
        f"val_accuracy {record['best_val_accuracy']:.5f}"
    )
    return 0


def _bench(args) -> int:
    from repro import bench

    if args.what == "training":
        r = bench.training(args.size, args.samples)
        print(
            f"{r['size']}x{r['size']}, {r['samples']} samples: bare model.fit {r['bare_fit']:.1f} samples/s, "
            f"repro train {r['ours']:.1f} samples/s, ratio {r['ratio']:.3f} "
            f"(whole runs with fixed costs: {r['bare_wall']:.1f} vs {r['ours_wall']:.1f}, "
            f"ratio {r['wall_ratio']:.3f}); repro train --precision mixed_bfloat16 "
            f"{r['ours_mixed_bfloat16']:.1f} samples/s, {r['bfloat16_speedup']:.2f}x float32"
        )
    elif args.what == "parity":
        rows = bench.parity(maps=args.samples)
        print(bench.parity_table(rows) if rows else "no shipped model in export/")
    else:
        print(bench.latency_table(bench.latency(repeats=args.repeats)))
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse's own errors exit 2 too, with one line instead of the usage text."""

    def error(self, message):
        self.exit(2, f"error: {message}\n")


def _reconstruction_options(p: argparse.ArgumentParser) -> None:
    """The options of section 2.4's reconstruction, shared by evaluate and plan."""
    p.add_argument("--cleanup", action="store_true", help="the authors' loop and zig-zag removal")
    p.add_argument(
        "--repredict",
        type=int,
        default=0,
        metavar="K",
        help="re-predict from where a walk got stuck, up to K rounds (not in the paper)",
    )


def parser() -> argparse.ArgumentParser:
    from repro.config import PAPER

    top = _Parser(prog="python -m repro", description=__doc__.splitlines()[0])
    sub = top.add_subparsers(dest="stage", required=True, parser_class=_Parser)

    p = sub.add_parser("data", help="generate a dataset (section 2.2)")
    p.add_argument("--size", type=int, required=True, help="map side n")
    p.add_argument("--samples", type=int, default=PAPER.samples)
    p.add_argument("--seed", type=int, default=None, help="default: the paper dataset's seed for --size")
    p.add_argument("--out", required=True, help="output .npz; a .json manifest is written beside it")
    p.add_argument("--multi", action="store_true", help="fixed corner starts and centre goal")
    p.add_argument("--workers", type=int, default=None, help="processes (default: every core)")
    p.add_argument(
        "--max-starts",
        type=int,
        default=1,
        help="1..K random starts per map, target = union of their paths (section 4; not in the paper)",
    )
    p.add_argument(
        "--generator",
        choices=("text", "released"),
        default="text",
        help="text: i.i.d. p_o=0.6 as section 2.2 says; released: fitted to the authors' maps",
    )
    p.set_defaults(func=_data)

    p = sub.add_parser("train", help="train the FCN (section 2.3)")
    p.add_argument("--data", required=True, help="dataset .npz")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--runs", type=int, default=PAPER.runs)
    p.add_argument("--epochs", type=int, default=PAPER.max_epochs, help="epoch cap (default 200)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--resume", action="store_true", help="continue killed runs, skip finished ones")
    p.add_argument("--verbose", type=int, default=1 if sys.stdout.isatty() else 2)
    p.add_argument(
        "--precision",
        choices=("float32", "mixed_bfloat16"),
        default=None,
        help="arithmetic of the hidden layers (default: float32 for a new run, a resumed run keeps its own); "
        "mixed_bfloat16 is our choice for CPUs with bfloat16 units, recorded per epoch in state.json",
    )
    p.set_defaults(func=_train)

    p = sub.add_parser("evaluate", help="score one model on one dataset (section 2.5)")
    p.add_argument("--model", required=True, help="a .keras model")
    p.add_argument(
        "--data",
        required=True,
        help="dataset .npz (single or multi-path), or the released maze_15x15_multi folder",
    )
    p.add_argument(
        "--split",
        choices=("train", "validation", "test"),
        default=None,
        help="score only this split (default: the whole file)",
    )
    p.add_argument("--limit", type=int, default=None, help="score only the first N maps (of the split)")
    _reconstruction_options(p)
    p.set_defaults(func=_evaluate)

    p = sub.add_parser("export", help="TFLite float32 / float16 / int8 for LiteRT")
    p.add_argument("--model", required=True, help="a .keras model")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--size", type=int, default=None, help="map side n (default: from the training record or name)"
    )
    p.add_argument(
        "--data", default=None, help="dataset whose train maps calibrate int8 (default: generated)"
    )
    p.add_argument("--calibration", type=int, default=300, help="calibration maps for int8")
    p.set_defaults(func=_export)

    p = sub.add_parser("plan", help="the network's paths on your own map")
    p.add_argument("--map", required=True, help="text grid (0/1 or ./#), image (dark = obstacle), .map, .npy")
    p.add_argument("--start", type=_point, action="append", required=True, help="ROW,COL (repeatable)")
    p.add_argument("--goal", type=_point, required=True, help="ROW,COL")
    p.add_argument("--model", default=None, help=".keras or .tflite (default: shipped, nearest size)")
    _reconstruction_options(p)
    p.add_argument("--fallback", choices=("astar",), default=None, help="A* for paths the network misses")
    p.add_argument("--compare", action="store_true", help="add the A* optimum and the length ratio")
    p.add_argument("--png", default=None, help="write a picture of the result")
    p.add_argument("--json", action="store_true", help="machine-readable output instead of the drawing")
    p.set_defaults(func=_plan)

    p = sub.add_parser("mapstats", help="statistics of datasets or of the released map folder")
    p.add_argument("files", nargs="+", help="dataset .npz files or the released maze_15x15_multi folder")
    p.set_defaults(func=_mapstats)

    p = sub.add_parser("fit-released", help="refit the released-style generator on the authors' maps")
    p.add_argument("--released", default="../shared/paper-data/maze_15x15_multi")
    p.set_defaults(func=_fit_released)

    p = sub.add_parser("ship", help="copy a finished run's model to export/ with TFLite and manifest")
    p.add_argument("--run", required=True, help="a training output folder with summary.json")
    p.add_argument("--out", default="export")
    p.add_argument("--name", default=None, help="shipped name (default: fcn_{n})")
    p.set_defaults(func=_ship)

    p = sub.add_parser("bench", help="benchmarks that print figures")
    p.add_argument("what", choices=("training", "latency", "parity"))
    p.add_argument("--size", type=int, default=10)
    p.add_argument("--samples", type=int, default=4096)
    p.add_argument("--repeats", type=int, default=200)
    p.set_defaults(func=_bench)

    p = sub.add_parser("paper", help="every table and figure of section 3 from the shipped models")
    p.add_argument("--models", default="export", help="folder with fcn_{10,15,20}.keras")
    p.add_argument("--out", default="results")
    p.add_argument("--limit", type=int, default=None, help="maps per test set (a quick smoke run)")
    p.add_argument(
        "--reproduction", default=None, help="also rewrite the results block of this Markdown file"
    )
    p.set_defaults(func=_paper)
    return top


def main(argv=None) -> int:
    try:
        args = parser().parse_args(argv)
    except SystemExit as stop:  # argparse's usage errors (exit 2) and --help (exit 0)
        return int(stop.code or 0)
    if args.stage in TENSORFLOW_STAGES or (args.stage == "plan" and not str(args.model).endswith(".tflite")):
        _quiet_tensorflow_start()
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted; rerun with --resume to continue", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
