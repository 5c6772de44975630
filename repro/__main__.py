"""Command line: ``python -m repro <stage>``, a thin shell over one function per stage.

Bad input (an ``InputError``) ends with one line on stderr and exit code 2; any other exception
is a bug and shows its traceback. Each stage imports its modules when it runs, so that ``plan``
with a ``.tflite`` model and the data stages never load TensorFlow.
"""

from __future__ import annotations

import errno
import importlib.util
import json
import os
import platform
import sys
from pathlib import Path

from repro.cli import joined_negative_points, parser
from repro.files import InputError, atomic_write_bytes, check_output_path, json_ready

os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")  # TensorFlow's start-up chatter hides real output

# Stages that load TensorFlow; its C++ start-up log lines ignore TF_CPP_MIN_LOG_LEVEL.
TENSORFLOW_STAGES = {"train", "export", "paper", "ship", "bench"}

# The optional modules of each extra in pyproject.toml: the base install (numpy, LiteRT) plans
# with .tflite files; everything else says which extra to install, before any output.
EXTRAS = {
    "pipeline": ("tensorflow", "keras", "scipy", "matplotlib", "PIL", "tqdm"),
    "micro": ("tflite_micro",),
    "bench": ("tcod",),
}


def _installed(module: str) -> bool:
    if module in sys.modules:
        return sys.modules[module] is not None  # None: blocked, as a test blocks it
    return importlib.util.find_spec(module) is not None


def _needed(args) -> list[tuple[str, str]]:
    """(module, what needs it) for this command."""
    keras_model = str(getattr(args, "model", None) or "").endswith(".keras")
    if args.stage == "plan":
        from repro.data.mapio import IMAGE_SUFFIXES

        needs = [("matplotlib", "--png")] if args.png else []
        if str(args.map).lower().endswith(IMAGE_SUFFIXES):
            needs.append(("PIL", "a picture map"))
        return needs + (
            [("tensorflow", "a .keras model"), ("keras", "a .keras model")] if keras_model else []
        )
    what = f"the {args.stage} stage"
    if args.stage == "evaluate":
        modules = ("scipy", "tqdm", *(("tensorflow", "keras") if keras_model else ()))
        return [(m, what) for m in modules]
    needs = [(m, what) for m in EXTRAS["pipeline"]]
    if args.stage == "bench" and args.what == "parity":
        needs.append(("tflite_micro", "bench parity"))
    if args.stage == "bench" and args.what == "latency":
        needs.append(("tcod", "bench latency"))
    return needs


def check_extras(args) -> None:
    """One line naming the extra to install where an optional module is missing."""
    for module, what in _needed(args):
        if not _installed(module):
            extra = next(name for name, modules in EXTRAS.items() if module in modules)
            raise InputError(f'{what} needs {module}, which is not installed: pip install "repro[{extra}]"')


def _quiet_tensorflow_start() -> None:
    """Import TensorFlow and probe its devices with file descriptor 2 pointed at /dev/null.

    Its start-up lines (oneDNN, CUDA probing) would otherwise bury the one-line errors and the
    progress bars this command prints; errors raised later still reach stderr.
    """
    from repro.core.runtime import silenced

    sys.stderr.flush()
    with silenced(2):
        import tensorflow as tf

        tf.config.list_physical_devices("GPU")


def _data(args) -> int:
    from repro.data import dataset

    dataset.check_dataset_path(args.out)  # before the work, so a bad name loses nothing
    if args.seed is not None and args.seed < 0:
        raise InputError(f"--seed must be 0 or more, got {args.seed}")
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
    from repro.nn import train

    if not 0 <= args.seed <= 2**32 - args.runs:  # Keras seeds are 32-bit; run r uses seed + r
        raise InputError(f"--seed must be 0 to {2**32 - args.runs} for {args.runs} runs, got {args.seed}")
    if args.pause_after is not None and args.pause_after < 0:
        raise InputError(f"--pause-after must be 0 or more minutes, got {args.pause_after}")

    options = train.TrainOptions(
        runs=args.runs,
        epochs=args.epochs,
        seed=args.seed,
        resume=args.resume,
        verbose=args.verbose,
        precision=args.precision,
        only_run=args.only_run,
        pause_after=None if args.pause_after is None else 60 * args.pause_after,
    )
    summary = train.train(args.data, args.out, options)
    if not summary["finished"]:
        print(f"runs {summary['waiting_for']} have not finished; the best of {args.runs} waits for them")
        return 0
    print(
        f"best run {summary['best_run']} of {summary['best_of']}: "
        f"val_accuracy {summary['best_val_accuracy']:.5f} -> {args.out}/{summary['model']}"
    )
    return 0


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
    cleanup = _cleanup(args)
    predict = Views(open_predictor(args.model), args.symmetries)  # .keras, or .tflite through LiteRT
    if data.starts.shape[1] > 1:
        result = evaluate.evaluate_multi(predict, data, cleanup=cleanup, repredict=args.repredict)
        result = result["rows"]
    else:
        result = evaluate.evaluate_single(predict, data, cleanup=cleanup, repredict=args.repredict)
        result = result["summary"]
    print(json.dumps(json_ready(result), indent=2))
    return 0


def _paper(args) -> int:
    import time

    from repro.nn.train import hardware
    from repro.paper.job import run_paper

    clock = time.perf_counter()
    run_paper(args.models, args.out, limit=args.limit, reproduction=args.reproduction)
    minutes = (time.perf_counter() - clock) / 60
    print(
        f"wrote {args.out}/tables.md, {args.out}/results.json and the figures "
        f"in {minutes:.1f} min ({hardware()})"
    )
    return 0


def _export(args) -> int:
    from repro.nn.ship import reexport

    for path in reexport(args.model, args.out, size=args.size, data=args.data, calibration=args.calibration):
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return 0


def _plan(args) -> int:
    from repro.api import plan, plan_scenarios, scenario_summary
    from repro.data.mapio import read_map, read_scenarios
    from repro.drawing import draw, save_png

    if args.png:
        check_output_path(args.png, (".png",), "--png")
    options = {"cleanup": _cleanup(args), "repredict": args.repredict, "fallback": args.fallback}
    options["movement"], options["symmetries"] = args.corner_rule, args.symmetries
    options["mode"], options["window"] = args.mode, args.window
    if args.scen:
        if args.start or args.goal or args.png:
            raise InputError("--scen plans the file's tasks: give no --start, --goal or --png with it")
        grid = read_map(args.map)
        summary = plan_scenarios(
            grid, read_scenarios(args.scen), model=args.model, threads=args.threads, **options
        )
        print(json.dumps(summary, indent=2) if args.json else scenario_summary(summary), flush=True)
        return 0 if summary["found"] == summary["tasks"] else 1
    if not args.start or args.goal is None:
        raise InputError("give --start and --goal (or --scen FILE)")
    grid = read_map(args.map)
    result = plan(
        grid, args.start, args.goal, model=args.model, compare=args.compare, threads=args.threads, **options
    )
    print(json.dumps(result.to_json(), indent=2) if args.json else draw(result), flush=True)
    if args.png:  # after the result, so that a failing picture does not hide it
        save_png(result, args.png)
    return 0 if result.complete else 1


def _mapstats(args) -> int:
    from repro.data.authors import read_any
    from repro.data.mapstats import map_statistics
    from repro.paper.report import statistics_table

    columns = {}
    for name in args.files:
        data = read_any(name)
        columns[Path(name).name] = map_statistics(data.maps, data.lengths, data.starts, data.goals)
    print(statistics_table(columns))
    return 0


def _fit_released(args) -> int:
    from repro.data.authors import AUTHORS_DIR
    from repro.data.fit import write_fit
    from repro.data.released import FIT_FILE

    out = args.out or FIT_FILE
    table = write_fit(args.authors or AUTHORS_DIR, out)
    print(
        f"fitted on {table['multi']['maps']} multi-path and {table['single']['maps']} single-path maps "
        f"-> {out}"
    )
    return 0


def _authors(args) -> int:
    from repro.data.authors import AUTHORS_DIR, pack

    for path in pack(args.paper_data, args.out or AUTHORS_DIR):
        print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB)")
    return 0


def _ship(args) -> int:
    from repro.nn.ship import ship

    record = ship(args.run, args.out, name=args.name, calibration=args.calibration)
    print(
        f"shipped {len(record['files'])} files, best run {record['best_run']} of {record['best_of_runs']}, "
        f"val_accuracy {record['best_val_accuracy']:.5f}"
    )
    return 0


def _cleanup(args):
    """--cleanup (whole path), --join-cleanup (near the join only) or neither (the paper)."""
    from repro.core.reconstruct import Cleanup

    if args.join_cleanup and args.repredict:
        raise InputError("--join-cleanup works on the single pass of section 2.4, not with --repredict")
    return Cleanup.JOIN if args.join_cleanup else Cleanup.parse(bool(args.cleanup))


def _bench(args) -> int:
    from repro import bench
    from repro.nn.train import hardware

    if args.out:
        check_output_path(args.out, (".md",), "--out")
    benchmark = bench.module(args.what)
    text = benchmark.run(args)
    print(text, flush=True)
    if args.out:
        header = f"# repro bench {args.what}\n\nOn {hardware()}, {platform.machine()}.\n\n"
        atomic_write_bytes(args.out, (header + text + "\n").encode())
        if hasattr(benchmark, "written"):
            benchmark.written(args)
    return 0


STAGES = {
    "data": _data,
    "train": _train,
    "evaluate": _evaluate,
    "export": _export,
    "plan": _plan,
    "mapstats": _mapstats,
    "fit-released": _fit_released,
    "authors": _authors,
    "ship": _ship,
    "bench": _bench,
    "paper": _paper,
}


def main(argv=None) -> int:
    for name in ("stdout", "stderr"):  # started with >&- or 2>&-: what would be printed goes nowhere
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w"))  # noqa: SIM115 - lives until exit
    try:
        args = parser().parse_args(joined_negative_points(list(sys.argv[1:] if argv is None else argv)))
    except SystemExit as stop:  # argparse's usage errors (exit 2) and --help (exit 0)
        return int(stop.code or 0)
    try:
        check_extras(args)
        keras_model = args.stage in ("plan", "evaluate") and str(args.model).endswith(".keras")
        if args.stage in TENSORFLOW_STAGES or keras_model:  # the default model is TFLite
            _quiet_tensorflow_start()
        code = STAGES[args.stage](args)
        sys.stdout.flush()  # a full disk or a closed pipe shows here, not at interpreter exit
        return code
    except OSError as error:
        if error.errno not in (errno.ENOSPC, errno.EPIPE):
            raise
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives until exit, so the exit flush cannot fail
        if error.errno == errno.EPIPE:  # the reader left (| head): no error of the user's, as in other tools
            return 128 + 13  # what a shell reports for a command ended by SIGPIPE
        print(f"error: cannot write: {error.strerror}", file=sys.stderr)
        return 2
    except InputError as error:  # the user's input is wrong; anything else is a bug: a traceback
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        hint = "; rerun the same command with --resume to continue" if args.stage == "train" else ""
        print(f"interrupted{hint}", file=sys.stderr)
        return 130


def console() -> None:
    """The ``repro`` command a ``pip install`` puts on the PATH."""
    sys.exit(main())


if __name__ == "__main__":
    console()
